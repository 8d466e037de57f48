"""``QGC WPL`` waypoint text files (ArduPilot, MAVProxy, Mission Planner, QGroundControl).

Layout of ``QGC WPL 110``: a header line, then one row per item with 12 fields:
index, current, frame, command, param1-4, latitude, longitude, altitude, autocontinue.
Row 0 is home. Fields may be separated by tabs or any white space (pymavlink's reading;
QGroundControl insists on tabs), lines may end in CRLF, blank lines and ``#`` comment
lines (which MAVProxy writes) are skipped. The first row must be numbered 0 (home);
rows after it that are not numbered 1, 2, 3, ... are renumbered in file order, as
pymavlink's ``mavwp`` does (with a note; a DO_JUMP's target then counts items in file
order, as the autopilot counts them once the file is uploaded). Values not given
(``nan``) are settled as in every format (``item_values``).

Also read: ``QGC WPL 120`` (same columns, but no home row: an all-zero home is put in
front, so row r becomes item r + 1 and DO_JUMP targets move with it) and the old
``QGC WPL 100`` 13-column layout, read the way pymavlink's ``mavwp`` reads it.

The writer always writes ``QGC WPL 110`` with tabs and ``\\n`` line ends (as pymavlink
and MAVProxy do) and shortest round-trip floats, so that reading back gives equal items.
An item without a location gets 0 where its x/y/z is not given, as the wire carries it
(``nan`` there makes MAVProxy's upload fail).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from typing import NoReturn

from carrot_mav.core.mission import Cmd, Mission, MissionItem
from carrot_mav.files.mission_common import (
    MAX_ITEMS,
    decode_text,
    fail,
    has_location,
    make_item,
    settle_items,
    unknown_home,
)

_INT = re.compile(r"[+-]?\d+(?:\.0*)?\Z")
_FLOAT = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z|[+-]?(?:nan|inf|infinity)\Z", re.IGNORECASE)
_MAX_FIELD_CHARS = 64


@dataclass(frozen=True, kw_only=True, slots=True)
class _Layout:
    """Column of each field in one version's rows."""

    columns: int
    seq: int
    current: int
    frame: int
    command: int
    params: tuple[int, int, int, int]
    lat: int
    lon: int
    alt: int
    autocontinue: int


_V110 = _Layout(columns=12, seq=0, current=1, frame=2, command=3, params=(4, 5, 6, 7),
                lat=8, lon=9, alt=10, autocontinue=11)
# Old QGroundControl rows: seq, frame, action, orbit (param3), orbit direction (param4),
# param1, param2, current, x = longitude, y = latitude, z, yaw (unused), autocontinue.
_V100 = _Layout(columns=13, seq=0, current=7, frame=1, command=2, params=(5, 6, 3, 4),
                lat=9, lon=8, alt=10, autocontinue=12)
_LAYOUTS = {"100": _V100, "110": _V110, "120": _V110}


class _Row:
    """Parses the fields of one row, failing with the line and column named."""

    def __init__(self, fields: list[str], line: int, seq: int, source: str) -> None:
        self.fields, self.line, self.seq, self.source = fields, line, seq, source

    def fail(self, message: str) -> NoReturn:
        fail(message, self.source, line=self.line, item=self.seq)

    def _field(self, column: int, name: str, pattern: re.Pattern[str], kind: str) -> str:
        text = self.fields[column]
        if len(text) > _MAX_FIELD_CHARS or not pattern.match(text):
            self.fail(f"field {column + 1} ({name}) is not {kind}: {text[:_MAX_FIELD_CHARS]!r}")
        return text

    def integer(self, column: int, name: str, low: int, high: int) -> int:
        value = int(float(self._field(column, name, _INT, "a whole number")))
        if not low <= value <= high:
            self.fail(f"field {column + 1} ({name}) must be within [{low}, {high}], got {value}")
        return value

    def real(self, column: int, name: str) -> float:
        value = float(self._field(column, name, _FLOAT, "a number"))
        if math.isinf(value):
            self.fail(f"field {column + 1} ({name}) is not finite: {self.fields[column]!r}")
        return value


