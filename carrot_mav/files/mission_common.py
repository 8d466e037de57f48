"""What every mission file format shares: size limits, decoding, number checks and
the item checks run on every loaded mission.

Each loader turns its file into ``MissionItem``s (index == seq, item 0 = home) and
then calls ``settle_items`` (values not given read as their defaults, see
``item_values``; then ``check_items``), so that a mission is judged by the same rules
whatever file it came from. Errors are ``MissionFileError`` naming the file and, where known,
the 1-based text line and the item's seq.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NoReturn

from carrot_mav.core.errors import MissionFileError
from carrot_mav.core.mission import MISSION_FRAMES, Cmd, Frame, MissionItem, command_name, is_known_command
from carrot_mav.files.item_values import settle, value_problem

MAX_FILE_BYTES = 20 * 1024 * 1024
"""Largest mission file read [bytes]; a real mission is a few kilobytes."""
MAX_ITEMS = 10_000
"""Most items (home excluded) a mission may hold; ArduPilot boards store far fewer."""

GLOBAL_FRAMES = frozenset({0, 3, 5, 6, 10, 11})
"""Frames whose x/y are latitude/longitude in degrees."""
LOCAL_FRAMES = {1: "LOCAL_NED", 4: "LOCAL_ENU"}

LOCATION_COMMANDS = frozenset(
    {
        Cmd.NAV_WAYPOINT,
        Cmd.NAV_LOITER_UNLIM,
        Cmd.NAV_LOITER_TURNS,
        Cmd.NAV_LOITER_TIME,
        Cmd.NAV_LAND,
        Cmd.NAV_TAKEOFF,
        Cmd.NAV_LOITER_TO_ALT,
        80,  # NAV_ROI
        Cmd.NAV_SPLINE_WAYPOINT,
        Cmd.NAV_VTOL_TAKEOFF,
        Cmd.NAV_VTOL_LAND,
        Cmd.DO_SET_HOME,
        Cmd.DO_LAND_START,
        192,  # DO_REPOSITION
        195,  # DO_SET_ROI_LOCATION
        201,  # DO_SET_ROI
    }
)
"""Commands whose x/y/z is a location: these must have finite, in-range positions."""


def fail(message: str, source: str, *, line: int | None = None, item: int | None = None) -> NoReturn:
    """Raise the one error type a loader may raise."""
    raise MissionFileError(message, path=source, line=line, item=item)


def decode_text(data: str | bytes, source: str) -> str:
    """Bytes -> text (UTF-8, optional BOM), refusing oversized and binary input."""
    if len(data) > MAX_FILE_BYTES:
        fail(f"file is too large ({len(data)} bytes; the limit is {MAX_FILE_BYTES} bytes)", source)
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            line = data.count(b"\n", 0, exc.start) + 1
            fail(f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})", source, line=line)
    else:
        text = data.removeprefix("\ufeff")
        try:
            text.encode("utf-8")
        except UnicodeEncodeError as exc:
            fail(f"text is not valid Unicode (lone surrogate at offset {exc.start})", source,
                 line=text.count("\n", 0, exc.start) + 1)
    nul = text.find("\x00")
    if nul >= 0:
        fail("binary data (NUL byte) in a text file", source, line=text.count("\n", 0, nul) + 1)
    return text


def is_number(value: object) -> bool:
    """True for int and float values (bool excluded)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def as_float(value: object) -> float | None:
    """A number as a float, or None when it is not a number or too big for a float."""
    if not is_number(value):
        return None
    try:
        return float(value)  # type: ignore[arg-type]
    except OverflowError:
        return None


def whole(value: float) -> bool:
    """True when ``value`` is a finite whole number."""
    return math.isfinite(value) and value == int(value)


def frame_problem(frame: int) -> str | None:
    """Why a frame cannot be used in a mission, or None when it can."""
    if frame in LOCAL_FRAMES:
        return (
            f"frame {frame} ({LOCAL_FRAMES[frame]}) is a local frame; the companion flies global "
            "missions only (use frame 0, 3 or 10)"
        )
    if frame not in MISSION_FRAMES:
        try:
            name = f" ({Frame(frame).name})"
        except ValueError:
            name = ""
        allowed = ", ".join(str(f) for f in sorted(MISSION_FRAMES))
        return f"frame {frame}{name} is not a mission frame (allowed: {allowed})"
    return None


