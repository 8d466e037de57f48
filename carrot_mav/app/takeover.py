"""The companion and the autopilot at either end of the legs the companion flies: the
take-off it leaves to the autopilot before taking GUIDED, and the hand-over back (the
landing, or RTL at the mission's end).

Functions of an open link (carrot_mav.mavlink.link.Link); what to do and when is decided
by the core (carrot_mav.core.lifecycle, carrot_mav.core.actions). Every wait is bounded.
"""

from __future__ import annotations

import logging
from typing import Any

from carrot_mav.core.actions import HandOver
from carrot_mav.core.errors import CarrotMavError, LinkTimeout, ProtocolError
from carrot_mav.core.follower import StepOutput
from carrot_mav.core.lifecycle import TakeoffPlan, on_ground, plan_takeoff, takeoff_complete
from carrot_mav.core.mission import Mission, command_name
from carrot_mav.core.modes import ArduPlaneMode

log = logging.getLogger(__name__)

AUTO, GUIDED, RTL = ArduPlaneMode.AUTO, ArduPlaneMode.GUIDED, ArduPlaneMode.RTL


def _mode(link) -> int | None:
    beat = link.heartbeat
    return None if beat is None else beat.custom_mode


def _seq(link, name: str) -> int | None:
    value = link.latest.get(name)
    return None if value is None else value.seq


def _wait_mode(link, mode: int, timeout_s: float) -> None:
    deadline = link.now() + timeout_s
    while _mode(link) != mode:
        if link.now() >= deadline:
            raise LinkTimeout(f"the vehicle did not report {ArduPlaneMode(mode).name} within {timeout_s:g} s")
        link.recv(0.1)


def take_off(link, plan: TakeoffPlan, *, timeout_s: float) -> int:
    """Start the mission in AUTO at the take-off item (unless already in AUTO), wait until
    the autopilot has flown it and the aircraft is at the safe height, then take GUIDED.

    Returns the item to follow from (the one the autopilot was heading for). LinkTimeout
    when that does not happen within ``timeout_s``; ProtocolError when a pilot takes the
    aircraft out of AUTO meanwhile.
    """
    if _mode(link) != AUTO:
        link.set_mission_current(plan.seq)
        link.set_mode(AUTO)
    _wait_mode(link, AUTO, 5.0)
    log.info("take-off: the autopilot flies item %d in AUTO (to %g m); GUIDED once it is done and %g m above home",
             plan.seq, plan.alt_m, plan.safe_alt_m)
    deadline = link.now() + timeout_s
    told_to_arm = False
    while True:
        link.recv(0.2)
        pos = link.position
        reached = (_seq(link, "MISSION_ITEM_REACHED") or -1) >= plan.seq
        if pos is not None and takeoff_complete(plan, current_seq=_seq(link, "MISSION_CURRENT"), reached=reached,
                                                rel_alt_m=pos.rel_alt_m):
            break
        beat = link.heartbeat
        if beat is not None and beat.custom_mode != AUTO:
            raise ProtocolError(f"the vehicle left AUTO during the take-off ({beat.mode_name}): not taking over")
        if beat is not None and not beat.armed and not told_to_arm:
            log.warning("the vehicle is not armed: waiting for the pilot to arm it for the take-off")
            told_to_arm = True
        if link.now() >= deadline:
            raise LinkTimeout(f"the take-off was not complete within {timeout_s:g} s")
    current = _seq(link, "MISSION_CURRENT")
    follow_from = current if current is not None and current > plan.seq else plan.seq + 1
    link.set_mode(GUIDED)
    log.info("take-off complete, %.0f m above home: GUIDED taken, following from item %d", link.position.rel_alt_m,
             follow_from)
    return follow_from


def take_off_first(link, mission: Mission, *, safe_alt_m: float, timeout_s: float) -> int | None:
    """A mission that starts on the ground or with NAV_TAKEOFF: the autopilot flies the
    take-off in AUTO, then GUIDED is taken (``take_off``); the item to follow from, or None
    when the companion can start at once. MissionError on the ground without a take-off."""
    pos = link.position
    plan = plan_takeoff(mission, grounded=on_ground(pos.rel_alt_m, pos.ground_speed_m_s), safe_alt_m=safe_alt_m)
    if plan is None:
        return None
    follow_from = take_off(link, plan, timeout_s=timeout_s)
    _wait_mode(link, GUIDED, 5.0)
    return follow_from


def hands_over(out: StepOutput, mission_end: str) -> bool:
    """True when this step ends the companion's part: a hand-over leg was entered, or the
    mission is complete and its end is the autopilot's RTL."""
    return out.hand_over is not None or (out.complete and mission_end == "rtl")


def hand_over_step(link, out: StepOutput, mission: Mission) -> dict[str, Any]:
    """Hand over where ``out`` says (``hands_over``): its leg's point, else RTL at the end."""
    if out.hand_over is not None:
        return hand_over(link, out.hand_over)
    last = mission.items[-1]
    return hand_over_rtl(link, last.seq, last.command)


def hand_over(link, point: HandOver) -> dict[str, Any]:
    """Give the aircraft to the autopilot at ``point``: make that item current, then AUTO.

    Returns what the summary says about it; a refusal is in its ``error`` (and logged).
    """
    record: dict[str, Any] = {"seq": point.seq, "command": point.name, "reason": point.reason, "mode": "AUTO"}
    try:
        link.set_mission_current(point.seq)
        link.set_mode(AUTO)
    except CarrotMavError as exc:
        log.error("hand-over at item %d %s failed: %s", point.seq, point.name, exc)
        return {**record, "error": str(exc)}
    log.info("handed over at item %d %s (%s): the autopilot flies on in AUTO, no more setpoints", point.seq,
             point.name, point.reason)
    return record


def hand_over_rtl(link, last_seq: int, last_command: int) -> dict[str, Any]:
    """The mission's end without a landing, as ArduPlane's AUTO ends it: RTL."""
    record: dict[str, Any] = {"seq": last_seq, "command": command_name(last_command), "reason": "mission end",
                              "mode": "RTL"}
    try:
        link.set_mode(RTL)
    except CarrotMavError as exc:
        log.error("RTL at the mission's end failed: %s", exc)
        return {**record, "error": str(exc)}
    log.info("mission complete: RTL handed to the autopilot, no more setpoints")
    return record
