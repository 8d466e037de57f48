"""What each number of a mission item may be: ``null`` settled, physical ranges checked.

A ground station writes ``null`` (a .plan) or ``nan`` (a waypoint file) for a value it
does not give. MAVLink lets a few of those stay "not given" on the wire, and ArduPilot
accepts exactly these (``AP_Mission::sanity_check_params``): param 4 (yaw) of
NAV_WAYPOINT, NAV_LAND, NAV_TAKEOFF and NAV_VTOL_TAKEOFF, params 3 and 4 of
NAV_VTOL_LAND. Every other NaN in params 1-4 makes ArduPilot refuse the whole upload
(MAV_MISSION_INVALID_PARAMn). So ``settle`` reads a value not given as:

- its default where MAVLink or the autopilot has one (a loiter radius 0 = the default
  radius; no speed change; hold time 0; 0 for a parameter of a command we do not fly,
  the value MAVLink gives a parameter left out), with a note for ``check`` to show;
- a refusal where there is none: the turns of NAV_LOITER_TURNS and the time of
  NAV_LOITER_TIME (a loiter of unknown length; ArduPilot refuses it too), a DO_JUMP's
  target and repeat count, DO_CHANGE_SPEED's speed type;
- 0 for the x/y/z of an item without a location (a DO item), as the wire carries them
  (MISSION_ITEM_INT's x and y are integers: NaN goes out as 0).

``value_problem`` then holds every number to what the wire and the air allow, so that a
bad value is refused at load (exit 2), never after MISSION_COUNT was sent: finite,
within float32 where it travels as a float, within int32 where it travels as an
integer, altitudes within [-1000, 100000] m, loiter radii within 100 km, speeds within
(0, 300] m/s, turns within [0, 255] and loiter times within [0, 65535] s (what
ArduPilot can store: more would be cut silently).
"""

from __future__ import annotations

import math
from dataclasses import replace

from carrot_mav.core.mission import LOITER_COMMANDS, Cmd, MissionItem, command_name
from carrot_mav.core.mission_ranges import (  # the ranges, one place: the core's
    ALT_MAX_M,
    ALT_MIN_M,
    MAX_LOITER_TIME_S,
    MAX_RADIUS_M,
    MAX_SPEED_M_S,
    MAX_TURNS,
    loiter_radius,
)

FLOAT32_MAX = 3.4028234663852886e38
"""Largest finite float32: params 1-4 and z travel as float32."""
_INT32 = 2**31

NAN_KEPT: dict[int, set[int]] = {Cmd.NAV_WAYPOINT: {4}, Cmd.NAV_LAND: {4}, Cmd.NAV_TAKEOFF: {4},
                                 Cmd.NAV_VTOL_TAKEOFF: {4},
            Cmd.NAV_VTOL_LAND: {3, 4}}
"""Params (1-4) that may stay NaN ("not given"): the ones ArduPilot accepts as NaN."""

_LOITER_RADIUS = "0, the default loiter radius (the companion's sequencer.loiter_radius_m, the autopilot's own)"
_DEFAULTS: dict[tuple[int, int], tuple[float, str]] = {
    (Cmd.NAV_WAYPOINT, 1): (0.0, "0 s hold"),
    (Cmd.NAV_WAYPOINT, 2): (0.0, "0, the default acceptance radius"),
    (Cmd.NAV_WAYPOINT, 3): (0.0, "0, pass through the waypoint"),
    (Cmd.NAV_LOITER_UNLIM, 3): (0.0, _LOITER_RADIUS),
    (Cmd.NAV_LOITER_TURNS, 3): (0.0, _LOITER_RADIUS),
    (Cmd.NAV_LOITER_TIME, 3): (0.0, _LOITER_RADIUS),
    (Cmd.NAV_LOITER_TO_ALT, 2): (0.0, _LOITER_RADIUS),
    (Cmd.DO_CHANGE_SPEED, 2): (-1.0, "-1, no speed change"),
    (Cmd.DO_CHANGE_SPEED, 3): (-1.0, "-1, no throttle change"),
}
"""Defaults of params not given, by (command, param number); any other param: 0."""
_REQUIRED: dict[tuple[int, int], str] = {
    (Cmd.NAV_LOITER_TURNS, 1): "the number of turns",
    (Cmd.NAV_LOITER_TIME, 1): "the loiter time",
    (Cmd.DO_JUMP, 1): "the jump target",
    (Cmd.DO_JUMP, 2): "the repeat count",
    (Cmd.DO_CHANGE_SPEED, 1): "the speed type",
}
"""Params with no default: a file that leaves them out is refused."""


