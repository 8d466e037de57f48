"""One item of a YAML mission: command names, positions and friendly parameter names.

An item is a mapping. ``command`` is a MAV_CMD name (``NAV_WAYPOINT``, also without its
``NAV_`` / ``DO_`` / ``CONDITION_`` prefix when that is unambiguous, ``MAV_CMD_`` prefix
allowed, any case) or a number. A position is ``lat_deg``/``lon_deg`` or
``north_m``/``east_m`` about the mission's origin; ``alt_m`` is in the item's frame
(default 3, above home). Parameters are raw ``param1``..``param4`` or the friendly names
in ``FRIENDLY`` (each stands for one raw parameter; giving both is an error).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import NoReturn

from carrot_mav.core.geo import GeoPoint, ne_to_geodetic
from carrot_mav.core.mav_cmd import MAV_CMD_NAMES
from carrot_mav.core.mission import NAV_POSITION_COMMANDS, Cmd, Frame, MissionItem
from carrot_mav.files.mission_common import as_float, fail, frame_problem, make_item, whole

FRIENDLY: dict[int, dict[str, int]] = {
    Cmd.NAV_WAYPOINT: {"hold_s": 1, "acceptance_radius_m": 2, "pass_radius_m": 3, "yaw_deg": 4},
    Cmd.NAV_LOITER_UNLIM: {"radius_m": 3, "yaw_deg": 4},
    Cmd.NAV_LOITER_TURNS: {"turns": 1, "radius_m": 3},
    Cmd.NAV_LOITER_TIME: {"time_s": 1, "radius_m": 3},
    Cmd.NAV_LOITER_TO_ALT: {"heading_required": 1, "radius_m": 2},
    Cmd.NAV_TAKEOFF: {"pitch_deg": 1},
    Cmd.NAV_LAND: {"abort_alt_m": 1},
    Cmd.DO_JUMP: {"target": 1, "repeat": 2},
    Cmd.DO_CHANGE_SPEED: {"speed_type": 1, "speed_m_s": 2, "throttle_pct": 3},
}
"""Friendly parameter names per command -> the raw parameter (1..4) each one sets."""

_LOITERS = frozenset({Cmd.NAV_LOITER_UNLIM, Cmd.NAV_LOITER_TURNS, Cmd.NAV_LOITER_TIME, Cmd.NAV_LOITER_TO_ALT})
_BASE_KEYS = ("command", "frame", "lat_deg", "lon_deg", "north_m", "east_m", "alt_m",
              "param1", "param2", "param3", "param4", "autocontinue", "current")
_SPEED_TYPES = {"airspeed": 0.0, "groundspeed": 1.0}  # MAVLink SPEED_TYPE
_DIRECTIONS = {"cw": 1.0, "clockwise": 1.0, "ccw": -1.0, "counter-clockwise": -1.0, "counterclockwise": -1.0}
_FRAME_NAMES = {frame.name: int(frame) for frame in Frame}
MAX_LOCAL_M = 1.0e6
"""Largest north/east distance from the origin accepted [m] (1000 km)."""


def _command_names() -> dict[str, int]:
    names = {name: number for number, name in MAV_CMD_NAMES.items()}
    short: dict[str, list[int]] = {}
    for number, name in MAV_CMD_NAMES.items():
        for prefix in ("NAV_", "DO_", "CONDITION_"):
            if name.startswith(prefix):
                short.setdefault(name[len(prefix):], []).append(number)
    for name, numbers in short.items():
        if len(numbers) == 1 and name not in names:
            names[name] = numbers[0]
    return names


COMMAND_NUMBERS = _command_names()
"""Upper-case command name (full or unambiguous short) -> MAV_CMD number."""


@dataclass(frozen=True, kw_only=True, slots=True)
class ItemContext:
    """Where an item is: for error messages, and the origin for north/east positions."""

    source: str
    index: int
    line: int | None
    origin: GeoPoint | None
    key_lines: Mapping[object, int] = field(default_factory=dict)

    @property
    def seq(self) -> int:
        """The item's mission seq (home is 0, so items[0] is seq 1)."""
        return self.index + 1

    def fail(self, key: object, message: str, *, at: object = None) -> NoReturn:
        """Fail at ``items[index].key``, on the line of key ``at`` (default ``key``) when known."""
        path = f"items[{self.index}]" + (f".{key}" if key else "")
        at = key if at is None else at
        line = self.key_lines.get(at, self.line) if at is not None else self.line
        fail(f"{path}: {message}", self.source, line=line, item=self.seq)


