"""Who else is flying the vehicle: another controller's setpoints before taking control, and
a mission changed under the companion (a second ground station uploading mid-flight).

``other_controller`` names another onboard controller the link heard recently (its
heartbeat, or setpoints of someone else's that a router forwarded): with ``--take-control``
the companion refuses to start when the vehicle is already in GUIDED and one is there.
``listen_for_controllers`` first reads the link until it has been open for two periods of
the 1 Hz heartbeat, so that "nobody heard" means nobody is there, not that the companion
asked before anyone could have spoken (it reaches that point well under a second after
opening its port when the upload is quick).
``reread_mission`` is what the companion does when ``carrot_mav.core.mission_watch`` says
the vehicle's mission changed: read it again; the flight goes on if it is still the one
flown, or (when the companion uploaded it, resync "upload") once it is uploaded again and
verified; otherwise it is no longer the vehicle's mission and the flight ends.
``resync_after_restart`` is what it does when the vehicle restarted: make sure it still holds
the mission (uploaded again when the companion uploaded it) and, when the companion uploaded
them, the fence and rally points too. Both compare what the vehicle holds with the mission's
items as the vehicle holds them (``stored_forms.held_items``), not as they are flown.
"""

from __future__ import annotations

import logging

from carrot_mav.app.stored_forms import held_items
from carrot_mav.core.errors import LinkTimeout, ProtocolError
from carrot_mav.core.mission import Mission
from carrot_mav.mavlink.fence_transfer import resync_fence_and_rally
from carrot_mav.mavlink.mission_transfer import (
    compare_missions,
    download_mission,
    resync_mission,
    upload_and_verify,
)

log = logging.getLogger(__name__)

CONTROLLER_RECENT_S = 5.0
"""Another controller heard within this many wall seconds is "there"."""
CONTROLLER_LISTEN_S = 2.0
"""Wall seconds the link must have been open before an empty ``controllers_heard`` is believed:
two periods of the 1 Hz HEARTBEAT every MAVLink component sends."""


def listen_for_controllers(link, listen_s: float = CONTROLLER_LISTEN_S) -> None:
    """Read the link until it has been open ``listen_s`` wall seconds (at once if it has)."""
    while (left_s := listen_s - link.time_boot_ms() / 1000.0) > 0.0:
        link.recv(min(0.2, left_s))


def other_controller(link, now_s: float, recent_s: float = CONTROLLER_RECENT_S) -> str | None:
    """"system S component C" of another onboard controller heard lately, or None."""
    heard = [src for src, at in link.state.controllers_heard.items() if now_s - at <= recent_s]
    if not heard:
        return None
    return ", ".join(f"system {s} component {c}" for s, c in sorted(heard))


def reread_mission(link, mission: Mission, resync: str, *, keeps_home: bool,
                   timeout_s: float = 30.0, has_home_item: bool = True) -> str:
    """Read the vehicle's mission again after it changed under the companion: "same" (it
    still holds ``mission``), "uploaded" (``mission`` uploaded again and verified) or "lost"
    (the flight cannot go on with it; see the module docstring). Never raises for the link.
    Its items (as the vehicle holds them) are home-first; ``has_home_item`` False: the
    vehicle numbers without home (PX4)."""
    items = held_items(mission)
    try:
        held = download_mission(link, timeout_s=timeout_s, home_item=None if has_home_item else items[0])
    except (LinkTimeout, ProtocolError) as exc:
        log.error("could not read the changed mission: %s", exc)
        return "lost"
    differences = compare_missions(items, held, keeps_home=keeps_home)
    if not differences:
        log.info("the vehicle still holds the mission being flown: following on")
        return "same"
    log.warning("the vehicle's mission is not the one being flown (%s)", differences[0])
    if resync != "upload":
        return "lost"
    try:
        report = upload_and_verify(link, items, keeps_home=keeps_home, has_home_item=has_home_item,
                                   timeout_s=timeout_s)
    except (LinkTimeout, ProtocolError) as exc:
        log.error("uploading the mission again failed: %s", exc)
        return "lost"
    if not report.ok:
        return "lost"
    log.warning("the companion's mission uploaded again and verified (%d items): following on", report.items)
    return "uploaded"


def resync_after_restart(link, mission: Mission, resync: str, *, keeps_home: bool, timeout_s: float,
                         has_home_item: bool = True) -> bool:
    """After a vehicle restart: the mission (``mission_transfer.resync_mission``, with the items
    as the vehicle holds them), then, when the companion uploaded it (resync "upload"), the
    mission's fence and rally points, each uploaded again if the vehicle lost it. True when
    the mission was uploaded again. Never raises for the link."""
    deadline = link.now() + timeout_s
    uploaded = resync_mission(link, held_items(mission), resync, keeps_home=keeps_home, timeout_s=timeout_s,
                              has_home_item=has_home_item)
    if resync == "upload":
        resync_fence_and_rally(link, mission, timeout_s=max(1.0, deadline - link.now()))
    return uploaded
