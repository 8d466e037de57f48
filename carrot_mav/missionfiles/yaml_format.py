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

YAML anchors/aliases are refused (a mission does not need them, and they allow
"billion laughs" files). The writer writes positions as lat/lon and raw params with
shortest round-trip floats, so that reading back gives equal items.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import yaml

from carrot_mav.geo import GeoPoint
from carrot_mav.mission import (
    NAV_POSITION_COMMANDS,
    Frame,
    Mission,
    MissionItem,
    StartState,
    command_name,
    is_known_command,
)
from carrot_mav.missionfiles.common import (
    MAX_ITEMS,
    as_float,
    check_items,
    decode_text,
    fail,
    make_item,
    unknown_home,
)
from carrot_mav.missionfiles.yaml_items import ItemContext, decode_item

_TOP_KEYS = ("origin", "start", "hold_last_leg", "first_item_is_leg_start", "duration_s", "config",
             "items")
_ORIGIN_KEYS = ("lat_deg", "lon_deg", "alt_m", "current")
_START_KEYS = ("north_m", "east_m", "course_deg", "alt_m", "airspeed_m_s")


class _LineMap(dict):
    """A mapping that remembers the line it starts on."""

    __slots__ = ("line",)


class _Loader(yaml.SafeLoader):
    """Safe YAML loader: no aliases, no duplicate keys, mappings carry their line."""

    def compose_node(self, parent, index):  # type: ignore[no-untyped-def]
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            raise yaml.composer.ComposerError(None, None, "aliases (*name) are not allowed here", mark)
        return super().compose_node(parent, index)


def _construct_map(loader: _Loader, node: yaml.MappingNode) -> _LineMap:
    loader.flatten_mapping(node)
    data = _LineMap()
    data.line = node.start_mark.line + 1
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            duplicate = key in data
        except TypeError:
            raise yaml.constructor.ConstructorError(None, None, "a key must be a plain value",
                                                    key_node.start_mark) from None
        if duplicate:
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
        data[key] = loader.construct_object(value_node, deep=True)
    return data


_Loader.add_constructor("tag:yaml.org,2002:map", _construct_map)


def _parse(text: str, source: str) -> object:
    try:
        return yaml.load(text, Loader=_Loader)  # a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        fail(f"YAML syntax error: {exc.problem or exc.context}", source, line=mark.line + 1 if mark else None)
    except (yaml.YAMLError, ValueError, TypeError, OverflowError, RecursionError) as exc:
        fail(f"YAML error: {type(exc).__name__}: {str(exc)[:100]}", source)


def _mapping(value: object, path: str, source: str, keys: tuple[str, ...], line: int | None) -> Mapping:
    if not isinstance(value, Mapping):
        fail(f"{path}: must be a mapping, got {type(value).__name__}", source, line=line)
    where = getattr(value, "line", line)
    for key in value:
        if key not in keys:
            fail(f"{path}: unknown key {key!r} (allowed: {', '.join(keys)})"[:300], source, line=where)
    return value


def _number(mapping: Mapping, key: str, path: str, source: str, *, positive: bool = False) -> float:
    value = as_float(mapping[key])
    if value is None or not math.isfinite(value) or (positive and value <= 0):
        need = "a finite number > 0" if positive else "a finite number"
        message = f"{path}.{key}: must be {need}, got {mapping[key]!r}"[:200]
        fail(message, source, line=getattr(mapping, "line", None))
    return value


