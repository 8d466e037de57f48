"""The companion and the autopilot at either end of the legs the companion flies: the
take-off it leaves to the autopilot before taking its control mode (ArduPilot's GUIDED,
PX4's OFFBOARD), and the hand-over back (the landing, or RTL / loiter at the mission's end).

The same steps on either autopilot, in its own modes and numbering
(carrot_mav.app.mission_modes): the take-off in its mission mode (ArduPilot AUTO, PX4
AUTO.MISSION) at the take-off item; the control mode once the item is done and the
aircraft is at the safe height (PX4: the setpoint stream runs first,
carrot_mav.app.control_mode.take_control); the hand-over as DO_SET_MISSION_CURRENT at the
item (PX4: its seq without the home item) and the mission mode, after which nothing more is
sent.

Functions of an open link (carrot_mav.mavlink.link.Link); what to do and when is decided
by the core (carrot_mav.core.lifecycle, carrot_mav.core.actions). Every wait is bounded.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from carrot_mav.app.control_mode import ControlMode, wait_for_control
from carrot_mav.app.mission_modes import MissionModes
from carrot_mav.app.session import current_mode
from carrot_mav.core.actions import HandOver
from carrot_mav.core.errors import CarrotMavError, LinkTimeout, ProtocolError
from carrot_mav.core.follower import StepOutput
from carrot_mav.core.lifecycle import TakeoffPlan, last_navigation_seq, on_ground, plan_takeoff, takeoff_complete
from carrot_mav.core.mission import Cmd, Mission, command_name

log = logging.getLogger(__name__)
HAND_OVER_ENDS = ("rtl", "loiter")
"""Mission ends (carrot_mav.core.lifecycle.mission_end) that hand the aircraft to the autopilot."""


def _file_seq(link, name: str, modes: MissionModes) -> int | None:
    value = link.latest.get(name)
    return None if value is None else modes.file_seq(value.seq)


def _wait_mode(link, modes: MissionModes, mode: str, timeout_s: float) -> None:
    deadline = link.now() + timeout_s
    while not modes.is_in(current_mode(link), mode):
        if link.now() >= deadline:
            raise LinkTimeout(f"the vehicle did not report {modes.name(mode)} within {timeout_s:g} s")
        link.recv(0.1)


def take_off(link, plan: TakeoffPlan, modes: MissionModes, *, timeout_s: float) -> int:
    """Start the mission in the autopilot's mission mode at the take-off item (unless already
    in it) and wait until the autopilot has flown the item and the aircraft is at the safe
    height. The companion never arms: a disarmed aircraft is waited for, with a warning.

    Returns the item to follow from (the one the autopilot was heading for, file numbering).
    LinkTimeout when that does not happen within ``timeout_s``; ProtocolError when a pilot
    takes the aircraft out of the mission mode meanwhile.
    """
    mission = modes.name("mission")
    if not modes.is_in(current_mode(link), "mission"):
        link.set_mission_current(modes.wire_seq(plan.seq))
        modes.enter(link, "mission")
    _wait_mode(link, modes, "mission", 5.0)
    log.info("take-off: the autopilot flies item %d in %s (to %g m); taking control once it is done and %g m "
             "above home", plan.seq, mission, plan.alt_m, plan.safe_alt_m)
    deadline = link.now() + timeout_s
    told_to_arm = False
    while True:
        link.recv(0.2)
        pos = link.position
        reached = _file_seq(link, "MISSION_ITEM_REACHED", modes)
        if pos is not None and takeoff_complete(plan, current_seq=_file_seq(link, "MISSION_CURRENT", modes),
                                                reached=reached is not None and reached >= plan.seq,
                                                rel_alt_m=pos.rel_alt_m):
            break
        beat = link.heartbeat
        if beat is not None and not modes.is_in(beat.custom_mode, "mission"):
            raise ProtocolError(f"the vehicle left {mission} during the take-off ({beat.mode_name}): not taking over")
        if beat is not None and not beat.armed and not told_to_arm:
            log.warning("the vehicle is not armed: waiting for the pilot to arm it for the take-off")
            told_to_arm = True
        if link.now() >= deadline:
            raise LinkTimeout(f"the take-off was not complete within {timeout_s:g} s")
    current = _file_seq(link, "MISSION_CURRENT", modes)
    return current if current is not None and current > plan.seq else plan.seq + 1


def take_off_first(link, mission: Mission, control: ControlMode, modes: MissionModes, *, feed: Callable[[], None],
                   safe_alt_m: float, timeout_s: float) -> int | None:
    """A mission that starts on the ground or with NAV_TAKEOFF: the autopilot flies the
    take-off in its mission mode (``take_off``), then the control mode is taken (PX4: after
    streaming ``feed()``'s setpoints) and confirmed by the heartbeat. The item to follow from,
    or None when the companion can start at once. MissionError on the ground without a take-off."""
    pos = link.position
    plan = plan_takeoff(mission, grounded=on_ground(pos.rel_alt_m, pos.ground_speed_m_s), safe_alt_m=safe_alt_m)
    if plan is None:
        return None
    follow_from = take_off(link, plan, modes, timeout_s=timeout_s)
    wait_for_control(link, control, take=True, feed=feed, timeout_s=5.0)
    heading_for = _file_seq(link, "MISSION_CURRENT", modes)  # PX4 flies on while the stream runs first
    follow_from = max(follow_from, heading_for) if heading_for is not None else follow_from
    log.info("take-off complete, %.0f m above home: %s taken, following from item %d", link.position.rel_alt_m,
             control.name, follow_from)
    return follow_from


def hands_over(out: StepOutput, mission_end: str) -> bool:
    """True when this step ends the companion's part: a hand-over leg was entered, or the
    mission is complete and its end is the autopilot's RTL or loiter."""
    return out.hand_over is not None or (out.complete and mission_end in HAND_OVER_ENDS)


def hand_over_step(link, out: StepOutput, mission: Mission, modes: MissionModes, mission_end: str) -> dict[str, Any]:
    """Hand over where ``out`` says (``hands_over``): its leg's point, else the mission's end:
    "rtl" the autopilot's RTL (also for "loiter" when the mission ends with NAV_RETURN_TO_LAUNCH:
    PX4 flies that item in AUTO.RTL); "loiter" the mission mode at the last navigation item,
    whose own end after it is the loiter there (PX4: "Mission finished, loitering", AUTO.LOITER
    on the last point; the companion's last leg may end before the point, turn anticipation)."""
    if out.hand_over is not None:
        return hand_over(link, out.hand_over, modes)
    last = mission.items[-1]
    last_nav = last_navigation_seq(mission)
    if last.command == Cmd.NAV_RETURN_TO_LAUNCH or mission_end == "rtl" or last_nav is None:
        return hand_over_end(link, last.seq, last.command, modes, "rtl")
    item = mission.items[last_nav]
    return hand_over(link, HandOver(seq=item.seq, command=int(item.command), reason="mission end"), modes)


def hand_over(link, point: HandOver, modes: MissionModes) -> dict[str, Any]:
    """Give the aircraft to the autopilot at ``point``: make that item current (in the
    autopilot's numbering), then its mission mode.

    Returns what the summary says about it (``seq`` in the file's numbering); a refusal is in
    its ``error`` (and logged).
    """
    record: dict[str, Any] = {"seq": point.seq, "command": point.name, "reason": point.reason,
                              "mode": modes.name("mission")}
    try:
        link.set_mission_current(modes.wire_seq(point.seq))
        modes.enter(link, "mission")
    except CarrotMavError as exc:
        log.error("hand-over at item %d %s failed: %s", point.seq, point.name, exc)
        return {**record, "error": str(exc)}
    log.info("handed over at item %d %s (%s): the autopilot flies on in %s, no more setpoints", point.seq,
             point.name, point.reason, record["mode"])
    return record


def hand_over_end(link, last_seq: int, last_command: int, modes: MissionModes, end: str) -> dict[str, Any]:
    """The mission's end without a landing in the autopilot's ``end`` mode ("rtl": ArduPlane's
    AUTO changes to RTL after its last item)."""
    record: dict[str, Any] = {"seq": last_seq, "command": command_name(last_command), "reason": "mission end",
                              "mode": modes.name(end)}
    try:
        modes.enter(link, end)
    except CarrotMavError as exc:
        log.error("%s at the mission's end failed: %s", record["mode"], exc)
        return {**record, "error": str(exc)}
    log.info("mission complete: %s handed to the autopilot, no more setpoints", record["mode"])
    return record