def make_item(source: str, line: int | None = None, **fields: object) -> MissionItem:
    """Build a MissionItem (plain ints, not enums), turning its checks into MissionFileError."""
    for key in ("seq", "frame", "command"):
        fields[key] = int(fields[key])  # type: ignore[call-overload]
    try:
        return MissionItem(**fields)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        fail(str(exc), source, line=line, item=fields.get("seq"))  # type: ignore[arg-type]


def _item_problem(item: MissionItem, count: int) -> str | None:
    problem = frame_problem(item.frame)
    if problem:
        return problem
    if not is_known_command(item.command):
        return f"unknown command {item.command} (not a MAV_CMD of MAVLink common or ardupilotmega)"
    name = command_name(item.command)
    if item.command in LOCATION_COMMANDS and item.frame in GLOBAL_FRAMES:
        position = (("latitude", item.lat_deg), ("longitude", item.lon_deg), ("altitude", item.alt_m))
        for label, value in position:
            if math.isnan(value):
                return f"{name}: {label} is NaN (a {name} needs a position)"
        if not -90.0 <= item.lat_deg <= 90.0:
            return f"{name}: latitude {item.lat_deg!r} is outside [-90, 90] degrees"
        if not -180.0 <= item.lon_deg <= 180.0:
            return f"{name}: longitude {item.lon_deg!r} is outside [-180, 180] degrees"
    problem = value_problem(item, has_location(item), 1e7 if item.frame in GLOBAL_FRAMES else 1.0)
    if problem:
        return problem
    if item.command == Cmd.DO_JUMP:
        target, repeat = item.param1, item.param2
        if not whole(target):
            return f"DO_JUMP target {target!r} is not a whole item number"
        if not 1 <= target < count:
            return f"DO_JUMP to item {int(target)}, which does not exist (items are 1..{count - 1})"
        if not whole(repeat) or repeat < -1:
            return f"DO_JUMP repeat count {repeat!r} must be a whole number >= -1 (-1 = forever)"
    return None


def has_location(item: MissionItem) -> bool:
    """True when the item's x/y/z is a position (a location command in a global frame)."""
    return item.command in LOCATION_COMMANDS and item.frame in GLOBAL_FRAMES


def settle_items(
    items: Sequence[MissionItem],
    source: str,
    lines: Sequence[int | None] | None = None,
) -> tuple[list[MissionItem], list[str]]:
    """Values not given read as their defaults (``item_values.settle``), then ``check_items``.

    Returns the settled items and a note for each item changed; raises on a value not
    given that has no default, and on the first problem ``check_items`` finds.
    """
    settled: list[MissionItem] = []
    notes: list[str] = []
    for item in items:
        item, note, refusal = settle(item, has_location(item))
        if refusal:
            line = lines[item.seq] if lines is not None and item.seq < len(lines) else None
            fail(refusal, source, line=line, item=item.seq)
        settled.append(item)
        if note:
            notes.append(note)
    check_items(settled, source, lines)
    return settled, notes


def check_items(
    items: Sequence[MissionItem],
    source: str,
    lines: Sequence[int | None] | None = None,
) -> None:
    """Check a whole mission (home at index 0) and raise on the first problem found.

    ``lines[seq]`` is the text line each item came from, when the format has lines.
    """
    if len(items) < 2:
        fail("the mission is empty: it has no items after home", source)
    if len(items) - 1 > MAX_ITEMS:
        fail(f"too many items ({len(items) - 1}; the limit is {MAX_ITEMS})", source)
    for item in items:
        problem = _item_problem(item, len(items))
        if problem:
            line = lines[item.seq] if lines is not None and item.seq < len(lines) else None
            fail(problem, source, line=line, item=item.seq)


def unknown_home() -> MissionItem:
    """Item 0 for a file that has no home: all zeros (the vehicle supplies its own)."""
    return MissionItem(seq=0, frame=int(Frame.GLOBAL), command=int(Cmd.NAV_WAYPOINT))
