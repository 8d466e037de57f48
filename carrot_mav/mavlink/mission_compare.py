"""Read-back comparison of missions by what the items mean, not how they were stored.

A vehicle may store an item differently from the way it was sent and still hold the same
mission. ArduPlane (AUTOPILOTS.md) drops the frame of every command without a location
and reads it back in frame 0; it stores frame 6 as 3. So:

- an item without a location (a DO command, DO_JUMP, a waypoint at 0, 0) compares its
  command and the params of its seven (x, y, z as params 5-7) that carry meaning, and
  never its frame;
- an item with a location compares command, the params 1-4 that carry meaning, latitude
  and longitude to the precision of the encoding (one degE7 step), the altitude (float32,
  or ArduPilot's whole centimetres) and what the frame's altitude is measured from (home,
  mean sea level or terrain: 3 and 6 are one, 0 and 5, 10 and 11).

The params that carry meaning are those ArduPlane keeps (``kept_params.KEPT``; all seven
for a command it does not list): a vehicle may read the others back as 0. A kept param
matches when the vehicle holds it as sent, or as ArduPlane keeps it (a whole number, a
direction only: ``kept_params.ardupilot_read_back``). A parameter sent as NaN ("not given")
matches whatever the vehicle holds. Item 0 is not
compared when the vehicle keeps its own home there (ArduPilot), and nor is autocontinue:
ArduPilot does not store it and reads every item back with autocontinue 1
(AP_Mission::mission_cmd_to_mavlink_int). The sent items are
compared in their wire form (``mission_wire.wire_form``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from carrot_mav.core.mission import MissionItem, altitude_reference
from carrot_mav.mavlink.kept_params import KEPT, ardupilot_read_back, is_stored_with_location, kept
from carrot_mav.mavlink.mission_wire import GLOBAL_FRAMES, wire_form

POSITION_TOL_DEG = 1e-7
"""Tolerance on latitude/longitude: one degE7 step, the precision of MISSION_ITEM_INT."""
PARAM_TOL = 1e-4
"""Absolute tolerance on params and altitude: float32 rounding, nothing more."""


def has_location(item: MissionItem) -> bool:
    """True when the item's x/y are a place: a global frame, a point other than 0, 0, and a
    command that has one (not one ArduPlane keeps without a location: DO_JUMP, DO_SET_SERVO ...)."""
    if item.frame not in GLOBAL_FRAMES or math.isnan(item.lat_deg) or math.isnan(item.lon_deg):
        return False
    if item.command in KEPT and not is_stored_with_location(item.command):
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


def _seven(item: MissionItem) -> tuple[float, ...]:
    return (*item.params, item.lat_deg, item.lon_deg, item.alt_m)


def _param_matches(sent: float, kept_form: float, held: float) -> bool:
    return _close(sent, held, _float32_tol(sent)) or _close(kept_form, held, _float32_tol(kept_form))


def same_meaning(sent: MissionItem, held: MissionItem, *, keeps_autocontinue: bool = True) -> bool:
    """True when ``held`` (read back) means what ``sent`` (in its wire form) means; the
    autocontinue flags are compared only when the vehicle ``keeps_autocontinue``."""
    if sent.command != held.command or (keeps_autocontinue and sent.autocontinue != held.autocontinue):
        return False
    located = has_location(sent)
    letters = kept(sent.command)[:4] if located else kept(sent.command)
    as_kept = ardupilot_read_back(sent)
    if not all(letter == "-" or _param_matches(a, k, b)
               for letter, a, k, b in zip(letters, _seven(sent), _seven(as_kept), _seven(held))):
        return False
    if not located:
        return True
    if altitude_reference(sent.frame) != altitude_reference(held.frame):
        return False
    return (_close(sent.lat_deg, held.lat_deg, POSITION_TOL_DEG)
            and _close(sent.lon_deg, held.lon_deg, POSITION_TOL_DEG)
            and _param_matches(sent.alt_m, as_kept.alt_m, held.alt_m))


def _describe(item: MissionItem) -> str:
    return (f"{item.name} frame {item.frame} params {item.params} at "
            f"({item.lat_deg:.7f}, {item.lon_deg:.7f}, {item.alt_m:g})")


def compare_missions(
    sent: Sequence[MissionItem], got: Sequence[MissionItem], *, keeps_home: bool
) -> list[str]:
    """Differences between what was sent and what the vehicle holds ([] = they mean the same).
    ``keeps_home``: the vehicle is an ArduPilot (its home at item 0, autocontinue not kept)."""
    problems = []
    if len(sent) != len(got):
        problems.append(f"vehicle holds {len(got)} items, {len(sent)} were sent")
    for mine, theirs in zip(sent, got):
        if mine.seq == 0 and keeps_home:
            continue
        expected = wire_form(mine)
        if not same_meaning(expected, theirs, keeps_autocontinue=not keeps_home):
            problems.append(f"item {mine.seq}: sent {_describe(expected)}; vehicle has {_describe(theirs)}")
    return problems
