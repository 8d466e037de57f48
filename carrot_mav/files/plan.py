"""Reading QGroundControl ``.plan`` files (JSON).

Read: ``mission.plannedHomePosition`` [lat, lon, alt] becomes item 0 (frame 0,
NAV_WAYPOINT); ``mission.items`` become items 1..N in file order, with survey and
corridor-scan ComplexItems replaced by the SimpleItems QGroundControl stored for them
under ``TransectStyleComplexItem.Items``. Structure scans and landing patterns store no
items and are refused. ``null`` = not given: kept as NaN where MAVLink allows it, else
read as its default with a note (``item_values``). Items in QGroundControl's older
formats (``coordinate`` [lat, lon, alt] beside 4 ``params``, or ``param1``..``param4``
keys) are converted as QGroundControl converts them. A DO_JUMP's param1 in a .plan is
the target's ``doJumpId``; it is turned into the target's seq. ``//`` comments (PX4's
own test plans have them) are removed before parsing. ``geoFence`` and ``rallyPoints``
are kept in the Mission (``plan_fence``).

One .plan detail is interpreted: an item in QGroundControl's "calculated above terrain"
altitude mode (AltitudeMode 3) whose AMSL altitude was never computed (params[6] null)
is read as a terrain-frame item (frame 10) at its planned ``Altitude`` above terrain,
which is what it asks for; any other NaN position is refused. Either way a note says
the item was planned above terrain.

Writing a .plan: ``plan_write``.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Literal, NoReturn, TypeVar, overload

from carrot_mav.core.mission import Cmd, Frame, Mission, MissionItem, command_name
from carrot_mav.files.jsontext import parse_json
from carrot_mav.files.mission_common import (
    LOCATION_COMMANDS,
    MAX_ITEMS,
    as_float,
    decode_text,
    fail,
    make_item,
    settle_items,
    whole,
)
from carrot_mav.files.plan_fence import load_fence, load_rally

_TRANSECT_TYPES = ("survey", "CorridorScan")
_REFUSED_TYPES = {
    "StructureScan": "a structure scan stores no generated items in the file (QGroundControl "
    "rebuilds them), and it is a multicopter pattern",
    "fwLandingPattern": "a landing pattern stores only its geometry, not items, and landing "
    "stays with the autopilot; use plain DO_LAND_START / loiter / NAV_LAND items instead",
    "vtolLandingPattern": "a landing pattern stores only its geometry, not items, and landing "
    "stays with the autopilot; use plain DO_LAND_START / loiter / NAV_LAND items instead",
}
_ALT_MODE_CALC_ABOVE_TERRAIN = 3
_T = TypeVar("_T")


class _Reader:
    """Typed access to JSON values, failing with the key path, file and item."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.notes: list[str] = []
        self.older_format = False

    def fail(self, path: str, message: str, item: int | None = None) -> NoReturn:
        fail(f"{path}: {message}", self.source, item=item)

    @overload
    def get(self, obj: dict, key: str, path: str, kind: type[_T], item: int | None = None,
            required: Literal[True] = True) -> _T: ...
    @overload
    def get(self, obj: dict, key: str, path: str, kind: type[_T], item: int | None = None,
            required: bool = True) -> _T | None: ...
    @overload
    def get(self, obj: dict, key: str, path: str, kind: tuple[type, ...], item: int | None = None,
            required: bool = True) -> object: ...

    def get(self, obj: dict, key: str, path: str, kind: type | tuple[type, ...], item: int | None = None,
            required: bool = True) -> object:
        """``obj[key]``, of type ``kind`` (a bool is not a number), else a failure naming the key
        path; a missing key fails when ``required``, else is None."""
        if key not in obj:
            if required:
                self.fail(path, f"missing key '{key}'", item)
            return None
        value = obj[key]
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            self.fail(f"{path}.{key}", f"must be {_kind_name(kind)}, got {_json_type(value)}", item)
        return value

    def integer(self, obj: dict, key: str, path: str, item: int | None, low: int, high: int,
                required: bool = True) -> int | None:
        value = self.get(obj, key, path, (int, float), item, required)
        if value is None:
            return None
        number = as_float(value)
        if number is None or not whole(number) or not low <= number <= high:
            self.fail(f"{path}.{key}", f"must be a whole number within [{low}, {high}], got {value!r}", item)
        return int(number)


def _kind_name(kind: type | tuple) -> str:
    names: dict[type, str] = {dict: "an object", list: "an array", str: "a string", bool: "true or false"}
    if isinstance(kind, tuple):
        return "a number"
    return names.get(kind, kind.__name__)


