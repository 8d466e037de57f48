"""The project's own YAML missions (documented, with an example, in missions/README.md).

Top-level keys, all but ``items`` optional; any other key is an error:

- ``origin: {lat_deg, lon_deg, alt_m}``: home, item 0 (``alt_m`` above mean sea level,
  default 0; ``current: true`` only to carry a WPL home row's flag). Without it home is
  all zeros, and items must use lat_deg/lon_deg.
- ``start: {north_m, east_m, course_deg, alt_m, airspeed_m_s}``: simulation start state.
- ``hold_last_leg: bool``, ``first_item_is_leg_start: bool`` (the first leg runs from
  item 1 rather than from the start position: the paper's line W_i -> W_i+1),
  ``duration_s: number > 0``, ``config: {...}`` (config overrides, passed on untouched;
  the config loader validates them).
- ``items: [...]``: items 1..N, see ``yaml_items``.
- ``fence: {...}``, ``rally_points: [...]``: a geofence and rally points, see ``yaml_fence``.

YAML anchors/aliases are refused (a mission does not need them, and they allow
"billion laughs" files; the loader is carrot_mav.files.yaml_lines). The writer writes
positions as lat/lon and raw params with shortest round-trip floats, so that reading back
gives equal items.

This module owns the top-level keys (origin, start, options) and the writer; the items are
``yaml_items``, the fence and rally points ``yaml_fence``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import yaml

from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import (
    NAV_POSITION_COMMANDS,
    Frame,
    Mission,
    MissionItem,
    StartState,
    command_name,
    is_known_command,
)
from carrot_mav.files.item_values import ALT_MAX_M, ALT_MIN_M, MAX_SPEED_M_S
from carrot_mav.files.mission_common import (
    MAX_ITEMS,
    as_float,
    decode_text,
    fail,
    make_item,
    settle_items,
    unknown_home,
)
from carrot_mav.files.yaml_fence import fence_yaml, load_fence_yaml, load_rally_yaml
from carrot_mav.files.yaml_items import MAX_LOCAL_M, ItemContext, decode_item
from carrot_mav.files.yaml_lines import line_of, parse_yaml

_TOP_KEYS = ("origin", "start", "hold_last_leg", "first_item_is_leg_start", "duration_s", "config",
             "items", "fence", "rally_points")
_ORIGIN_KEYS = ("lat_deg", "lon_deg", "alt_m", "current")
_START_KEYS = ("north_m", "east_m", "course_deg", "alt_m", "airspeed_m_s")


def _mapping(parent: Mapping, key: str, source: str, keys: tuple[str, ...]) -> Mapping:
    """``parent[key]`` checked to be a mapping holding only ``keys``."""
    value = parent[key]
    if not isinstance(value, Mapping):
        fail(f"{key}: must be a mapping, got {type(value).__name__}", source, line=line_of(parent, key))
    _known_keys(value, key, source, keys)
    return value


def _known_keys(mapping: Mapping, path: str, source: str, keys: tuple[str, ...]) -> None:
    for key in mapping:
        if key not in keys:
            fail(f"{path}: unknown key {key!r} (allowed: {', '.join(keys)})"[:300], source,
                 line=line_of(mapping, key))


def _number(mapping: Mapping, key: str, path: str, source: str, *, positive: bool = False) -> float:
    value = as_float(mapping[key])
    if value is None or not math.isfinite(value) or (positive and value <= 0):
        need = "a finite number > 0" if positive else "a finite number"
        fail(f"{path}{key}: must be {need}, got {mapping[key]!r}"[:200], source, line=line_of(mapping, key))
    return value


def _flag(mapping: Mapping, key: str, path: str, source: str) -> bool:
    if not isinstance(mapping[key], bool):
        fail(f"{path}{key}: must be true or false, got {mapping[key]!r}"[:200], source, line=line_of(mapping, key))
    return mapping[key]


def _origin(document: Mapping, source: str) -> tuple[GeoPoint | None, MissionItem]:
    if "origin" not in document:
        return None, unknown_home()
    origin = _mapping(document, "origin", source, _ORIGIN_KEYS)
    line = line_of(origin)
    for key in ("lat_deg", "lon_deg"):
        if key not in origin:
            fail(f"origin: missing key '{key}'", source, line=line)
    lat, lon = (_number(origin, key, "origin.", source) for key in ("lat_deg", "lon_deg"))
    alt = _number(origin, "alt_m", "origin.", source) if "alt_m" in origin else 0.0
    current = _flag(origin, "current", "origin.", source) if "current" in origin else False
    try:
        point = GeoPoint(lat_deg=lat, lon_deg=lon, alt_m=alt)
    except ValueError as exc:
        fail(f"origin: {exc}", source, line=line)
    home = make_item(source, line, seq=0, frame=Frame.GLOBAL, command=16, lat_deg=lat, lon_deg=lon,
                     alt_m=alt, current=current)
    return point, home


def _start(document: Mapping, source: str) -> StartState | None:
    if "start" not in document:
        return None
    start = _mapping(document, "start", source, _START_KEYS)
    values = {key: _number(start, key, "start.", source, positive=key == "airspeed_m_s") for key in start}
    limits = {"airspeed_m_s": (0.0, MAX_SPEED_M_S), "alt_m": (ALT_MIN_M, ALT_MAX_M),
              "north_m": (-MAX_LOCAL_M, MAX_LOCAL_M), "east_m": (-MAX_LOCAL_M, MAX_LOCAL_M)}
    for key, (low, high) in limits.items():
        if key in values and not low <= values[key] <= high:
            fail(f"start.{key}: {values[key]!r} is outside [{low:g}, {high:g}]", source, line=line_of(start, key))
    course = values.pop("course_deg", None)
    return StartState(course_rad=None if course is None else math.radians(course), **values)


def _plain(value: object) -> object:
    """Config overrides as plain dicts and lists."""
    if isinstance(value, Mapping):
        return {key: _plain(inner) for key, inner in value.items()}
    if isinstance(value, list):
        return [_plain(inner) for inner in value]
    return value


def _options(document: Mapping, source: str) -> dict:
    options: dict = {}
    for flag in ("hold_last_leg", "first_item_is_leg_start"):
        if flag in document:
            options[flag] = _flag(document, flag, "", source)
    if "duration_s" in document:
        options["duration_s"] = _number(document, "duration_s", "", source, positive=True)
    if "config" in document:
        if not isinstance(document["config"], Mapping):
            fail("config: must be a mapping of config overrides", source, line=line_of(document, "config"))
        options["config_overrides"] = _plain(document["config"])
    return options


def _items(document: Mapping, source: str, origin: GeoPoint | None,
           home: MissionItem) -> tuple[list[MissionItem], list[str]]:
    if "items" not in document:
        fail("missing key 'items'", source, line=line_of(document))
    entries = document["items"]
    if not isinstance(entries, list):
        fail("items: must be a list of items", source, line=line_of(document, "items"))
    if len(entries) > MAX_ITEMS:
        fail(f"too many items ({len(entries)}; the limit is {MAX_ITEMS})", source, line=line_of(document, "items"))
    items, lines = [home], [line_of(document.get("origin"))]
    for index, entry in enumerate(entries):
        context = ItemContext(source=source, index=index, line=line_of(entry), origin=origin,
                              key_lines=getattr(entry, "key_lines", {}))
        items.append(decode_item(entry, context))
        lines.append(context.line)
    return settle_items(items, source, lines)


def loads_yaml(data: str | bytes, source: str = "<string>") -> Mission:
    """Read a YAML mission (text or bytes) into a Mission."""
    document = parse_yaml(decode_text(data, source), source)
    if document is None:
        fail("the file is empty", source)
    if not isinstance(document, Mapping):
        fail(f"the file must hold a mapping (origin, items, ...), got {type(document).__name__}", source, line=1)
    _known_keys(document, "<top>", source, _TOP_KEYS)
    origin, home = _origin(document, source)
    start, options = _start(document, source), _options(document, source)
    items, notes = _items(document, source, origin, home)
    return Mission(items=tuple(items), source=source, start=start, notes=tuple(notes), **options,
                   fence=load_fence_yaml(document, source), rally_points=load_rally_yaml(document, source))


def _degrees_for(radians: float) -> float:
    """Degrees that read back (through math.radians) as exactly ``radians``, when one exists."""
    degrees = math.degrees(radians)
    for _ in range(4):
        back = math.radians(degrees)
        if back == radians:
            return degrees
        degrees = math.nextafter(degrees, math.inf if back < radians else -math.inf)
    return math.degrees(radians)


def _set(value: float) -> bool:
    return value != 0.0 or math.isnan(value)


def _item_document(item: MissionItem) -> dict:
    command = int(item.command)
    entry: dict = {"command": command_name(command) if is_known_command(command) else command}
    if item.frame != Frame.GLOBAL_RELATIVE_ALT:
        entry["frame"] = int(item.frame)
    positioned = command in NAV_POSITION_COMMANDS or _set(item.lat_deg) or _set(item.lon_deg)
    if positioned:
        entry["lat_deg"], entry["lon_deg"] = float(item.lat_deg), float(item.lon_deg)
    if positioned or _set(item.alt_m):
        entry["alt_m"] = float(item.alt_m)
    for index, value in enumerate(item.params, start=1):
        if _set(value):
            entry[f"param{index}"] = float(value)
    if not item.autocontinue:
        entry["autocontinue"] = False
    if item.current:
        entry["current"] = True
    return entry


def _start_document(start: StartState) -> dict:
    entry: dict = {"north_m": float(start.north_m), "east_m": float(start.east_m)}
    if start.course_rad is not None:
        entry["course_deg"] = _degrees_for(float(start.course_rad))
    for key in ("alt_m", "airspeed_m_s"):
        if getattr(start, key) is not None:
            entry[key] = float(getattr(start, key))
    return entry


def dumps_yaml(mission: Mission) -> str:
    """Write a Mission as our YAML (home -> ``origin``; home's frame/params are not kept)."""
    document: dict = {}
    home = mission.items[0] if mission.items else unknown_home()
    if _set(home.lat_deg) or _set(home.lon_deg) or _set(home.alt_m) or home.current:
        document["origin"] = {key: float(getattr(home, key)) for key in ("lat_deg", "lon_deg", "alt_m")}
        if home.current:
            document["origin"]["current"] = True
    if mission.start is not None:
        document["start"] = _start_document(mission.start)
    if mission.hold_last_leg:
        document["hold_last_leg"] = True
    if mission.first_item_is_leg_start:
        document["first_item_is_leg_start"] = True
    if mission.duration_s is not None:
        document["duration_s"] = float(mission.duration_s)
    if mission.config_overrides is not None:
        document["config"] = mission.config_overrides
    document["items"] = [_item_document(item) for item in mission.items[1:]]
    document.update(fence_yaml(mission.fence, mission.rally_points))
    body = yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=110)
    return "# carrot_mav mission (format: missions/README.md)\n" + body
