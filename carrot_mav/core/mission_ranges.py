"""Whether a mission's numbers can be flown: the values the leg builder and the law read,
held to physical ranges (a mission downloaded from a vehicle may hold anything: NaN
altitudes, a NaN loiter radius or jump count).

``flight_problems(items)`` lists, per item, the first number that cannot be flown: a
position off the globe or not finite, an altitude outside [``ALT_MIN_M``, ``ALT_MAX_M``], a
loiter or acceptance radius beyond ``MAX_RADIUS_M``, loiter turns or time, a DO_JUMP's
target or repeat count, or a speed that is not a finite number in range. Parameters the
program does not read (a waypoint's yaw, NaN meaning "unchanged") are not judged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from carrot_mav.core.mission import LOITER_COMMANDS, NAV_POSITION_COMMANDS, Cmd, MissionItem

ALT_MIN_M, ALT_MAX_M = -1000.0, 100_000.0
"""Altitudes a mission position may have [m] (any frame: AMSL, above home or terrain)."""
MAX_RADIUS_M = 100_000.0
"""Largest loiter, acceptance or pass-by radius [m]."""
MAX_SPEED_M_S = 300.0
"""Largest DO_CHANGE_SPEED speed [m/s]."""
MAX_TURNS = 255.0
"""Most NAV_LOITER_TURNS turns (ArduPilot stores at most 255)."""
MAX_LOITER_TIME_S = 65535.0
"""Longest NAV_LOITER_TIME [s] (ArduPilot stores whole seconds in 16 bits)."""


def loiter_radius(item: MissionItem) -> float:
    """A loiter command's signed radius [m] (param2 of NAV_LOITER_TO_ALT, param3 of the others)."""
    return item.param2 if item.command == Cmd.NAV_LOITER_TO_ALT else item.param3


def _bad(value: float, low: float, high: float) -> bool:
    return not (math.isfinite(value) and low <= value <= high)


def _item_problem(item: MissionItem, count: int) -> str | None:
    command = item.command
    if command in NAV_POSITION_COMMANDS:
        if _bad(item.lat_deg, -90.0, 90.0) or _bad(item.lon_deg, -180.0, 180.0):
            return f"position {item.lat_deg!r}, {item.lon_deg!r} is not on the globe"
        if _bad(item.alt_m, ALT_MIN_M, ALT_MAX_M):
            return f"altitude {item.alt_m!r} m is outside [{ALT_MIN_M:g}, {ALT_MAX_M:g}] m"
    if command == Cmd.NAV_WAYPOINT and _bad(item.param2, 0.0, MAX_RADIUS_M):
        return f"acceptance radius {item.param2!r} m is outside [0, {MAX_RADIUS_M:g}] m"
    if command in LOITER_COMMANDS:
        radius = loiter_radius(item)
        if _bad(radius, -MAX_RADIUS_M, MAX_RADIUS_M):
            return f"loiter radius {radius!r} m is beyond {MAX_RADIUS_M:g} m or not a number"
    if command == Cmd.NAV_LOITER_TURNS and _bad(item.param1, 0.0, MAX_TURNS):
        return f"turns {item.param1!r} is outside [0, {MAX_TURNS:g}]"
    if command == Cmd.NAV_LOITER_TIME and _bad(item.param1, 0.0, MAX_LOITER_TIME_S):
        return f"loiter time {item.param1!r} s is outside [0, {MAX_LOITER_TIME_S:g}] s"
    if command == Cmd.DO_JUMP:
        if _bad(item.param1, 0.0, count - 1) or _bad(item.param2, -1.0, 1e6):
            return f"jump target {item.param1!r} / repeat count {item.param2!r} cannot be followed"
    if command == Cmd.DO_CHANGE_SPEED and _bad(item.param2, -2.0, MAX_SPEED_M_S):
        return f"speed {item.param2!r} m/s is outside [-2, {MAX_SPEED_M_S:g}] m/s"
    return None


def flight_problems(items: Sequence[MissionItem]) -> list[str]:
    """One line per item whose numbers cannot be flown (``item 3 NAV_WAYPOINT: ...``); [] = flyable."""
    problems = []
    for item in items[1:]:  # item 0 is home: the vehicle's, not flown
        problem = _item_problem(item, len(items))
        if problem is not None:
            problems.append(f"item {item.seq} {item.name}: {problem}")
    return problems