def _origin(document: Mapping, source: str) -> tuple[GeoPoint | None, MissionItem]:
    if "origin" not in document:
        return None, unknown_home()
    origin = _mapping(document["origin"], "origin", source, _ORIGIN_KEYS, getattr(document, "line", None))
    line = getattr(origin, "line", None)
    for key in ("lat_deg", "lon_deg"):
        if key not in origin:
            fail(f"origin: missing key '{key}'", source, line=line)
    lat, lon = (_number(origin, key, "origin", source) for key in ("lat_deg", "lon_deg"))
    alt = _number(origin, "alt_m", "origin", source) if "alt_m" in origin else 0.0
    current = origin.get("current", False)
    if not isinstance(current, bool):
        fail("origin.current: must be true or false", source, line=line)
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
    start = _mapping(document["start"], "start", source, _START_KEYS, getattr(document, "line", None))
    values = {key: _number(start, key, "start", source, positive=key == "airspeed_m_s") for key in start}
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
            if not isinstance(document[flag], bool):
                fail(f"{flag}: must be true or false", source, line=document.line)
            options[flag] = document[flag]
    if "duration_s" in document:
        options["duration_s"] = _number(document, "duration_s", "<top>", source, positive=True)
    if "config" in document:
        if not isinstance(document["config"], Mapping):
            fail("config: must be a mapping of config overrides", source, line=document.line)
        options["config_overrides"] = _plain(document["config"])
    return options


def loads_yaml(data: str | bytes, source: str = "<string>") -> Mission:
    """Read a YAML mission (text or bytes) into a Mission."""
    document = _parse(decode_text(data, source), source)
    if document is None:
        fail("the file is empty", source)
    document = _mapping(document, "<top>", source, _TOP_KEYS, 1)
    if "items" not in document:
        fail("missing key 'items'", source, line=document.line)
    entries = document["items"]
    if not isinstance(entries, list):
        fail("items: must be a list of items", source, line=document.line)
    if len(entries) > MAX_ITEMS:
        fail(f"too many items ({len(entries)}; the limit is {MAX_ITEMS})", source)
    origin, home = _origin(document, source)
    start, options = _start(document, source), _options(document, source)
    items, lines = [home], [getattr(document.get("origin"), "line", None)]
    for index, entry in enumerate(entries):
        line = getattr(entry, "line", None)
        items.append(decode_item(entry, ItemContext(source=source, index=index, line=line, origin=origin)))
        lines.append(line)
    check_items(items, source, lines)
    return Mission(items=tuple(items), source=source, start=start, **options)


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
    entry: dict = {"command": command_name(item.command) if is_known_command(item.command) else item.command}
    if item.frame != Frame.GLOBAL_RELATIVE_ALT:
        entry["frame"] = item.frame
    positioned = item.command in NAV_POSITION_COMMANDS or _set(item.lat_deg) or _set(item.lon_deg)
    if positioned:
        entry["lat_deg"], entry["lon_deg"] = item.lat_deg, item.lon_deg
    if positioned or _set(item.alt_m):
        entry["alt_m"] = item.alt_m
    for index, value in enumerate(item.params, start=1):
        if _set(value):
            entry[f"param{index}"] = value
    if not item.autocontinue:
        entry["autocontinue"] = False
    if item.current:
        entry["current"] = True
    return entry


def _start_document(start: StartState) -> dict:
    entry: dict = {"north_m": start.north_m, "east_m": start.east_m}
    if start.course_rad is not None:
        entry["course_deg"] = _degrees_for(start.course_rad)
    for key in ("alt_m", "airspeed_m_s"):
        if getattr(start, key) is not None:
            entry[key] = getattr(start, key)
    return entry


def dumps_yaml(mission: Mission) -> str:
    """Write a Mission as our YAML (home -> ``origin``; home's frame/params are not kept)."""
    document: dict = {}
    home = mission.items[0]
    if _set(home.lat_deg) or _set(home.lon_deg) or _set(home.alt_m) or home.current:
        document["origin"] = {"lat_deg": home.lat_deg, "lon_deg": home.lon_deg, "alt_m": home.alt_m}
        if home.current:
            document["origin"]["current"] = True
    if mission.start is not None:
        document["start"] = _start_document(mission.start)
    if mission.hold_last_leg:
        document["hold_last_leg"] = True
    if mission.first_item_is_leg_start:
        document["first_item_is_leg_start"] = True
    if mission.duration_s is not None:
        document["duration_s"] = mission.duration_s
    if mission.config_overrides is not None:
        document["config"] = mission.config_overrides
    document["items"] = [_item_document(item) for item in mission.items[1:]]
    body = yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=110)
    return "# carrot_mav mission (format: missions/README.md)\n" + body
