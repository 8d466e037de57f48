"""Read-back comparison of missions by what the items mean, not how they were stored.

A vehicle may store an item differently from the way it was sent and still hold the same
mission. ArduPlane (AUTOPILOTS.md) drops the frame of every command without a location
and reads it back in frame 0; it stores frame 6 as 3. So:

- an item without a location (a DO command, DO_JUMP, a waypoint at 0, 0) compares its
  command and its seven params (x, y, z as params 5-7), and never its frame;
- an item with a location compares command, params 1-4, latitude and longitude to the
  precision of the encoding (one degE7 step), the altitude (float32) and what the frame's
  altitude is measured from (home, mean sea level or terrain: 3 and 6 are one, 0 and 5,
  10 and 11).

A parameter sent as NaN ("not given") matches whatever the vehicle holds. Item 0 is not
compared when the vehicle keeps its own home there (ArduPilot). The sent items are
compared in their wire form (``mission_wire.wire_form``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from carrot_mav.core.mission import MissionItem, altitude_reference
from carrot_mav.mavlink.mission_wire import GLOBAL_FRAMES, wire_form

POSITION_TOL_DEG = 1e-7
"""Tolerance on latitude/longitude: one degE7 step, the precision of MISSION_ITEM_INT."""
PARAM_TOL = 1e-4
"""Absolute tolerance on params and altitude: float32 rounding, nothing more."""



def has_location(item: MissionItem) -> bool:
    """True when the item's x/y are a place: a global frame and a point other than 0, 0."""
    if item.frame not in GLOBAL_FRAMES or math.isnan(item.lat_deg) or math.isnan(item.lon_deg):
        return False
    return not (item.lat_deg == 0.0 and item.lon_deg == 0.0)


def _close(sent: float, held: float, tol: float) -> bool:
    if math.isnan(sent):
        return True  # not given: whatever the vehicle holds
    if math.isnan(held):
        return False
    return abs(sent - held) <= tol * (1.0 + 1e-6)  # a step's own float rounding is not a difference


def _float32_tol(value: float) -> float:
    return max(PARAM_TOL, abs(value) * 2.0**-23) if math.isfinite(value) else PARAM_TOL


def same_meaning(sent: MissionItem, held: MissionItem) -> bool:
    """True when ``held`` (read back) means what ``sent`` (in its wire form) means."""
    if sent.command != held.command or sent.autocontinue != held.autocontinue:
        return False
    if not all(_close(a, b, PARAM_TOL) for a, b in zip(sent.params, held.params)):
        return False
    if not has_location(sent):
        return (_close(sent.lat_deg, held.lat_deg, PARAM_TOL) and _close(sent.lon_deg, held.lon_deg, PARAM_TOL)
                and _close(sent.alt_m, held.alt_m, _float32_tol(sent.alt_m)))
    if altitude_reference(sent.frame) != altitude_reference(held.frame):
        return False
    return (_close(sent.lat_deg, held.lat_deg, POSITION_TOL_DEG)
            and _close(sent.lon_deg, held.lon_deg, POSITION_TOL_DEG)
            and _close(sent.alt_m, held.alt_m, _float32_tol(sent.alt_m)))


def _describe(item: MissionItem) -> str:
    return (f"{item.name} frame {item.frame} params {item.params} at "
            f"({item.lat_deg:.7f}, {item.lon_deg:.7f}, {item.alt_m:g})")


def compare_missions(
    sent: Sequence[MissionItem], got: Sequence[MissionItem], *, keeps_home: bool
) -> list[str]:
    """Differences between what was sent and what the vehicle holds ([] = they mean the same)."""
    problems = []
    if len(sent) != len(got):
        problems.append(f"vehicle holds {len(got)} items, {len(sent)} were sent")
    for mine, theirs in zip(sent, got):
        if mine.seq == 0 and keeps_home:
            continue
        expected = wire_form(mine)
        if not same_meaning(expected, theirs):
            problems.append(f"item {mine.seq}: sent {_describe(expected)}; vehicle has {_describe(theirs)}")
    return problems
