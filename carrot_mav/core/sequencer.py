"""Mission sequencing: mission items -> legs in the local plane, and the pure state
machine that says which leg is active.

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
  its last line leg forever, the paper's "follow the line").
A leg ends when the aircraft passes the perpendicular at its end or comes within its
acceptance radius; with turn anticipation, ``r tan(dchi/2)`` before that.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field, replace

from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.guidance import GRAVITY_M_S2, Line, Orbit, wrap_pi
from carrot_mav.core.mission import LOITER_COMMANDS, Cmd, Frame, Mission, MissionItem

_SKIPPED_NAV = {
    Cmd.NAV_TAKEOFF: "take-off is flown by the autopilot",
    Cmd.NAV_VTOL_TAKEOFF: "VTOL take-off is flown by the autopilot",
    Cmd.NAV_LAND: "landing is flown by the autopilot",
    Cmd.NAV_VTOL_LAND: "VTOL landing is flown by the autopilot",
}


@dataclass(frozen=True, kw_only=True, slots=True)
class SequencerSettings:
    """How items become legs (no defaults: the config gives them).

    acceptance_radius_m: default waypoint acceptance radius [m], > 0
    loiter_radius_m: radius of loiters given radius 0 and of the final orbit [m], > 0
    turn_anticipation: end line legs r tan(dchi/2) early, r = V^2 / (g tan(bank))
    bank_limit_rad: bank used for the anticipation radius [rad]
    cruise_speed_m_s: speed used for the anticipation radius before any speed change [m/s]
    max_jump_repeats: cap on DO_JUMP repeats (None = as the mission says, -1 forever)
    alt_tolerance_m: LOITER_TO_ALT is done within this of its altitude [m]
    orbit_entry_anticipation: end a line that leads into an orbit (its loiter, RTL's orbit,
        the final orbit round its end) within r + rho of the centre, rho = V^2 / (g tan(bank)),
        so that the orbit law turns onto the circle instead of meeting it head-on
    loiter_exit_alignment: once a loiter's exit condition is met, stay on the circle until
        the aircraft is rho / r (radians, at most pi/2) short of the point where the next
        line (which starts at the centre) leaves the circle, then switch: a fillet onto the
        line instead of a cut back through the circle to its centre
    anticipation_max_turn_rad: turn anticipation uses at most this turn angle in
        r tan(turn / 2) (sharper turns overshoot a little instead of a long fillet) [rad]
    anticipation_wind: with a wind estimate (``update(..., wind_m_s=)``), the anticipation
        distance of the turn flown at the bank limit through that wind (a trochoid: the
        air-frame arc at the airspeed setpoint plus the drift), instead of r tan(turn / 2)
        from the present ground speed; the same in calm air
    anticipation_lead_s: start anticipated turns this much earlier, in seconds of the
        present ground speed (the time the aircraft takes to roll into the turn) [s]
    """

    acceptance_radius_m: float
    loiter_radius_m: float
    turn_anticipation: bool
    bank_limit_rad: float
    cruise_speed_m_s: float
    max_jump_repeats: int | None
    alt_tolerance_m: float
    orbit_entry_anticipation: bool
    loiter_exit_alignment: bool
    anticipation_max_turn_rad: float
    anticipation_wind: bool
    anticipation_lead_s: float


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

    @property
    def endless(self) -> bool:
        return self.exit == "never"

    @property
    def end_point(self) -> PointNE:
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

    def __init__(self, mission: Mission, origin: GeoPoint, settings: SequencerSettings) -> None:
        self.mission = mission
        self.origin = origin
        self.settings = settings
        self.notes: list[str] = []
        self.capped = False

    def local(self, item: MissionItem) -> PointNE:
        north, east = geodetic_to_ne(item.lat_deg, item.lon_deg, self.origin)
        return PointNE(north_m=float(north), east_m=float(east))

    def alt_above_origin(self, item: MissionItem) -> float:
        if item.frame in (Frame.GLOBAL, Frame.GLOBAL_INT):
            return item.alt_m - self.origin.alt_m
        return item.alt_m

    def home(self) -> PointNE:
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
        yield Leg(index=index, kind="orbit", item_seq=last_seq, alt_m=cursor.alt_m,
                  orbit=Orbit(centre=cursor.point, radius_m=radius, clockwise=True),
                  speed_m_s=cursor.speed_m_s, exit="never", reaches_item=False)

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


def orbit_follows(leg: Leg, following: Leg | None) -> bool:
    """The leg after this line is an orbit it leads into: its own item's loiter or RTL
    orbit, or the final orbit around the line's end."""
    if leg.line is None or following is None or following.orbit is None:
        return False
    if following.reaches_item and following.item_seq == leg.item_seq:
        return True
    centre, end = following.orbit.centre, leg.line.end
    return following.endless and math.hypot(centre.north_m - end.north_m, centre.east_m - end.east_m) < 1e-6


