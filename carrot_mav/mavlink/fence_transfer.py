"""A mission's geofence and rally points to and from the vehicle, as QGroundControl moves
them: the mission protocol with mission_type FENCE (1) and RALLY (2), items from
``carrot_mav.mavlink.fence_items``.

``upload_fence_and_rally`` sends each list the mission has (a mission without a fence leaves
the vehicle's fence as it is, and the same for rally points: nothing is cleared), then reads
it back and compares it by meaning; ``download_fence_and_rally`` reads both lists;
``resync_fence_and_rally`` (after a vehicle restart) uploads again each list the mission
has that the vehicle no longer holds. Each list
is its own transaction, so a vehicle that refuses a fence (or times out in the middle of
one) keeps the fence it had (ArduPilot writes a fence only once the last item has come).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

from carrot_mav.core.errors import LinkTimeout, ProtocolError
from carrot_mav.core.geofence import GeoFence, RallyPoint
from carrot_mav.core.mission import Mission
from carrot_mav.mavlink.fence_items import (
    MISSION_TYPE_FENCE,
    MISSION_TYPE_RALLY,
    compare_fence,
    compare_rally,
    fence_from_items,
    fence_items,
    rally_from_items,
    rally_items,
)
from carrot_mav.mavlink.mission_transfer import download_mission, upload_with_retries
from carrot_mav.mavlink.mission_wire import SPEC_TIMING, MissionTiming
from carrot_mav.mavlink.port import MessagePort

__all__ = ["ListReport", "download_fence_and_rally", "resync_fence_and_rally", "upload_fence_and_rally"]

log = logging.getLogger(__name__)


@dataclass(frozen=True, kw_only=True, slots=True)
class ListReport:
    """Outcome of one list's upload: ``kind`` "fence" or "rally", ``items`` sent, ``verified``
    when the read-back means the same (else ``mismatches`` or ``error`` say why)."""

    kind: str
    items: int
    verified: bool
    mismatches: tuple[str, ...] = ()
    error: str | None = None


def _upload_list(
    link: MessagePort, kind: str, items: tuple, mission_type: int, deadline: float, *,
    upload_attempts: int, read_attempts: int, timing: MissionTiming,
) -> ListReport:
    upload_with_retries(link, items, deadline, upload_attempts, timing, mission_type)
    compare = compare_fence if mission_type == MISSION_TYPE_FENCE else compare_rally
    last_error = None
    for attempt in range(1, read_attempts + 1):
        if link.now() >= deadline:
            break
        try:
            got = download_mission(link, timeout_s=deadline - link.now(), timing=timing, mission_type=mission_type)
        except (LinkTimeout, ProtocolError) as exc:
            last_error = str(exc)
            log.warning("%s read-back %d/%d failed: %s", kind, attempt, read_attempts, exc)
            continue
        problems = compare(items, got)
        return ListReport(kind=kind, items=len(items), verified=not problems, mismatches=tuple(problems))
    return ListReport(kind=kind, items=len(items), verified=False,
                      error=f"{kind} read-back failed: {last_error or 'out of time'}")


def upload_fence_and_rally(
    link: MessagePort, mission: Mission, *, timeout_s: float = 60.0, upload_attempts: int = 2,
    read_attempts: int = 3, timing: MissionTiming = SPEC_TIMING,
) -> list[ListReport]:
    """Upload and verify the mission's fence, then its rally points: one report per list sent
    (none for a list the mission does not have). A rejection (ProtocolError) or a timeout
    (LinkTimeout) of an upload propagates, as for the mission; all within ``timeout_s``."""
    deadline = link.now() + timeout_s
    reports = []
    for kind, items, mission_type in _lists(mission):
        report = _upload_list(link, kind, items, mission_type, deadline, upload_attempts=upload_attempts,
                              read_attempts=read_attempts, timing=timing)
        log.info("%s of %d items uploaded, %s", kind, report.items, "verified" if report.verified else "NOT verified")
        reports.append(report)
    return reports


def _lists(mission: Mission) -> list[tuple[str, tuple, int]]:
    """(kind, items, mission_type) of each list the mission has: its fence, its rally points."""
    lists = []
    if mission.fence is not None and not mission.fence.empty:
        lists.append(("fence", fence_items(mission.fence), MISSION_TYPE_FENCE))
    if mission.rally_points:
        lists.append(("rally", rally_items(mission.rally_points), MISSION_TYPE_RALLY))
    return lists


def resync_fence_and_rally(
    link: MessagePort, mission: Mission, *, timeout_s: float = 30.0, timing: MissionTiming = SPEC_TIMING,
) -> list[ListReport]:
    """After a vehicle restart, make sure it holds the mission's fence and rally points again:
    each list is read back and, when it differs (or cannot be read), uploaded and verified
    again. One report per list uploaded again. Never raises for a link or protocol failure:
    it is logged, and the flight goes on. All within ``timeout_s``."""
    deadline = link.now() + timeout_s
    reports = []
    for kind, items, mission_type in _lists(mission):
        compare = compare_fence if mission_type == MISSION_TYPE_FENCE else compare_rally
        try:
            held = download_mission(link, timeout_s=max(0.0, deadline - link.now()), timing=timing,
                                    mission_type=mission_type)
        except (LinkTimeout, ProtocolError) as exc:
            log.warning("could not read the %s back after the restart: %s", kind, exc)
            held = None
        if held is not None and not compare(items, held):
            log.info("the vehicle still holds the %s", kind)
            continue
        log.warning("the vehicle does not hold the %s any more: uploading it again", kind)
        try:
            report = _upload_list(link, kind, items, mission_type, deadline, upload_attempts=2, read_attempts=2,
                                  timing=timing)
        except (LinkTimeout, ProtocolError) as exc:
            log.error("%s re-upload failed: %s", kind, exc)
            continue
        if report.verified:
            log.info("%s uploaded again and verified (%d items)", kind, report.items)
        else:
            log.error("%s re-upload not verified: %s", kind, report.error or "; ".join(report.mismatches))
        reports.append(report)
    return reports


def download_fence_and_rally(
    link: MessagePort, *, timeout_s: float = 30.0, timing: MissionTiming = SPEC_TIMING,
) -> tuple[GeoFence | None, tuple[RallyPoint, ...]]:
    """The vehicle's fence (None when it holds none) and rally points. LinkTimeout or
    ProtocolError when a list cannot be read (a vehicle without fence support refuses it)."""
    deadline = link.now() + timeout_s
    fence_list = download_mission(link, timeout_s=timeout_s, timing=timing, mission_type=MISSION_TYPE_FENCE)
    rally_list = download_mission(link, timeout_s=max(0.0, deadline - link.now()), timing=timing,
                                  mission_type=MISSION_TYPE_RALLY)
    return fence_from_items(fence_list), rally_from_items(rally_list)
