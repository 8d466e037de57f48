"""Mission items -> legs in the local plane: what each command flies, in flying order.

Rules (DESIGN.md, ArduPilot's meaning of each command):
- a waypoint is a line leg from the previous point to it;
- a loiter (UNLIM / TURNS / TIME / TO_ALT) is a line leg to its circle, then an orbit
  leg with an exit condition; the signed radius gives the direction (negative =
  counter-clockwise), 0 = the default radius;
- DO_JUMP param1 = target seq, param2 = repeats (the jump is taken N times; -1 = forever,
  capped by ``max_jump_repeats`` when that is set); DO_JUMP_TAG jumps to the first
  JUMP_TAG with its tag in the same way; DO_CHANGE_SPEED of the airspeed type sets the speed;
- the DO commands the companion executes (carrot_mav.core.actions) ride on the leg that
  begins when the autopilot would run them (after the navigation item before them);
- RTL = a line home, then an endless orbit around home;
- landing: with ``hand_over_landing`` (the companion), DO_LAND_START or NAV_LAND ends the
  legs with a ``HandOver``: an endless line toward the next navigation point (DO_LAND_START)
  or the landing point (NAV_LAND), which the autopilot flies; without it (an autopilot
  flying its own mission), DO_LAND_START is only a marker and NAV_LAND is the endless
  ``landing`` line to the touchdown point;
- take-off is passed over with a note (the autopilot flies it before the companion
  starts); other commands are unsupported and noted as such;
- after the last item, an endless orbit around the last point, the last line held, or the
  autopilot's RTL (carrot_mav.core.mission_end).

This module owns the lazy ``LegBuilder`` (``Leg`` itself is carrot_mav.core.leg, re-exported
here); the dry run ``plan_legs`` is carrot_mav.core.leg_plan, when a leg ends the sequencer's
business (carrot_mav.core.sequencer). Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import replace

from carrot_mav.core.actions import (
    DO_JUMP_TAG,
    EXECUTED,
    HAND_OVER,
    JUMP_TAG,
    HandOver,
    airspeed_change_m_s,
    do_command,
    jump_tag_target,
)
from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.leg import AltitudeTarget, Leg, LegCursor, LegDefaults
from carrot_mav.core.mission import (
    LOITER_COMMANDS,
    NAV_POSITION_COMMANDS,
    Cmd,
    Frame,
    Mission,
    MissionItem,
    altitude_reference,
)
from carrot_mav.core.mission_end import end_legs
from carrot_mav.core.shapes import Line, Orbit

__all__ = ["Leg", "LegBuilder", "LegDefaults"]

_UNSUPPORTED = "unsupported: the companion does not execute it, and an autopilot in GUIDED runs no mission items"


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

    def altitude_of(self, item: MissionItem) -> AltitudeTarget:
        """The item's altitude in its own reference (home, mean sea level or terrain)."""
        return AltitudeTarget(reference=altitude_reference(item.frame) or "home", value_m=item.alt_m)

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
        cursor = LegCursor(point=start, alt_m=start_alt_m)
        items = self.mission.items
        index = 0
        seq = max(1, first_seq)  # DO_SET_MISSION_CURRENT: fly from that item
        guard = 0
        if self.mission.first_item_is_leg_start and seq == 1 and len(items) > 1 and items[1].has_position:
            cursor.point = self.local(items[1])
            cursor.alt_m = self.alt_above_origin(items[1])
            cursor.altitude = self.altitude_of(items[1])
            seq = 2
        last_line: Leg | None = None
        while seq < len(items):
            guard += 1
            if guard > 100_000 + 10 * len(items):
                break
            item = items[seq]
            seq, produced = self._item_legs(item, cursor, index)
            produced = [cursor.attach(leg) for leg in produced]
            for leg in produced:
                if self.mission.hold_last_leg and leg.kind == "line":
                    last_line = leg
                yield leg
                index += 1
            if produced and produced[-1].endless:
                return
        self.capped = cursor.capped
        yield from end_legs(self.mission, cursor, index, last_line, self.home, self.settings)

    def _item_legs(self, item: MissionItem, cursor: LegCursor, index: int) -> tuple[int, list[Leg]]:
        """Legs for one item and the seq of the next item to read."""
        command = int(item.command)
        if command in (Cmd.DO_JUMP, DO_JUMP_TAG):
            return self._jump(item, cursor), []
        if command in EXECUTED:
            cursor.actions.append(do_command(item))
            if command == Cmd.DO_CHANGE_SPEED:
                cursor.speed_m_s = airspeed_change_m_s(item) or cursor.speed_m_s
            return item.seq + 1, []
        if command in HAND_OVER:
            return self._landing(item, cursor, index)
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
                                             self.alt_above_origin(item), index, radius, source=item)]
        if command == Cmd.NAV_TAKEOFF:
            self._note(item, "passed over: take-off is flown by the autopilot, before the companion takes over")
        elif command != JUMP_TAG:
            self._note(item, _UNSUPPORTED)
        return item.seq + 1, []

    def _landing(self, item: MissionItem, cursor: LegCursor, index: int) -> tuple[int, list[Leg]]:
        """DO_LAND_START / NAV_LAND: the endless last leg, handed over or flown as the landing."""
        end = len(self.mission.items)
        hand_over = self.settings.hand_over_landing
        if item.command == Cmd.DO_LAND_START and not hand_over:
            return item.seq + 1, []  # a marker for the autopilot's own mission
        target = item if item.command == Cmd.NAV_LAND else self._next_point(item.seq)
        marker = HandOver(seq=item.seq, command=int(item.command), reason="landing") if hand_over else None
        if hand_over:
            self._note(item, "handed to the autopilot: it flies the landing from here")
        if target is None or not target.has_position:
            leg = Leg(index=index, kind="orbit", item_seq=item.seq, alt_m=cursor.alt_m, speed_m_s=cursor.speed_m_s,
                      orbit=Orbit(centre=cursor.point, radius_m=self.settings.loiter_radius_m), exit="never",
                      reaches_item=False, hand_over=marker)
            return end, [leg]
        alt = cursor.alt_m if hand_over else self.alt_above_origin(target)  # the autopilot descends, not us
        leg = self._line(target, cursor, self.local(target), alt, index, self.settings.acceptance_radius_m,
                         source=None if hand_over else target)
        return end, [replace(leg, exit="never", hand_over=marker, landing=target.command == Cmd.NAV_LAND)]

    def _next_point(self, seq: int) -> MissionItem | None:
        """The first navigation item after ``seq`` that has a position (the approach's start)."""
        for item in self.mission.items[seq + 1:]:
            if item.command in NAV_POSITION_COMMANDS or item.command == Cmd.NAV_LAND:
                return item
        return None

    def _line(self, item: MissionItem, cursor: LegCursor, end: PointNE, alt_m: float, index: int,
              radius_m: float, *, reaches_item: bool = True, source: MissionItem | None = None) -> Leg:
        """A line leg from the cursor to ``end`` at ``alt_m``; ``source``: the item whose altitude
        (and reference) it flies at, None to keep the cursor's."""
        leg = Leg(index=index, kind="line", item_seq=item.seq, alt_m=alt_m,
                  line=Line(start=cursor.point, end=end), speed_m_s=cursor.speed_m_s,
                  acceptance_radius_m=radius_m, reaches_item=reaches_item)
        cursor.point = end
        cursor.alt_m = alt_m
        if source is not None:
            cursor.altitude = self.altitude_of(source)
        return leg

    def _loiter(self, item: MissionItem, cursor: LegCursor, index: int) -> list[Leg]:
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
            legs.append(self._line(item, cursor, entry, alt, index, 1.0, reaches_item=False, source=item))
        legs.append(Leg(index=index + len(legs), kind="orbit", item_seq=item.seq, alt_m=alt,
                        orbit=Orbit(centre=centre, radius_m=radius, clockwise=clockwise),
                        speed_m_s=cursor.speed_m_s, exit=exit_kind, exit_value=value))
        cursor.point = centre
        cursor.alt_m = alt
        cursor.altitude = self.altitude_of(item)
        return legs

    def _jump(self, item: MissionItem, cursor: LegCursor) -> int:
        target: int | None = int(item.param1)
        if item.command == DO_JUMP_TAG:
            target = jump_tag_target(self.mission, item.param1)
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
            if target is None or not 1 <= target < len(self.mission.items):
                what = f"tag {item.param1:g}" if item.command == DO_JUMP_TAG else f"target {target}"
                self._note(item, f"jump {what} does not exist; ignored")
                return item.seq + 1
            return target
        return item.seq + 1