def _parse_row(fields: list[str], line: int, layout: _Layout, expected: int, source: str,
               seq_offset: int) -> tuple[MissionItem, int]:
    """One row -> (item ``expected``, the index the row gives); errors name item
    ``expected + seq_offset`` (its final seq)."""
    row = _Row(fields, line, expected + seq_offset, source)
    if len(fields) != layout.columns:
        row.fail(f"expected {layout.columns} fields, got {len(fields)}")
    label = row.integer(layout.seq, "index", 0, 2**16 - 1)
    if expected == 0 and label != 0:
        what = "home, numbered 0" if seq_offset == 0 else "numbered 0"
        row.fail(f"the first row must be {what}: expected index 0, got {label} (a file without a home row "
                 "is 'QGC WPL 120')")
    seq = expected
    command = row.integer(layout.command, "command", 0, 65535)
    if seq == 0 and seq_offset == 0 and command == 0:
        command = int(Cmd.NAV_WAYPOINT)  # Mission Planner writes its home row with command 0
    p1, p2, p3, p4 = (row.real(c, f"param{i + 1}") for i, c in enumerate(layout.params))
    return make_item(
        source, line, seq=seq,
        current=bool(row.integer(layout.current, "current", 0, 1)),
        frame=row.integer(layout.frame, "frame", 0, 255),
        command=command, param1=p1, param2=p2, param3=p3, param4=p4,
        lat_deg=row.real(layout.lat, "latitude"),
        lon_deg=row.real(layout.lon, "longitude"),
        alt_m=row.real(layout.alt, "altitude"),
        autocontinue=bool(row.integer(layout.autocontinue, "autocontinue", 0, 1)),
    ), label


def _version(first_line: str, source: str) -> str:
    words = first_line.split()
    if len(words) != 3 or words[:2] != ["QGC", "WPL"]:
        fail(f"not a waypoint file: the first line must be 'QGC WPL 110', got {first_line.strip()[:40]!r}",
             source, line=1)
    if words[2] not in _LAYOUTS:
        fail(f"unsupported waypoint file version {words[2][:20]!r} (read: 100, 110, 120)", source, line=1)
    return words[2]


def _shift_for_home(items: list[MissionItem]) -> list[MissionItem]:
    """WPL 120 has no home row: put an all-zero home first and renumber."""
    shifted = [unknown_home()]
    for item in items:
        moved = replace(item, seq=item.seq + 1)
        if item.command == Cmd.DO_JUMP:
            moved = replace(moved, param1=item.param1 + 1)
        shifted.append(moved)
    return shifted


def loads_wpl(data: str | bytes, source: str = "<string>") -> Mission:
    """Read ``QGC WPL`` text (or bytes) into a Mission; ``source`` names it in errors."""
    text = decode_text(data, source)
    lines = text.split("\n")
    version = _version(lines[0], source)
    layout = _LAYOUTS[version]
    offset = 1 if version == "120" else 0
    items: list[MissionItem] = []
    line_of: list[int | None] = []
    notes: list[str] = []
    for number, raw in enumerate(lines[1:], start=2):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if len(items) > MAX_ITEMS:
            fail(f"too many rows (the limit is {MAX_ITEMS} items)", source, line=number)
        item, label = _parse_row(stripped.split(), number, layout, len(items), source, offset)
        if label != item.seq and not notes:
            notes.append(f"rows are not numbered consecutively (line {number} has index {label} where "
                         f"{item.seq} was due): renumbered in file order, as pymavlink's mavwp does; "
                         "DO_JUMP targets count items in file order")
        items.append(item)
        line_of.append(number)
    if version == "120":
        items = _shift_for_home(items)
        line_of = [None, *line_of]
    items, settled = settle_items(items, source, line_of)
    return Mission(items=tuple(items), source=source, notes=tuple(notes + settled))


def _row(item: MissionItem) -> str:
    xyz: tuple[float, ...] = (item.lat_deg, item.lon_deg, item.alt_m)
    if not has_location(item):  # not given -> 0, as the wire carries it
        xyz = tuple(0.0 if math.isnan(value) else value for value in xyz)
    numbers = (item.param1, item.param2, item.param3, item.param4, *xyz)
    fields = [str(int(item.seq)), str(int(item.current)), str(int(item.frame)), str(int(item.command))]
    fields += [repr(float(x)) for x in numbers]
    fields.append(str(int(item.autocontinue)))
    return "\t".join(fields)


def dumps_wpl(mission: Mission) -> str:
    """Write a Mission as ``QGC WPL 110`` text (home as row 0)."""
    rows = ["QGC WPL 110", *(_row(item) for item in mission.items)]
    return "\n".join(rows) + "\n"