def wind_turn_anticipation_m(course1_rad: float, course2_rad: float, airspeed_m_s: float, accel_m_s2: float,
                             wind_north_m_s: float, wind_east_m_s: float) -> float | None:
    """How far before the corner a turn from course 1 to course 2 at ``accel`` must start
    in this wind so that it ends on the second line: the heading turns at accel / V_air from
    the crab angle of one leg to the other's; the ground track is that air-frame arc plus the
    drift; split it into a part along leg 1 (returned, >= 0) and one along leg 2. None when
    the wind is too strong for the legs or the legs are nearly parallel. Calm air gives
    r tan(turn / 2), r = V_air^2 / accel."""
    va = airspeed_m_s
    turn = wrap_pi(course2_rad - course1_rad)
    det = math.sin(turn)
    cross1 = -wind_north_m_s * math.sin(course1_rad) + wind_east_m_s * math.cos(course1_rad)
    cross2 = -wind_north_m_s * math.sin(course2_rad) + wind_east_m_s * math.cos(course2_rad)
    if abs(det) < 1e-3 or va <= 0.0 or max(abs(cross1), abs(cross2)) >= 0.95 * va:
        return None
    side = 1.0 if turn >= 0.0 else -1.0
    psi1 = course1_rad - math.asin(cross1 / va)
    psi2 = course2_rad - math.asin(cross2 / va)
    dpsi = (side * (psi2 - psi1)) % (2.0 * math.pi)
    radius = va * va / accel_m_s2
    duration = dpsi * va / accel_m_s2
    psi_end = psi1 + side * dpsi
    d_n = side * radius * (math.sin(psi_end) - math.sin(psi1)) + wind_north_m_s * duration
    d_e = side * radius * (math.cos(psi1) - math.cos(psi_end)) + wind_east_m_s * duration
    along1 = (d_n * math.sin(course2_rad) - d_e * math.cos(course2_rad)) / det
    return max(along1, 0.0)


_EXIT_LATE_RAD = 0.3  # loiter_exit_alignment: still switch this far past the exit point


def loiter_exit_bearing(orbit: Orbit, following: Leg | None) -> float | None:
    """Bearing from the centre of the point where the next line leaves the circle, when
    that line starts at the centre and reaches beyond the circle; else None."""
    if following is None or following.line is None:
        return None
    line, centre = following.line, orbit.centre
    if (math.hypot(line.start.north_m - centre.north_m, line.start.east_m - centre.east_m) > 1e-6
            or line.length_m <= orbit.radius_m):
        return None
    return line.bearing_rad


_MAX_DRY_RUN_LEGS = 100_000


@dataclass(frozen=True, kw_only=True, slots=True)
class Plan:
    """A dry run of the leg builder: every leg (jumps unrolled), whether the list is
    complete (False only for a jump repeating forever with no cap), the notes."""

    legs: tuple[Leg, ...]
    finite: bool
    notes: tuple[str, ...]
    capped: bool


