"""Mission items: the unit of every mission file and of the MAVLink mission protocol.

A ``MissionItem`` holds a mission row as the files and the wire carry it: positions
in degrees and metres, parameters as given (NaN only where MAVLink lets a parameter be
"not given", e.g. a waypoint's yaw; the file loaders settle every other ``null``).
Numbering follows DESIGN.md: item 0 is home, items 1..N are the mission.
This module owns ``MissionItem``, ``Mission`` (items plus what a file adds: start state,
duration, config overrides, and what a ground station plans beside the items: a geofence
and rally points, whose values are carrot_mav.core.geofence), the ``Cmd`` and ``Frame``
numbers the core interprets, altitude references, and command names.
Pure data: no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from enum import IntEnum
from typing import Any

from carrot_mav.core.geofence import GeoFence, RallyPoint
from carrot_mav.core.mav_cmd import MAV_CMD_NAMES


class Cmd(IntEnum):
    """The MAV_CMD numbers the sequencer and the vehicles interpret."""

    NAV_WAYPOINT = 16
    NAV_LOITER_UNLIM = 17
    NAV_LOITER_TURNS = 18
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    NAV_CONTINUE_AND_CHANGE_ALT = 30
    NAV_LOITER_TO_ALT = 31
    NAV_SPLINE_WAYPOINT = 82
    NAV_VTOL_TAKEOFF = 84
    NAV_VTOL_LAND = 85
    DO_JUMP = 177
    DO_CHANGE_SPEED = 178
    DO_SET_HOME = 179
    DO_LAND_START = 189


class Frame(IntEnum):
    """MAV_FRAME values found in missions."""

    GLOBAL = 0  # altitude above mean sea level
    LOCAL_NED = 1
    MISSION = 2  # no position
    GLOBAL_RELATIVE_ALT = 3  # altitude above home
    LOCAL_ENU = 4
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6
    LOCAL_OFFSET_NED = 7
    GLOBAL_TERRAIN_ALT = 10
    GLOBAL_TERRAIN_ALT_INT = 11


MISSION_FRAMES = frozenset({0, 2, 3, 5, 6, 10, 11})
"""Frames a mission item may use (global frames and MAV_FRAME_MISSION)."""

FRAME_CANONICAL = {5: 0, 6: 3, 11: 10}
"""The _INT frames mean the same as their plain twins (ArduPilot stores 6 as 3)."""

ALTITUDE_REFERENCES = {0: "amsl", 5: "amsl", 3: "home", 6: "home", 10: "terrain", 11: "terrain"}
"""What a global frame's altitude is measured from: mean sea level, home, or the terrain below."""
TERRAIN_FRAMES = frozenset({Frame.GLOBAL_TERRAIN_ALT, Frame.GLOBAL_TERRAIN_ALT_INT})


def altitude_reference(frame: int) -> str | None:
    """``"amsl"``, ``"home"`` or ``"terrain"`` for a global frame; None for a frame without one."""
    return ALTITUDE_REFERENCES.get(int(frame))

LOITER_COMMANDS = frozenset(
    {Cmd.NAV_LOITER_UNLIM, Cmd.NAV_LOITER_TURNS, Cmd.NAV_LOITER_TIME, Cmd.NAV_LOITER_TO_ALT}
)
NAV_POSITION_COMMANDS = frozenset(
    {Cmd.NAV_WAYPOINT, Cmd.NAV_SPLINE_WAYPOINT, *LOITER_COMMANDS}
)
"""Commands whose lat/lon is a point the companion flies to."""


def command_name(command: int) -> str:
    """Short MAV_CMD name (``NAV_WAYPOINT``), or ``CMD_<n>`` for an unknown number."""
    return MAV_CMD_NAMES.get(int(command), f"CMD_{int(command)}")


def is_known_command(command: int) -> bool:
    """True if MAVLink's common or ardupilotmega definitions know this MAV_CMD."""
    return int(command) in MAV_CMD_NAMES


def _same_float(a: float, b: float, tol: float) -> bool:
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= tol