def settle(item: MissionItem, has_location: bool) -> tuple[MissionItem, str | None, str | None]:
    """(item with every value not given settled, a note or None, a refusal or None)."""
    changes: dict[str, float] = {}
    said: list[str] = []
    for number in (1, 2, 3, 4):
        value = getattr(item, f"param{number}")
        if not math.isnan(value) or number in NAN_KEPT.get(item.command, set()):
            continue
        key = (item.command, number)
        if key in _REQUIRED:
            return item, None, (f"{command_name(item.command)}: param{number} ({_REQUIRED[key]}) is not given "
                                "(null or NaN) and has no default; give it (ArduPilot refuses a mission "
                                f"with it: MAV_MISSION_INVALID_PARAM{number})")
        default, meaning = _DEFAULTS.get(key, (0.0, "0"))
        changes[f"param{number}"] = default
        said.append(f"param{number} as {meaning}")
    if not has_location:
        unset = [name for name in ("lat_deg", "lon_deg", "alt_m") if math.isnan(getattr(item, name))]
        for name in unset:
            changes[name] = 0.0
        if unset:
            said.append("x/y/z as 0, as the wire carries them" if len(unset) == 3
                        else f"{'/'.join(_XYZ[name] for name in unset)} as 0, as the wire carries it")
    if not changes:
        return item, None, None
    note = f"item {item.seq} {command_name(item.command)}: not given (null) in the file, read {'; '.join(said)}"
    return replace(item, **changes), note, None  # type: ignore[arg-type]


_XYZ = {"lat_deg": "x", "lon_deg": "y", "alt_m": "z"}


def _float32_problem(item: MissionItem) -> str | None:
    for label, value in (("param1", item.param1), ("param2", item.param2), ("param3", item.param3),
                         ("param4", item.param4), ("z (altitude)", item.alt_m)):
        if abs(value) > FLOAT32_MAX:
            return f"{label} {value!r} is beyond the float32 range a MAVLink mission item carries"
    return None


def _int32_problem(item: MissionItem, scale: float) -> str | None:
    for label, value in (("x (param5)", item.lat_deg), ("y (param6)", item.lon_deg)):
        if math.isfinite(value) and not -_INT32 <= round(value * scale) < _INT32:
            return f"{label} {value!r} does not fit the 32-bit integer MISSION_ITEM_INT carries"
    return None


def _nan_problem(item: MissionItem) -> str | None:
    for number, value in enumerate(item.params, start=1):
        if math.isnan(value) and number not in NAN_KEPT.get(item.command, set()):
            return f"param{number} is NaN (not given) where MAVLink needs a number"
    return None


def _within(label: str, value: float, low: float, high: float, unit: str) -> str | None:
    if low <= value <= high:
        return None
    return f"{label} {value!r} {unit} is outside [{low:g}, {high:g}] {unit}"


def _command_problem(item: MissionItem) -> str | None:
    command, name = item.command, command_name(item.command)
    if command in LOITER_COMMANDS:
        radius = loiter_radius(item)
        if abs(radius) > MAX_RADIUS_M:
            return f"{name}: loiter radius {radius!r} m is beyond {MAX_RADIUS_M:g} m"
    if command == Cmd.NAV_LOITER_TURNS:
        problem = _within("turns", item.param1, 0.0, MAX_TURNS, "turns")
        return problem and f"{name}: {problem} (ArduPilot stores at most {MAX_TURNS:g})"
    if command == Cmd.NAV_LOITER_TIME:
        problem = _within("loiter time", item.param1, 0.0, MAX_LOITER_TIME_S, "s")
        return problem and f"{name}: {problem} (ArduPilot stores whole seconds in 16 bits)"
    if command == Cmd.NAV_WAYPOINT:
        if not 0.0 <= item.param2 <= MAX_RADIUS_M:
            return f"{name}: acceptance radius {item.param2!r} m is outside [0, {MAX_RADIUS_M:g}] m"
        if abs(item.param3) > MAX_RADIUS_M:
            return f"{name}: pass-by radius {item.param3!r} m is beyond {MAX_RADIUS_M:g} m"
    if command == Cmd.DO_CHANGE_SPEED:
        speed, throttle = item.param2, item.param3
        if speed not in (-2.0, -1.0, 0.0) and not 0.0 < speed <= MAX_SPEED_M_S:
            return (f"{name}: speed {speed!r} m/s is outside (0, {MAX_SPEED_M_S:g}] m/s "
                    "(-1 = no change, -2 = the default speed)")
        if throttle not in (-2.0, -1.0) and not 0.0 <= throttle <= 100.0:
            return f"{name}: throttle {throttle!r} % is outside [0, 100] % (-1 = no change)"
    return None


def value_problem(item: MissionItem, has_location: bool, xy_scale: float) -> str | None:
    """Why a number of ``item`` cannot be flown or sent, or None. ``has_location``: its
    x/y/z is a position; ``xy_scale``: 1e7 in the global frames (degE7 on the wire), else 1."""
    problem = _nan_problem(item)
    if problem is None and has_location:
        problem = _within("altitude", item.alt_m, ALT_MIN_M, ALT_MAX_M, "m")
        problem = problem and f"{command_name(item.command)}: {problem}"
    problem = problem or _float32_problem(item)
    if problem is None and not has_location:
        problem = _int32_problem(item, xy_scale)
    return problem or _command_problem(item)