def _json_type(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true/false"
    names: dict[type, str] = {dict: "an object", list: "an array", str: "a string"}
    return names.get(type(value), "a number")


def _older_params(reader: _Reader, obj: dict, path: str, seq: int) -> list | None:
    """QGroundControl's older item formats as it converts them, or None for the current one:
    ``param1``..``param4`` keys (the first format) become ``params``; a ``coordinate``
    [lat, lon, alt] (the second) is appended to the 4 ``params`` as params 5-7."""
    if "params" not in obj and all(f"param{n}" in obj for n in (1, 2, 3, 4)):
        params: list | None = [obj[f"param{n}"] for n in (1, 2, 3, 4)]
    elif "coordinate" in obj:
        params = reader.get(obj, "params", path, list, seq)
    else:
        return None
    if "coordinate" not in obj:
        reader.fail(path, "missing key 'coordinate' (an item with param1..param4 keys also needs it)", seq)
    coordinate = reader.get(obj, "coordinate", path, list, seq)
    if len(params) != 4 or len(coordinate) != 3:  # type: ignore[arg-type]
        reader.fail(path, f"an item with a 'coordinate' must have 4 params and a [lat, lon, alt] coordinate, "
                    f"got {len(params)} and {len(coordinate)} values", seq)  # type: ignore[arg-type]
    reader.older_format = True
    return [*params, *coordinate]  # type: ignore[misc]


def _params(reader: _Reader, obj: dict, path: str, seq: int) -> list[float]:
    params = _older_params(reader, obj, path, seq)
    if params is None:
        params = reader.get(obj, "params", path, list, seq)
        if len(params) != 7:
            reader.fail(f"{path}.params", f"must hold 7 values, got {len(params)}", seq)
    values = []
    for index, value in enumerate(params):
        number = math.nan if value is None else as_float(value)
        if number is None or math.isinf(number):
            message = f"must be a finite number or null, got {value!r}"[:120]
            reader.fail(f"{path}.params[{index}]", message, seq)
        values.append(number)
    return values


def _simple(reader: _Reader, obj: object, path: str, seq: int) -> tuple[MissionItem, int | None]:
    if not isinstance(obj, dict):
        reader.fail(path, f"must be an object, got {_json_type(obj)}", seq)
    kind = reader.get(obj, "type", path, str, seq, required=False)
    if kind not in (None, "SimpleItem", "missionItem"):  # "missionItem": QGroundControl's first format
        reader.fail(f"{path}.type", f"expected 'SimpleItem', got {kind!r}"[:120], seq)
    command = reader.integer(obj, "command", path, seq, 0, 65535)
    frame = reader.integer(obj, "frame", path, seq, 0, 255)
    p1, p2, p3, p4, lat, lon, alt = _params(reader, obj, path, seq)
    autocontinue = reader.get(obj, "autoContinue", path, bool, seq)
    jump_id = reader.integer(obj, "doJumpId", path, seq, -(2**31), 2**31 - 1, required=False)
    calculated = obj.get("AltitudeMode") == _ALT_MODE_CALC_ABOVE_TERRAIN and command in LOCATION_COMMANDS
    planned = as_float(obj.get("Altitude")) if calculated else None
    if planned is not None and math.isfinite(planned):
        name = command_name(command)  # type: ignore[arg-type]
        if math.isnan(alt):
            reader.notes.append(f"item {seq} {name}: planned {planned:g} m above terrain "
                                "(QGroundControl AltitudeMode 3) with no AMSL altitude computed: read as "
                                "a terrain-frame item (frame 10)")
            frame, alt = Frame.GLOBAL_TERRAIN_ALT, planned
        else:
            reader.notes.append(f"item {seq} {name}: planned {planned:g} m above terrain "
                                f"(QGroundControl AltitudeMode 3); the file gives the AMSL altitude {alt:g} m "
                                "QGroundControl computed from its terrain data, and that is what is flown")
    item = make_item(reader.source, seq=seq, frame=frame, command=command, param1=p1, param2=p2,
                     param3=p3, param4=p4, lat_deg=lat, lon_deg=lon, alt_m=alt, autocontinue=autocontinue)
    return item, jump_id


def _complex(reader: _Reader, obj: dict, path: str, first_seq: int) -> list[tuple[MissionItem, int | None]]:
    kind = reader.get(obj, "complexItemType", path, str, first_seq)
    if kind in _REFUSED_TYPES:
        reader.fail(path, f"complexItemType {kind!r} is not supported: {_REFUSED_TYPES[kind]}", first_seq)
    if kind not in _TRANSECT_TYPES:
        reader.fail(path, f"unknown complexItemType {kind!r}"[:120], first_seq)
    transect = reader.get(obj, "TransectStyleComplexItem", path, dict, first_seq)
    inner = f"{path}.TransectStyleComplexItem"
    generated = reader.get(transect, "Items", inner, list, first_seq)
    if not generated:
        reader.fail(f"{inner}.Items", f"the {kind} holds no generated items (save it again with "
                    "QGroundControl)", first_seq)
    if first_seq + len(generated) > MAX_ITEMS + 1:
        fail(f"too many items (the limit is {MAX_ITEMS})", reader.source)
    return [_simple(reader, entry, f"{inner}.Items[{j}]", first_seq + j)
            for j, entry in enumerate(generated)]


def _expand(reader: _Reader, entries: list) -> tuple[list[MissionItem], list[int | None], list[str]]:
    items: list[MissionItem] = []
    jump_ids: list[int | None] = []
    paths: list[str] = []
    for index, entry in enumerate(entries):
        path, seq = f"mission.items[{index}]", len(items) + 1
        if seq > MAX_ITEMS:
            fail(f"too many items (the limit is {MAX_ITEMS})", reader.source)
        if isinstance(entry, dict) and entry.get("type") == "ComplexItem":
            produced = _complex(reader, entry, path, seq)
            paths += [f"{path} (generated item {j})" for j in range(len(produced))]
        else:
            if isinstance(entry, dict):
                reader.get(entry, "type", path, str, seq)
            produced = [_simple(reader, entry, path, seq)]
            paths.append(path)
        for item, jump_id in produced:
            items.append(item)
            jump_ids.append(jump_id)
    return items, jump_ids, paths


def _resolve_jumps(reader: _Reader, items: list[MissionItem], jump_ids: list[int | None],
                   paths: list[str]) -> list[MissionItem]:
    seqs_by_id: dict[int, list[int]] = {}
    for item, jump_id in zip(items, jump_ids):
        if jump_id is not None:
            seqs_by_id.setdefault(jump_id, []).append(item.seq)
    resolved = []
    for item, path in zip(items, paths):
        if item.command == Cmd.DO_JUMP:
            if not whole(item.param1):
                reader.fail(path, f"DO_JUMP doJumpId {item.param1!r} is not a whole number", item.seq)
            targets = seqs_by_id.get(int(item.param1), [])
            if not targets:
                reader.fail(path, f"DO_JUMP to doJumpId {int(item.param1)}: no item has that doJumpId",
                            item.seq)
            if len(targets) > 1:
                reader.fail(path, f"DO_JUMP to doJumpId {int(item.param1)}, which items {targets} all use",
                            item.seq)
            item = replace(item, param1=float(targets[0]))
        resolved.append(item)
    return resolved


def _home(reader: _Reader, mission: dict) -> MissionItem:
    home = reader.get(mission, "plannedHomePosition", "mission", list, 0)
    numbers = [as_float(value) for value in home]
    if len(numbers) != 3 or any(n is None or not math.isfinite(n) for n in numbers):
        reader.fail("mission.plannedHomePosition", f"must be [lat, lon, alt] numbers, got {home!r}"[:120], 0)
    lat, lon, alt = numbers
    return make_item(reader.source, seq=0, frame=Frame.GLOBAL, command=Cmd.NAV_WAYPOINT,
                     lat_deg=lat, lon_deg=lon, alt_m=alt)


def loads_plan(data: str | bytes, source: str = "<string>") -> Mission:
    """Read a QGroundControl ``.plan`` (text or bytes) into a Mission."""
    document = parse_json(decode_text(data, source), source)
    reader = _Reader(source)
    if not isinstance(document, dict):
        fail(f"a .plan must be a JSON object, got {_json_type(document)}", source)
    if document.get("fileType") != "Plan":
        found = f"{document.get('fileType')!r}"[:60]
        fail(f"not a QGroundControl plan: fileType must be 'Plan', got {found}", source)
    mission = reader.get(document, "mission", "<top>", dict)
    version = mission.get("version", 2)
    if version != 2:
        fail(f"mission.version {version!r} is not supported (only version 2)"[:120], source)
    entries = reader.get(mission, "items", "mission", list)
    items, jump_ids, paths = _expand(reader, entries)
    home = _home(reader, mission)
    items = [home, *_resolve_jumps(reader, items, jump_ids, paths)]
    items, notes = settle_items(items, source)
    if reader.older_format:
        notes.insert(0, "items in QGroundControl's older format ('coordinate' and 4 params) were converted "
                     "as QGroundControl converts them")
    return Mission(items=tuple(items), source=source, fence=load_fence(document, source),
                   rally_points=load_rally(document, source), notes=tuple(reader.notes + notes))
