"""Mission upload, download and clear over a link, each bounded in time.

Runs ``carrot_mav.mavlink.mission_client.MissionClient`` over a
``carrot_mav.mavlink.port.MessagePort`` (``now()``, ``recv(timeout_s)``, ``send(msg)``,
``target_system``, ``target_component``): a Link, or a test's fake; this module never
imports the link. ``upload_and_verify`` is what ``carrot-mav upload`` does: the
upload must end in MISSION_ACK ACCEPTED, then the mission is read back (with its own
retries) and compared item by item, by meaning (``mission_compare``: ArduPlane reads
commands without a location back in frame 0).

Numbering: the caller's items are home-first (item 0 = home, DESIGN.md). A vehicle without
a home item (PX4, ``has_home_item=False``) gets them without it (carrot_mav.core.numbering:
items and DO_JUMP targets one lower) and its read-back comes back home-first again. PX4
checks a mission only after ACKing it: ``vehicle_refusal`` finds its verdict in the
STATUSTEXT that follows ("Mission rejected: ...").
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from carrot_mav.core.errors import LinkTimeout, ProtocolError
from carrot_mav.core.mission import MissionItem
from carrot_mav.core.numbering import with_home, without_home
from carrot_mav.mavlink.mission_client import MissionClient
from carrot_mav.mavlink.mission_compare import PARAM_TOL, POSITION_TOL_DEG, compare_missions
from carrot_mav.mavlink.mission_wire import MAV_MISSION_TYPE_MISSION, SPEC_TIMING, MissionTiming
from carrot_mav.mavlink.port import MessagePort
from carrot_mav.mavlink.texts import TimedText

__all__ = ["PARAM_TOL", "POSITION_TOL_DEG", "UploadReport", "clear_mission", "compare_missions",
           "download_mission", "resync_mission", "run_client", "upload_and_verify", "upload_mission",
           "upload_with_retries"]

log = logging.getLogger(__name__)

REFUSAL_PREFIXES = ("Mission rejected",)
"""How a vehicle's STATUSTEXT starts when it refuses a mission it has just ACKed (PX4's navigator)."""
REFUSAL_WAIT_S = 1.0
"""How long ``vehicle_refusal`` listens for a verdict that has not come yet [s]."""


@dataclass(frozen=True, kw_only=True, slots=True)
class UploadReport:
    """Outcome of ``upload_and_verify``: ``ok`` exactly when ACCEPTED and read back equal."""

    items: int
    accepted: bool
    verified: bool
    mismatches: tuple[str, ...] = ()
    read_back: tuple[MissionItem, ...] = ()
    read_attempts: int = 0
    error: str | None = None

    @property
    def ok(self) -> bool:
        """True when the upload was ACCEPTED and the read-back matched."""
        return self.accepted and self.verified


def _client(link: MessagePort, timing: MissionTiming, mission_type: int = MAV_MISSION_TYPE_MISSION) -> MissionClient:
    if link.target_system is None or link.target_component is None:
        raise LinkTimeout("no autopilot heard yet (call wait_heartbeat first)")
    return MissionClient(
        target_system=link.target_system, target_component=link.target_component, timing=timing,
        mission_type=mission_type,
    )


def run_client(link: MessagePort, client: MissionClient, first: list[Any], *, timeout_s: float) -> None:
    """Drive ``client`` until it is done or ``timeout_s`` has passed (then cancel and raise)."""
    deadline = link.now() + timeout_s
    for msg in first:
        link.send(msg)
    while not client.done:
        now = link.now()
        if now >= deadline:
            for msg in client.cancel(now):
                link.send(msg)
            raise LinkTimeout(f"mission {client.operation} not finished within {timeout_s:g} s")
        wake = deadline if client.deadline_s is None else min(deadline, client.deadline_s)
        msg = link.recv(max(0.0, wake - now))
        now = link.now()
        out = client.handle(msg, now) if msg is not None else []
        out += client.poll(now)
        for reply in out:
            link.send(reply)
    if client.error is not None:
        raise client.error


def upload_mission(
    link: MessagePort, items: Sequence[MissionItem], *, timeout_s: float = 60.0,
    timing: MissionTiming = SPEC_TIMING, mission_type: int = MAV_MISSION_TYPE_MISSION,
) -> None:
    """Upload ``items`` (item 0 = home in a mission; a fence or rally list, ``mission_type``
    1 or 2, has none); returns when the vehicle ACKed ACCEPTED.

    Raises ProtocolError (rejected, with the MAV_MISSION_RESULT name) or LinkTimeout.
    """
    client = _client(link, timing, mission_type)
    run_client(link, client, client.start_upload(items, link.now()), timeout_s=timeout_s)
    log.info("%s of %d items accepted (%d resent)", client.label, len(items), client.resent)


def download_mission(
    link: MessagePort, *, timeout_s: float = 60.0, timing: MissionTiming = SPEC_TIMING,
    home_item: MissionItem | None = None, mission_type: int = MAV_MISSION_TYPE_MISSION,
) -> list[MissionItem]:
    """The vehicle's mission, item 0 (home) first: a vehicle without a home item (PX4) needs
    ``home_item``, put in as item 0 (the rest renumbered one up). With ``mission_type`` 1 or
    2 its fence or rally list, as held (no home)."""
    client = _client(link, timing, mission_type)
    run_client(link, client, client.start_download(link.now()), timeout_s=timeout_s)
    if home_item is None:
        return list(client.items)
    return list(with_home(client.items, home_item))


def clear_mission(link: MessagePort, *, timeout_s: float = 10.0, timing: MissionTiming = SPEC_TIMING,
                  mission_type: int = MAV_MISSION_TYPE_MISSION) -> None:
    """Clear the vehicle's mission (or its fence / rally list: ``mission_type`` 1 / 2);
    returns when it ACKed ACCEPTED (else LinkTimeout or ProtocolError)."""
    client = _client(link, timing, mission_type)
    run_client(link, client, client.start_clear(link.now()), timeout_s=timeout_s)


def upload_and_verify(
    link: MessagePort,
    items: Sequence[MissionItem],
    *,
    keeps_home: bool,
    has_home_item: bool = True,
    timeout_s: float = 60.0,
    upload_attempts: int = 2,
    read_attempts: int = 3,
    timing: MissionTiming = SPEC_TIMING,
) -> UploadReport:
    """Upload, then read back (up to ``read_attempts`` downloads) and compare.

    ``items`` are home-first; without ``has_home_item`` (PX4) the vehicle gets them without
    home and ``read_back`` has the sent home put back as item 0.

    An upload that times out (e.g. its final ACK was lost) is started again, up to
    ``upload_attempts`` in all: the same mission twice is harmless. A rejection
    (ProtocolError) or the last LinkTimeout propagates; a read-back that never
    completes gives ``verified=False`` with the reason in ``error``. Everything
    together stays within ``timeout_s``.
    """
    deadline = link.now() + timeout_s
    wire = list(items) if has_home_item else list(without_home(items))
    upload_with_retries(link, wire, deadline, upload_attempts, timing)
    last_error = None
    for attempt in range(1, read_attempts + 1):
        remaining = deadline - link.now()
        if remaining <= 0:
            break
        try:
            got = download_mission(link, timeout_s=remaining, timing=timing)
        except (LinkTimeout, ProtocolError) as exc:
            last_error = str(exc)
            log.warning("read-back %d/%d failed: %s", attempt, read_attempts, exc)
            continue
        problems = compare_missions(wire, got, keeps_home=keeps_home)
        read_back = got if has_home_item else list(with_home(got, items[0]))
        return UploadReport(
            items=len(wire), accepted=True, verified=not problems, mismatches=tuple(problems),
            read_back=tuple(read_back), read_attempts=attempt,
        )
    return UploadReport(
        items=len(wire), accepted=True, verified=False, read_attempts=read_attempts,
        error=f"read-back failed: {last_error or 'out of time'}",
    )


def upload_with_retries(
    link: MessagePort, items: Sequence[MissionItem], deadline: float, attempts: int, timing: MissionTiming,
    mission_type: int = MAV_MISSION_TYPE_MISSION,
) -> None:
    """``upload_mission`` started again after a timeout, up to ``attempts`` in all, by ``deadline``."""
    for attempt in range(1, attempts + 1):
        try:
            upload_mission(link, items, timeout_s=max(0.0, deadline - link.now()), timing=timing,
                           mission_type=mission_type)
            return
        except LinkTimeout as exc:
            if attempt == attempts or link.now() >= deadline:
                raise
            log.warning("upload %d/%d timed out (%s): uploading again", attempt, attempts, exc)


def resync_mission(
    link: MessagePort, items: Sequence[MissionItem], mode: str, *, keeps_home: bool, timeout_s: float = 30.0,
    timing: MissionTiming = SPEC_TIMING, has_home_item: bool = True,
) -> bool:
    """After a vehicle restart, make sure it holds ``items`` again; True when it was re-uploaded.

    ``mode``: "upload" (the companion uploaded ``items``: read the vehicle's mission back and,
    if it differs, e.g. empty after the restart, upload and verify again), "check" (``items``
    are the vehicle's own mission: only warn if it changed), "none". Never raises for a
    link or protocol failure: it is logged, and the flight goes on with the companion's copy.
    ``items`` are home-first (see ``upload_and_verify`` for ``has_home_item``).
    """
    if mode == "none":
        return False
    deadline = link.now() + timeout_s
    try:
        held = download_mission(link, timeout_s=timeout_s, timing=timing,
                                home_item=None if has_home_item else items[0])
    except (LinkTimeout, ProtocolError) as exc:
        log.warning("could not read the mission back after the restart: %s", exc)
        held = None
    if held is not None and not compare_missions(items, held, keeps_home=keeps_home):
        log.info("the vehicle still holds the mission")
        return False
    if mode == "check":
        if held is not None:
            log.warning("the vehicle's mission changed with its restart: following the copy read before it")
        return False
    log.warning("the vehicle does not hold the mission any more: uploading it again")
    try:
        report = upload_and_verify(link, items, keeps_home=keeps_home, has_home_item=has_home_item, timing=timing,
                                   timeout_s=max(1.0, deadline - link.now()))
    except (LinkTimeout, ProtocolError) as exc:
        log.error("mission re-upload failed: %s", exc)
        return False
    if not report.ok:
        log.error("mission re-upload not verified: %s", report.error or "; ".join(report.mismatches))
        return False
    log.info("mission uploaded again and verified (%d items)", report.items)
    return True


class TextPort(MessagePort, Protocol):
    """A MessagePort that keeps the vehicle's recent STATUSTEXT lines (the Link does)."""

    def texts_since(self, time_s: float) -> list[TimedText]:
        """Complete texts since ``time_s`` (the port's clock), oldest first."""
        ...


def vehicle_refusal(link: TextPort, since_s: float, *, wait_s: float = REFUSAL_WAIT_S) -> str | None:
    """The vehicle's refusal of a mission it ACKed since ``since_s`` (PX4: "Mission rejected:
    Landing waypoint/pattern required."), or None: what it said since then, else what it says
    within ``wait_s`` more."""
    deadline = link.now() + wait_s
    while True:
        for said in link.texts_since(since_s):
            if said.text.startswith(REFUSAL_PREFIXES):
                return said.text
        if link.now() >= deadline:
            return None
        link.recv(min(0.1, max(0.0, deadline - link.now())))