@dataclass(frozen=True, kw_only=True, slots=True, eq=False)
class MissionItem:
    """One mission item (row).

    ``lat_deg``/``lon_deg`` are MAVLink's x/y (degrees for global frames; for
    commands without a position they are plain parameters 5 and 6). ``alt_m`` is
    MAVLink's z, metres in the item's own frame. Equality treats NaN as equal to NaN.
    """

    seq: int
    frame: int
    command: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    alt_m: float = 0.0
    autocontinue: bool = True
    current: bool = False

    def __post_init__(self) -> None:
        if self.seq < 0:
            raise ValueError(f"seq must be >= 0, got {self.seq}")
        for name in ("param1", "param2", "param3", "param4", "lat_deg", "lon_deg", "alt_m"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise TypeError(f"{name} must be a number, got {value!r}")
            if math.isinf(value):
                raise ValueError(f"{name} must not be infinite")

    @property
    def name(self) -> str:
        """The command's short MAV_CMD name (``NAV_WAYPOINT``; ``CMD_<n>`` if unknown)."""
        return command_name(self.command)

    @property
    def has_position(self) -> bool:
        """True when lat/lon is a location (a global frame and a nonzero point)."""
        return (
            self.frame in MISSION_FRAMES
            and self.frame != Frame.MISSION
            and not (math.isnan(self.lat_deg) or math.isnan(self.lon_deg))
            and not (self.lat_deg == 0.0 and self.lon_deg == 0.0)
        )

    @property
    def params(self) -> tuple[float, float, float, float]:
        """(param1, param2, param3, param4)."""
        return (self.param1, self.param2, self.param3, self.param4)

    def with_seq(self, seq: int) -> MissionItem:
        """The same item renumbered to ``seq``."""
        return replace(self, seq=seq)

    def matches(self, other: MissionItem, *, position_tol_deg: float = 0.0, tol: float = 0.0) -> bool:
        """Same command, frame (the _INT twins count as one), params and position."""
        if self.command != other.command or self.autocontinue != other.autocontinue:
            return False
        if FRAME_CANONICAL.get(self.frame, self.frame) != FRAME_CANONICAL.get(other.frame, other.frame):
            return False
        if not all(_same_float(a, b, tol) for a, b in zip(self.params, other.params)):
            return False
        return (
            _same_float(self.lat_deg, other.lat_deg, position_tol_deg)
            and _same_float(self.lon_deg, other.lon_deg, position_tol_deg)
            and _same_float(self.alt_m, other.alt_m, max(tol, 1e-3 if position_tol_deg else 0.0))
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MissionItem):
            return NotImplemented
        return all(
            _same_float(a, b, 0.0) if isinstance(a, float) or isinstance(b, float) else a == b
            for a, b in ((getattr(self, f.name), getattr(other, f.name)) for f in fields(self))
        )

    def __hash__(self) -> int:
        return hash((self.seq, self.frame, self.command))


@dataclass(frozen=True, kw_only=True, slots=True)
class Mission:
    """A whole mission: home (item 0, may be None when unknown) and the items 1..N.

    ``items`` holds every item including home at index 0 (all zeros when the file
    has no home); item ``seq`` always equals its index. ``source`` names the file it
    came from. The rest is only set by our YAML format: a simulation start state,
    ``hold_last_leg`` (the last line leg never ends: the paper's "follow the line"),
    ``first_item_is_leg_start`` (the first leg starts at item 1 instead of the start
    position: the paper's line from W_i to W_i+1),
    a fixed simulated ``duration_s`` and config overrides (nested mapping).
    ``end_of_mission`` says what is flown after the last item: "orbit" (an endless orbit
    round the last point, the companion's own end) or "rtl" (what ArduPlane's AUTO does: RTL,
    a line home and the endless loiter round it; the offline lab's end, set from its config).
    ``fence`` and ``rally_points`` come from a `.plan` (QGroundControl's geoFence and
    rallyPoints); ``notes`` says what the loader read in a way the file did not spell out
    (a ``null`` given its default, rows renumbered), for ``check`` to show.
    """

    items: tuple[MissionItem, ...]
    source: str = "<mission>"
    start: StartState | None = None
    hold_last_leg: bool = False
    first_item_is_leg_start: bool = False
    duration_s: float | None = None
    config_overrides: dict[str, Any] | None = None
    fence: GeoFence | None = None
    rally_points: tuple[RallyPoint, ...] = ()
    notes: tuple[str, ...] = ()
    end_of_mission: str = "orbit"

    def __post_init__(self) -> None:
        if self.end_of_mission not in ("orbit", "rtl"):
            raise ValueError(f"end_of_mission must be orbit or rtl, got {self.end_of_mission!r}")
        for index, item in enumerate(self.items):
            if item.seq != index:
                raise ValueError(f"item at index {index} has seq {item.seq}")

    @property
    def home(self) -> MissionItem | None:
        """Item 0 (home), or None for an empty mission."""
        return self.items[0] if self.items else None

    def __len__(self) -> int:
        return len(self.items)


@dataclass(frozen=True, kw_only=True, slots=True)
class StartState:
    """Where a simulated flight starts, in the mission's local frame.

    ``course_rad`` None = toward the first waypoint; ``alt_m`` None = the first
    item's altitude; ``airspeed_m_s`` None = the configured cruise speed.
    """

    north_m: float = 0.0
    east_m: float = 0.0
    course_rad: float | None = None
    alt_m: float | None = None
    airspeed_m_s: float | None = None