def plan_legs(mission: Mission, origin: GeoPoint, settings: SequencerSettings, start: PointNE,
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


class Sequencer:
    """Which leg is active, as the aircraft flies. Pure: fed positions and times.

    ``update`` returns the active leg after applying every exit the new position
    satisfies. ``legs_completed`` counts finished legs plus the final endless leg once it
    is entered, so ``complete`` <=> the final leg has been entered.
    """

    def __init__(self, mission: Mission, origin: GeoPoint, settings: SequencerSettings, *,
                 start: PointNE, start_alt_m: float, start_seq: int = 1) -> None:
        self.settings = settings
        self.builder = LegBuilder(mission, origin, settings)
        self._legs = self.builder.legs(start, start_alt_m, start_seq)
        self._next: Leg | None = None
        self.leg = next(self._legs)
        self.legs_completed = 0
        self.reached: list[int] = []
        self._leg_start_s: float | None = None
        self._orbit_phi: float | None = None
        self._orbit_turned_rad = 0.0
        self._wind: tuple[float, float] | None = None
        self._mark_if_endless()

    @property
    def complete(self) -> bool:
        return self.leg.endless and self.legs_completed > self.leg.index

    @property
    def notes(self) -> list[str]:
        return self.builder.notes

    @property
    def capped(self) -> bool:
        return self.builder.capped

    def peek_next(self) -> Leg | None:
        if self.leg.endless:
            return None
        if self._next is None:
            self._next = next(self._legs, None)
        return self._next

    def update(self, position: PointNE, alt_m: float, time_s: float,
               ground_speed_m_s: float | None = None, wind_m_s: tuple[float, float] | None = None) -> Leg:
        """``wind_m_s``: a wind estimate (north, east) [m/s], used by ``anticipation_wind``."""
        self._wind = wind_m_s
        for _ in range(16):  # several short legs can end in one step
            if self._leg_start_s is None:
                self._leg_start_s = time_s
            if self.leg.endless or not self._leg_done(position, alt_m, time_s, ground_speed_m_s):
                break
            self._advance()
        return self.leg

    def _advance(self) -> None:
        finished = self.leg
        self.legs_completed += 1
        if finished.reaches_item and (not self.reached or self.reached[-1] != finished.item_seq):
            self.reached.append(finished.item_seq)
        following = self.peek_next()
        self._next = None
        assert following is not None
        self.leg = following
        self._leg_start_s = None
        self._orbit_phi = None
        self._orbit_turned_rad = 0.0
        self._mark_if_endless()

    def _mark_if_endless(self) -> None:
        if self.leg.endless:
            self.legs_completed = self.leg.index + 1

    def _leg_done(self, position: PointNE, alt_m: float, time_s: float,
                  ground_speed_m_s: float | None) -> bool:
        leg = self.leg
        if leg.line is not None:
            return self._line_done(leg, position, ground_speed_m_s)
        assert leg.orbit is not None
        centre = leg.orbit.centre
        phi = math.atan2(position.east_m - centre.east_m, position.north_m - centre.north_m)
        if self._orbit_phi is not None:
            self._orbit_turned_rad += leg.orbit.direction * wrap_pi(phi - self._orbit_phi)
        self._orbit_phi = phi
        if leg.exit == "turns":
            met = self._orbit_turned_rad >= 2.0 * math.pi * leg.exit_value - 1e-9
        elif leg.exit == "time":
            start_s = time_s if self._leg_start_s is None else self._leg_start_s
            met = time_s - start_s >= leg.exit_value
        elif leg.exit == "alt":
            met = abs(alt_m - leg.exit_value) <= self.settings.alt_tolerance_m
        else:
            return False
        if met and self.settings.loiter_exit_alignment:
            return self._aligned_for_exit(leg, phi, ground_speed_m_s)
        return met

    def _aligned_for_exit(self, leg: Leg, phi: float, ground_speed_m_s: float | None) -> bool:
        following = self.peek_next()
        orbit = leg.orbit
        assert orbit is not None
        bearing = loiter_exit_bearing(orbit, following)
        if bearing is None:
            return True
        speed = ground_speed_m_s or leg.speed_m_s or self.settings.cruise_speed_m_s
        rho = speed * speed / (GRAVITY_M_S2 * math.tan(self.settings.bank_limit_rad))
        ahead = wrap_pi(orbit.direction * (bearing - phi))
        return -_EXIT_LATE_RAD <= ahead <= min(rho / orbit.radius_m, 0.5 * math.pi)

    def _line_done(self, leg: Leg, position: PointNE, ground_speed_m_s: float | None) -> bool:
        line = leg.line
        assert line is not None
        to_n, to_e = line.end.north_m - position.north_m, line.end.east_m - position.east_m
        if math.hypot(to_n, to_e) <= leg.acceptance_radius_m:
            return True
        length = line.length_m
        if length < 1e-6:
            return True
        if self.settings.orbit_entry_anticipation and self._near_orbit_entry(leg, position, ground_speed_m_s):
            return True
        theta = line.bearing_rad
        remaining = to_n * math.cos(theta) + to_e * math.sin(theta)
        return remaining <= self._anticipation_m(leg, ground_speed_m_s)

    def _near_orbit_entry(self, leg: Leg, position: PointNE, ground_speed_m_s: float | None) -> bool:
        following = self.peek_next()
        if not orbit_follows(leg, following):
            return False
        assert following is not None and following.orbit is not None
        centre = following.orbit.centre
        speed = ground_speed_m_s or leg.speed_m_s or self.settings.cruise_speed_m_s
        radius = speed * speed / (GRAVITY_M_S2 * math.tan(self.settings.bank_limit_rad))
        dist = math.hypot(position.north_m - centre.north_m, position.east_m - centre.east_m)
        return dist <= following.orbit.radius_m + radius

    def _anticipation_m(self, leg: Leg, ground_speed_m_s: float | None) -> float:
        if not self.settings.turn_anticipation or leg.line is None:
            return 0.0
        following = self.peek_next()
        if following is None or following.line is None or following.line.length_m < 1e-6:
            return 0.0
        turn = abs(wrap_pi(following.line.bearing_rad - leg.line.bearing_rad))
        capped = min(turn, self.settings.anticipation_max_turn_rad)
        accel = GRAVITY_M_S2 * math.tan(self.settings.bank_limit_rad)
        speed = ground_speed_m_s or leg.speed_m_s or self.settings.cruise_speed_m_s
        lead = self.settings.anticipation_lead_s * speed
        if self.settings.anticipation_wind and self._wind is not None:
            airspeed = leg.speed_m_s or self.settings.cruise_speed_m_s
            x = wind_turn_anticipation_m(leg.line.bearing_rad, following.line.bearing_rad, airspeed, accel,
                                         *self._wind)
            if x is not None:
                return lead + (x * math.tan(capped / 2.0) / math.tan(turn / 2.0) if turn > capped else x)
        radius = speed * speed / accel
        return lead + radius * math.tan(capped / 2.0)