def _number(ctx: ItemContext, entry: Mapping, key: str, *, allow_nan: bool = False) -> float:
    value = as_float(entry[key])
    if value is None or math.isinf(value) or (math.isnan(value) and not allow_nan):
        ctx.fail(key, f"must be a finite number, got {entry[key]!r}"[:160])
    return value


def _enum(ctx: ItemContext, entry: Mapping, key: str, table: Mapping[str, int | float],
          what: str) -> int | float:
    value = entry[key]
    if isinstance(value, int) and not isinstance(value, bool) and value in table.values():
        return value
    if isinstance(value, str):
        name = value.strip().upper().removeprefix("MAV_CMD_").removeprefix("MAV_FRAME_")
        for candidate in (value.strip().lower(), name):
            if candidate in table:
                return table[candidate]
    ctx.fail(key, f"unknown {what} {value!r}"[:160])


def _command(ctx: ItemContext, entry: Mapping) -> int:
    if "command" not in entry:
        ctx.fail(None, "missing key 'command'")
    value = entry["command"]
    if isinstance(value, int) and not isinstance(value, bool):
        return value  # any number: unknown ones are reported by the common checks
    return int(_enum(ctx, entry, "command", COMMAND_NUMBERS, "command name"))


def _frame(ctx: ItemContext, entry: Mapping) -> int:
    if "frame" not in entry:
        return int(Frame.GLOBAL_RELATIVE_ALT)
    value = entry["frame"]
    frame = value if isinstance(value, int) and not isinstance(value, bool) else int(
        _enum(ctx, entry, "frame", _FRAME_NAMES, "frame"))
    problem = frame_problem(frame)
    if problem:
        ctx.fail("frame", problem)
    return frame


def _position(ctx: ItemContext, entry: Mapping, command: int) -> tuple[float, float] | None:
    has_geo = [key in entry for key in ("lat_deg", "lon_deg")]
    has_ne = [key in entry for key in ("north_m", "east_m")]
    if any(has_geo) and any(has_ne):
        ctx.fail(None, "give lat_deg/lon_deg or north_m/east_m, not both")
    for pair, keys in ((has_geo, "lat_deg and lon_deg"), (has_ne, "north_m and east_m")):
        if any(pair) and not all(pair):
            ctx.fail(None, f"give both {keys}")
    if all(has_geo):
        return _number(ctx, entry, "lat_deg", allow_nan=True), _number(ctx, entry, "lon_deg", allow_nan=True)
    if all(has_ne):
        if ctx.origin is None:
            ctx.fail(None, "north_m/east_m need an 'origin' at the top of the file")
        north, east = _number(ctx, entry, "north_m"), _number(ctx, entry, "east_m")
        for key, value in (("north_m", north), ("east_m", east)):
            if abs(value) > MAX_LOCAL_M:
                ctx.fail(key, f"{value!r} m is too far from the origin (the limit is {MAX_LOCAL_M:.0f} m)")
        lat, lon = ne_to_geodetic(north, east, ctx.origin)
        return float(lat), float(lon)
    if command in NAV_POSITION_COMMANDS:
        ctx.fail(None, f"a {MAV_CMD_NAMES.get(command)} needs a position (lat_deg/lon_deg or north_m/east_m)")
    return None


