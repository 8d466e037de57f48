"""A mission's life around the legs the companion flies: the take-off before it, and the
end after it. The landing in between is a hand-over point (carrot_mav.core.actions).

- Take-off: a mission whose first navigation item is NAV_TAKEOFF, or an aircraft on the
  ground, is started in the autopilot's own mission mode at the take-off item (the
  autopilot flies its take-off: ArduPlane climbs out on the runway heading to the item's
  altitude). The companion takes the guided mode only once the autopilot has finished the
  take-off item (its current item is past it, or it reported it reached) and the aircraft
  is at least the safe height above home; it then flies from the item the autopilot was
  heading for. On the ground with no take-off item, the mission cannot start.
- The end of a mission without a landing: ``mission_end`` "auto" does what the
  autopilot's own mission mode does after the last item (ArduPlane: RTL; PX4: its loiter
  at the last point, AUTO.LOITER; otherwise the orbit of the last point), "orbit" keeps
  orbiting the last point, "rtl" hands the aircraft to the autopilot's RTL.

Pure decisions on plain values: no clock, no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

from carrot_mav.core.actions import EXECUTED, SEQUENCED
from carrot_mav.core.errors import MissionError
from carrot_mav.core.mission import Cmd, Mission

ON_GROUND_ALT_M = 3.0
"""Below this height above home and ``ON_GROUND_SPEED_M_S`` the aircraft is on the ground."""
ON_GROUND_SPEED_M_S = 5.0
MISSION_ENDS = ("auto", "orbit", "rtl")
AUTOPILOT_ENDS = ("orbit", "rtl", "loiter")
"""What an autopilot's own mission mode does after the last item: orbit it on (the project's
contract), change to RTL (ArduPlane), or to its loiter at the last point (PX4's AUTO.LOITER)."""


@dataclass(frozen=True, kw_only=True, slots=True)
class TakeoffPlan:
    """The take-off the autopilot flies: item ``seq`` (NAV_TAKEOFF) to ``alt_m`` (the item's
    altitude, in its frame); the companion takes over at ``safe_alt_m`` above home or higher."""

    seq: int
    alt_m: float
    safe_alt_m: float


def on_ground(rel_alt_m: float, ground_speed_m_s: float) -> bool:
    """True for an aircraft at rest on the ground (near home's height, not moving)."""
    return rel_alt_m < ON_GROUND_ALT_M and ground_speed_m_s < ON_GROUND_SPEED_M_S


def _navigation_seqs(mission: Mission) -> list[int]:
    return [item.seq for item in mission.items[1:]
            if int(item.command) not in EXECUTED and int(item.command) not in SEQUENCED and int(item.command) < 176]


def first_navigation_seq(mission: Mission) -> int | None:
    """The seq of the first item that is not a DO command or a jump (None: there is none)."""
    seqs = _navigation_seqs(mission)
    return seqs[0] if seqs else None


def last_navigation_seq(mission: Mission) -> int | None:
    """The seq of the last item that is not a DO command or a jump (None: there is none)."""
    seqs = _navigation_seqs(mission)
    return seqs[-1] if seqs else None


def plan_takeoff(mission: Mission, *, grounded: bool, safe_alt_m: float) -> TakeoffPlan | None:
    """The take-off to leave to the autopilot, None when the companion can start at once.

    MissionError when the aircraft is on the ground and the mission has no take-off item.
    """
    seq = first_navigation_seq(mission)
    item = mission.items[seq] if seq is not None else None
    if item is None or item.command != Cmd.NAV_TAKEOFF:
        if grounded:
            raise MissionError("the aircraft is on the ground and the mission does not start with NAV_TAKEOFF: "
                               "take off first, or add a take-off item")
        return None
    return TakeoffPlan(seq=item.seq, alt_m=item.alt_m, safe_alt_m=safe_alt_m)


def takeoff_complete(plan: TakeoffPlan, *, current_seq: int | None, reached: bool, rel_alt_m: float) -> bool:
    """True once the autopilot has finished the take-off item and the aircraft is at the safe height."""
    done = reached or (current_seq is not None and current_seq > plan.seq)
    return done and rel_alt_m >= plan.safe_alt_m


def mission_end(setting: str, *, autopilot_end: str) -> str:
    """What the companion does after the last item: "orbit" (it orbits the last point on),
    "rtl" (it hands the aircraft to the autopilot's RTL) or "loiter" (it hands it back to the
    mission mode at the last navigation item, after which the autopilot loiters there itself).

    ``autopilot_end``: what the autopilot's own mission mode does after its last item, one of
    ``AUTOPILOT_ENDS`` (ArduPilot "rtl", PX4 "loiter"); the setting "auto" does the same.
    """
    if setting not in MISSION_ENDS:
        raise ValueError(f"mission_end must be one of {', '.join(MISSION_ENDS)}, got {setting!r}")
    if autopilot_end not in AUTOPILOT_ENDS:
        raise ValueError(f"autopilot_end must be one of {', '.join(AUTOPILOT_ENDS)}, got {autopilot_end!r}")
    return autopilot_end if setting == "auto" else setting
