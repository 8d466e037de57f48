"""Mission items -> legs in the local plane: what each command flies, in flying order.

Rules (DESIGN.md, ArduPilot's meaning of each command):
- a waypoint is a line leg from the previous point to it;
- a loiter (UNLIM / TURNS / TIME / TO_ALT) is a line leg to its circle, then an orbit
  leg with an exit condition; the signed radius gives the direction (negative =
  counter-clockwise), 0 = the default radius;
- DO_JUMP param1 = target seq, param2 = repeats (the jump is taken N times; -1 = forever,
  capped by ``max_jump_repeats`` when that is set); DO_CHANGE_SPEED sets the speed;
- RTL = a line home, then an endless orbit around home;
- take-off, landing and other commands the companion does not fly are passed over with
  a recorded note (the autopilot flies those);
- after the last item, an endless orbit around the last point (unless the mission holds
  its last line leg forever, the paper's "follow the line"), or, with the mission's
  ``end_of_mission`` "rtl", the autopilot's RTL: a line home and an endless orbit round it
  at the last altitude and speed (both ``Leg.end``, item seq one past the last item).

This module owns ``Leg``, the lazy ``LegBuilder`` and the dry run ``plan_legs``; when a
leg ends is the sequencer's business (carrot_mav.core.sequencer). Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from typing import Protocol

from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.mission import LOITER_COMMANDS, Cmd, Frame, Mission, MissionItem
from carrot_mav.core.shapes import Line, Orbit

_SKIPPED_NAV = {
    Cmd.NAV_TAKEOFF: "take-off is flown by the autopilot",
    Cmd.NAV_VTOL_TAKEOFF: "VTOL take-off is flown by the autopilot",
    Cmd.NAV_LAND: "landing is flown by the autopilot",
    Cmd.NAV_VTOL_LAND: "VTOL landing is flown by the autopilot",
}


class LegDefaults(Protocol):
    """The settings leg generation reads (``SequencerSettings`` provides them)."""

    @property
    def acceptance_radius_m(self) -> float:
        """Waypoint acceptance radius when the item gives none [m], > 0."""
        ...

    @property
    def loiter_radius_m(self) -> float:
        """Radius of loiters given radius 0, and of the final orbit [m], > 0."""
        ...

    @property
    def max_jump_repeats(self) -> int | None:
        """Cap on DO_JUMP "repeat forever" (None = no cap)."""
        ...


@dataclass(frozen=True, kw_only=True, slots=True)
class Leg:
    """One leg to fly.

    kind: "line" or "orbit"; exactly one of ``line`` / ``orbit`` is set.
    item_seq: the mission item this leg flies to (or around).
    alt_m: altitude above the origin (home) [m]; speed_m_s: speed setpoint or None (cruise).
    exit: "end" (line end), "turns", "time", "alt", "never".
    exit_value: turns [-], seconds [s] or altitude [m] for the orbit exits.
    acceptance_radius_m: line legs end inside this distance of their end.
    reaches_item: finishing this leg reaches ``item_seq`` (False for the line into a loiter).
    end: the leg flies the end of the mission after the last item (``Mission.end_of_mission``
        "rtl": the autopilot's RTL, a line home and the orbit round it)
    """

    index: int
    kind: str
    item_seq: int
    alt_m: float
    line: Line | None = None
    orbit: Orbit | None = None
    speed_m_s: float | None = None
    exit: str = "end"
    exit_value: float = 0.0
    acceptance_radius_m: float = 30.0
    reaches_item: bool = True
    end: bool = False

    @property
    def endless(self) -> bool:
        """The leg never ends (exit "never"): the mission's last leg."""
        return self.exit == "never"

    @property
    def end_point(self) -> PointNE:
        """Where the leg leads: a line's end, an orbit's centre (local metres)."""
        if self.line is not None:
            return self.line.end
        assert self.orbit is not None
        return self.orbit.centre


@dataclass(slots=True)
class _Cursor:
    """Where leg generation stands: previous point, speed, jump counters."""

    point: PointNE
    alt_m: float
    speed_m_s: float | None = None
    jumps_done: dict[int, int] = field(default_factory=dict)
    capped: bool = False


class LegBuilder:
    """Turns a mission into legs, lazily (a DO_JUMP forever gives endless legs)."""

    def __init__(self, mission: Mission, origin: GeoPoint, settings: LegDefaults) -> None:
        self.mission = mission
        self.origin = origin
        self.settings = settings
        self.notes: list[str] = []
        self.capped = False

    def local(self, item: MissionItem) -> PointNE:
        """The item's position in the local plane about the origin [m]."""
        north, east = geodetic_to_ne(item.lat_deg, item.lon_deg, self.origin)
        return PointNE(north_m=float(north), east_m=float(east))

    def alt_above_origin(self, item: MissionItem) -> float:
        """The item's altitude above the origin [m] (AMSL frames less the origin's altitude)."""
        if item.frame in (Frame.GLOBAL, Frame.GLOBAL_INT):
            return item.alt_m - self.origin.alt_m
        return item.alt_m

    def home(self) -> PointNE:
        """Home in the local plane (the origin when the mission has no home position)."""
        home = self.mission.home
        if home is None or (home.lat_deg == 0.0 and home.lon_deg == 0.0):
            return PointNE(north_m=0.0, east_m=0.0)
        return self.local(home)

    def _note(self, item: MissionItem, text: str) -> None:
        message = f"item {item.seq} {item.name}: {text}"
        if message not in self.notes:
            self.notes.append(message)

    def legs(self, start: PointNE, start_alt_m: float, first_seq: int = 1) -> Iterator[Leg]:
        """Every leg in flying order, from ``start``; the last one is endless."""
        cursor = _Cursor(point=start, alt_m=start_alt_m)
        items = self.mission.items
        index = 0
        seq = max(1, first_seq)  # DO_SET_MISSION_CURRENT: fly from that item
        guard = 0
        if self.mission.first_item_is_leg_start and seq == 1 and len(items) > 1 and items[1].has_position:
            cursor.point = self.local(items[1])
            cursor.alt_m = self.alt_above_origin(items[1])
            seq = 2
        last_line: Leg | None = None
        while seq < len(items):
            guard += 1
            if guard > 100_000 + 10 * len(items):
                break
            item = items[seq]
            seq, produced = self._item_legs(item, cursor, index)
            for leg in produced:
                if self.mission.hold_last_leg and leg.kind == "line":
                    last_line = leg
                yield leg
                index += 1
            if produced and produced[-1].endless:
                return
        self.capped = cursor.capped
        if self.mission.hold_last_leg and last_line is not None:
            yield replace(last_line, index=index, exit="never", reaches_item=False)
            return
        last_seq = items[-1].seq if items else 0
        radius = self.settings.loiter_radius_m
        if self.mission.end_of_mission == "rtl":
            yield from self._rtl_end(cursor, index, last_seq + 1)
            return
        yield Leg(index=index, kind="orbit", item_seq=last_seq, alt_m=cursor.alt_m,
                  orbit=Orbit(centre=cursor.point, radius_m=radius, clockwise=True),
                  speed_m_s=cursor.speed_m_s, exit="never", reaches_item=False)

    def _rtl_end(self, cursor: _Cursor, index: int, seq: int) -> Iterator[Leg]:
        """The end as ArduPlane's AUTO has it: RTL, a line home, then its loiter."""
        home = self.home()
        yield Leg(index=index, kind="line", item_seq=seq, alt_m=cursor.alt_m, line=Line(start=cursor.point, end=home),
                  speed_m_s=cursor.speed_m_s, acceptance_radius_m=self.settings.acceptance_radius_m,
                  reaches_item=False, end=True)
        yield Leg(index=index + 1, kind="orbit", item_seq=seq, alt_m=cursor.alt_m,
                  orbit=Orbit(centre=home, radius_m=self.settings.loiter_radius_m, clockwise=True),
                  speed_m_s=cursor.speed_m_s, exit="never", reaches_item=False, end=True)

    def _item_legs(self, item: MissionItem, cursor: _Cursor, index: int) -> tuple[int, list[Leg]]:
        """Legs for one item and the seq of the next item to read."""
        command = item.command
        if command == Cmd.DO_JUMP:
            return self._jump(item, cursor), []
        if command == Cmd.DO_CHANGE_SPEED:
            if item.param2 > 0:
                cursor.speed_m_s = item.param2
            return item.seq + 1, []
        if command in _SKIPPED_NAV:
            self._note(item, "passed over: " + _SKIPPED_NAV[Cmd(command)])
            return item.seq + 1, []
        if command == Cmd.NAV_RETURN_TO_LAUNCH:
            home = self.home()
            line = self._line(item, cursor, home, cursor.alt_m, index, self.settings.acceptance_radius_m)
            orbit = Leg(index=index + 1, kind="orbit", item_seq=item.seq, alt_m=cursor.alt_m,
                        orbit=Orbit(centre=home, radius_m=self.settings.loiter_radius_m),
                        speed_m_s=cursor.speed_m_s, exit="never")
            return len(self.mission.items), [line, orbit]
        if command in (Cmd.NAV_WAYPOINT, Cmd.NAV_SPLINE_WAYPOINT) or command in LOITER_COMMANDS:
            if not item.has_position:
                self._note(item, "passed over: no position (the autopilot would use where it is)")
                return item.seq + 1, []
            if command in LOITER_COMMANDS:
                return item.seq + 1, self._loiter(item, cursor, index)
            radius = item.param2 if item.param2 > 0 else self.settings.acceptance_radius_m
            return item.seq + 1, [self._line(item, cursor, self.local(item),
                                             self.alt_above_origin(item), index, radius)]
        if item.command >= 176 or command == Cmd.NAV_CONTINUE_AND_CHANGE_ALT:
            self._note(item, "passed over: left to the autopilot")
        else:
            self._note(item, "passed over: not a command the companion flies")
        return item.seq + 1, []

    def _line(self, item: MissionItem, cursor: _Cursor, end: PointNE, alt_m: float, index: int,
              radius_m: float, *, reaches_item: bool = True) -> Leg:
        leg = Leg(index=index, kind="line", item_seq=item.seq, alt_m=alt_m,
                  line=Line(start=cursor.point, end=end), speed_m_s=cursor.speed_m_s,
                  acceptance_radius_m=radius_m, reaches_item=reaches_item)
        cursor.point = end
        cursor.alt_m = alt_m
        return leg

    def _loiter(self, item: MissionItem, cursor: _Cursor, index: int) -> list[Leg]:
        command = item.command
        signed_radius = item.param2 if command == Cmd.NAV_LOITER_TO_ALT else item.param3
        radius = abs(signed_radius) or self.settings.loiter_radius_m
        clockwise = signed_radius >= 0.0
        centre = self.local(item)
        alt = self.alt_above_origin(item)
        exit_kind, value = {
            Cmd.NAV_LOITER_UNLIM: ("never", 0.0),
            Cmd.NAV_LOITER_TURNS: ("turns", max(item.param1, 0.0)),
            Cmd.NAV_LOITER_TIME: ("time", max(item.param1, 0.0)),
            Cmd.NAV_LOITER_TO_ALT: ("alt", alt),
        }[Cmd(command)]
        legs: list[Leg] = []
        dn, de = centre.north_m - cursor.point.north_m, centre.east_m - cursor.point.east_m
        dist = math.hypot(dn, de)
        if dist > radius:
            entry = PointNE(north_m=centre.north_m - dn / dist * radius,
                            east_m=centre.east_m - de / dist * radius)
            legs.append(self._line(item, cursor, entry, alt, index, 1.0, reaches_item=False))
        legs.append(Leg(index=index + len(legs), kind="orbit", item_seq=item.seq, alt_m=alt,
                        orbit=Orbit(centre=centre, radius_m=radius, clockwise=clockwise),
                        speed_m_s=cursor.speed_m_s, exit=exit_kind, exit_value=value))
        cursor.point = centre
        cursor.alt_m = alt
        return legs

    def _jump(self, item: MissionItem, cursor: _Cursor) -> int:
        target = int(item.param1)
        repeats = int(item.param2)
        cap = self.settings.max_jump_repeats
        if repeats < 0 and cap is not None:
            cursor.capped = True
            self.capped = True
            self._note(item, f"repeat forever capped at {cap}")
            repeats = cap
        done = cursor.jumps_done.get(item.seq, 0)
        if repeats < 0 or done < repeats:
            cursor.jumps_done[item.seq] = done + 1
            if not 1 <= target < len(self.mission.items):
                self._note(item, f"jump target {target} does not exist; ignored")
                return item.seq + 1
            return target
        return item.seq + 1


_MAX_DRY_RUN_LEGS = 100_000


@dataclass(frozen=True, kw_only=True, slots=True)
class Plan:
    """A dry run of the leg builder: every leg (jumps unrolled), whether the list is
    complete (False only for a jump repeating forever with no cap), the notes."""

    legs: tuple[Leg, ...]
    finite: bool
    notes: tuple[str, ...]
    capped: bool


def plan_legs(mission: Mission, origin: GeoPoint, settings: LegDefaults, start: PointNE,
              start_alt_m: float) -> Plan:
    """Dry-run the mission from ``start`` and collect its legs."""
    builder = LegBuilder(mission, origin, settings)
    legs: list[Leg] = []
    finite = True
    for leg in builder.legs(start, start_alt_m):
        legs.append(leg)
        if len(legs) >= _MAX_DRY_RUN_LEGS:
            finite = False
            break
    return Plan(legs=tuple(legs), finite=finite, notes=tuple(builder.notes), capped=builder.capped)