def _friendly_value(ctx: ItemContext, entry: Mapping, key: str) -> float:
    if key == "speed_type":
        return float(_enum(ctx, entry, key, _SPEED_TYPES, "speed type (airspeed or groundspeed)"))
    if key == "heading_required":
        if not isinstance(entry[key], bool):
            ctx.fail(key, "must be true or false")
        return float(entry[key])
    value = _number(ctx, entry, key)
    if key == "target" and (not whole(value) or value < 1):
        ctx.fail(key, f"must be a whole item number >= 1, got {entry[key]!r}")
    if key == "repeat" and (not whole(value) or value < -1):
        ctx.fail(key, f"must be a whole number >= -1 (-1 = forever), got {entry[key]!r}")
    return value


def _params(ctx: ItemContext, entry: Mapping, command: int) -> list[float]:
    params = [0.0, 0.0, 0.0, 0.0]
    given: dict[int, str] = {}
    friendly = FRIENDLY.get(command, {})
    for key in entry:
        if key in friendly or (isinstance(key, str) and key.startswith("param") and key in _BASE_KEYS):
            index = friendly[key] if key in friendly else int(key[5:])
            if index in given:
                ctx.fail(key, f"sets param{index}, which '{given[index]}' sets already")
            given[index] = key
            params[index - 1] = (_friendly_value(ctx, entry, key) if key in friendly
                                 else _number(ctx, entry, key, allow_nan=True))
    if command == Cmd.DO_CHANGE_SPEED and "speed_m_s" in entry and 3 not in given:
        params[2] = -1.0  # MAVLink: throttle -1 = no change
    if "direction" in entry:
        if "radius_m" not in entry:
            ctx.fail("direction", "needs radius_m (or give a signed raw radius)")
        sign = _enum(ctx, entry, "direction", _DIRECTIONS, "direction (cw or ccw)")
        radius_index = friendly["radius_m"] - 1
        if params[radius_index] < 0:
            ctx.fail("direction", "radius_m is negative already (negative = counter-clockwise)")
        params[radius_index] *= sign
    return params


def _check_keys(ctx: ItemContext, entry: Mapping, command: int) -> None:
    allowed = [*_BASE_KEYS, *FRIENDLY.get(command, {})]
    if command in _LOITERS:
        allowed.append("direction")
    for key in entry:
        if key not in allowed:
            name = MAV_CMD_NAMES.get(command, f"command {command}")
            ctx.fail(None, f"unknown key {key!r} for {name} (allowed: {', '.join(allowed)})"[:400], at=key)


def _flag(ctx: ItemContext, entry: Mapping, key: str, default: bool) -> bool:
    value = entry.get(key, default)
    if not isinstance(value, bool):
        ctx.fail(key, f"must be true or false, got {value!r}"[:160])
    return value


def decode_item(entry: object, ctx: ItemContext) -> MissionItem:
    """One YAML item mapping -> MissionItem (seq = index + 1)."""
    if not isinstance(entry, Mapping):
        ctx.fail(None, f"an item must be a mapping, got {type(entry).__name__}")
    command = _command(ctx, entry)
    _check_keys(ctx, entry, command)
    frame = _frame(ctx, entry)
    position = _position(ctx, entry, command)
    lat, lon = position if position is not None else (0.0, 0.0)
    alt = _number(ctx, entry, "alt_m", allow_nan=True) if "alt_m" in entry else None
    if alt is None and command in NAV_POSITION_COMMANDS:
        ctx.fail(None, f"a {MAV_CMD_NAMES.get(command)} needs alt_m")
    p1, p2, p3, p4 = _params(ctx, entry, command)
    return make_item(ctx.source, ctx.line, seq=ctx.seq, frame=frame, command=command,
                     param1=p1, param2=p2, param3=p3, param4=p4, lat_deg=lat, lon_deg=lon,
                     alt_m=0.0 if alt is None else alt,
                     autocontinue=_flag(ctx, entry, "autocontinue", True),
                     current=_flag(ctx, entry, "current", False))
