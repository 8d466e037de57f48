"""Which leg is active as the aircraft flies: the pure state machine over a mission's legs.

The legs come from carrot_mav.core.legs. A leg ends when its exit is met:
- a line leg, by the ``LineSwitching`` rule the sequencer is given (carrot_mav.core.switching).
  The default, ``CarrotSwitching``, ends it when the aircraft passes the perpendicular at its
  end or comes within its acceptance radius, earlier with turn anticipation and orbit-entry
  anticipation. ArduPlane's own rule is carrot_mav.core.l1_pilot.ArduPlaneSwitching.
- an orbit leg, by its exit (turns, time, altitude; never for the endless ones),
  optionally held until the aircraft is lined up with the next leg (``loiter_exit_alignment``),
  or, with a ``LoiterExit`` rule (ArduPlane's is carrot_mav.core.l1_pilot.ArduPlaneLoiterExit),
  held until that rule says so once the exit condition has been met.
With the adaptive carrot law's ``AirframePlan`` (carrot_mav.core.airframe_plan) the turns are
planned from the learnt roll lag and turn efficiency, a line's end is anticipated only once the
line is captured, an orbit tighter than the airframe can fly is widened, with a note, and a
line that would end with its waypoint not reached is held while the law flies back to that
waypoint (``update`` then returns the waypoint as a zero-length line).
Whether an ended leg was really flown, and its waypoint reached, is judged on the track
by carrot_mav.core.completion (the same rule for every switching rule and law).

This module owns the active leg, the orbit exits and the DO commands waiting;
the line rules are carrot_mav.core.switching, the settings
carrot_mav.core.sequencer_settings. Pure: fed positions and times, no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import replace

from carrot_mav.core.actions import DoCommand
from carrot_mav.core.airframe_plan import AirframePlan
from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.completion import Completion
from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.leg_geometry import loiter_exit_bearing, turn_radius_m
from carrot_mav.core.legs import Leg, LegBuilder
from carrot_mav.core.mission import Mission
from carrot_mav.core.sequencer_settings import SequencerSettings
from carrot_mav.core.shapes import Line
from carrot_mav.core.switching import CarrotSwitching, LineSwitching, LoiterExit

LOITER_EXIT_LATE_RAD = 0.3
"""``loiter_exit_alignment``: the switch off a loiter still happens this far past the
point where the next line leaves the circle [rad]."""


class Sequencer:
    """Which leg is active, as the aircraft flies. Pure: fed positions and times.

    ``update`` returns the active leg after applying every exit the new position
    satisfies. ``switching`` decides when line legs end (default
    ``CarrotSwitching(settings)``); ``completion`` judges each ended leg on the track
    (carrot_mav.core.completion): ``reached``, ``missed``, ``legs_completed`` come from it.
    ``finished``: the final, endless leg has been entered; ``complete``: finished with
    no leg missed. ``plan`` (the adaptive carrot law's ``AirframePlan``): orbits tighter than the
    airframe can fly are flown on the tightest feasible circle, with a note.
    The DO commands of every leg entered wait in ``take_actions()``, in order, so none is
    lost when several legs end in one update.
    """

    def __init__(self, mission: Mission, origin: GeoPoint, settings: SequencerSettings, *,
                 start: PointNE, start_alt_m: float, start_seq: int = 1,
                 switching: LineSwitching | None = None, loiter_exit: LoiterExit | None = None,
                 plan: AirframePlan | None = None) -> None:
        self.settings = settings
        self.plan = plan
        self.switching: LineSwitching = switching if switching is not None else CarrotSwitching(settings, plan)
        self.loiter_exit = loiter_exit
        self._course: float | None = None
        self._last_position: PointNE | None = None
        self._met_turned_rad: float | None = None
        self.builder = LegBuilder(mission, origin, settings)
        self._legs = self.builder.legs(start, start_alt_m, start_seq)
        self._next: Leg | None = None
        self._leg_as_planned = next(self._legs)
        self.leg = self._feasible(self._leg_as_planned)
        self.completion = Completion(settings.bank_limit_rad, None if plan is None else plan.turn_radius_m)
        self._actions: list[DoCommand] = list(self.leg.actions)
        self._leg_start_s: float | None = None
        self._orbit_phi: float | None = None
        self._orbit_turned_rad = 0.0
        self._wind: tuple[float, float] | None = None
        self._mark_if_endless()

    @property
    def finished(self) -> bool:
        """The final, endless leg has been entered: the mission is over, reached or not."""
        return self.leg.endless

    @property
    def complete(self) -> bool:
        """Finished, and every leg before the last was really flown (nothing missed)."""
        return self.leg.endless and self.completion.legs_missed == 0

    @property
    def reached(self) -> list[int]:
        """Item seqs of the waypoints reached on the track, in flying order."""
        return self.completion.reached

    @property
    def missed(self) -> list[int]:
        """Item seqs of the waypoints passed without being reached, in flying order."""
        return self.completion.missed

    @property
    def legs_completed(self) -> int:
        """Legs really flown (a missed or still-judged line does not count), the endless
        last leg once entered."""
        return self.completion.legs_done

    @property
    def notes(self) -> list[str]:
        """What leg generation passed over or changed, so far (see ``LegBuilder``)."""
        return self.builder.notes

    @property
    def capped(self) -> bool:
        """A DO_JUMP "repeat forever" was capped by ``max_jump_repeats``."""
        return self.builder.capped

    def take_actions(self) -> list[DoCommand]:
        """The DO commands of the legs entered since the last call, in mission order."""
        taken, self._actions = self._actions, []
        return taken

    def peek_next(self) -> Leg | None:
        """The leg after the active one (built on first call); None after an endless leg."""
        if self.leg.endless:
            return None
        if self._next is None:
            self._next = next(self._legs, None)
        return None if self._next is None else self._feasible(self._next)

    def _feasible(self, leg: Leg) -> Leg:
        """``leg`` as the airframe can fly it (``plan``), with the estimates of now; an orbit
        widened is noted (one note per item, the latest radius)."""
        if self.plan is None:
            return leg
        flown, note = self.plan.feasible(leg)
        if note is not None:
            prefix = f"item {leg.item_seq}: orbit radius"
            self.notes[:] = [n for n in self.notes if not n.startswith(prefix)] + [note]
        return flown

    def update(self, position: PointNE, alt_m: float, time_s: float,
               ground_speed_m_s: float | None = None, wind_m_s: tuple[float, float] | None = None,
               course_rad: float | None = None) -> Leg:
        """Feed the aircraft's position [m], altitude above the origin [m] and time [s];
        the active leg after every exit this satisfies. ``ground_speed_m_s``: present ground
        speed [m/s]; ``wind_m_s``: a wind estimate (north, east) [m/s], for ``anticipation_wind``;
        ``course_rad``: the ground course [rad] for ``loiter_exit`` (default: the direction of
        the last move)."""
        self._wind = wind_m_s
        self._track_course(position, course_rad)
        self.completion.observe(position)
        if self.plan is not None and self.leg.orbit is not None:
            self.leg = self._feasible(self._leg_as_planned)  # what is learnt in the turn counts at once
        for _ in range(16):  # several short legs can end in one step
            if self._leg_start_s is None:
                self._leg_start_s = time_s
            if self.leg.endless or not self._leg_done(position, alt_m, time_s, ground_speed_m_s):
                break
            self._advance(position, ground_speed_m_s)
        return self._flown()

    def _flown(self) -> Leg:
        """The leg the law is to fly now: the active one, or while the switching flies back to an
        unreached waypoint (``CarrotSwitching.returning``), that waypoint as a point (a line of
        zero length at the leg's end: "go to the point")."""
        leg = self.leg
        if (leg.line is None or not isinstance(self.switching, CarrotSwitching)
                or self.switching.returning != leg.index):
            return leg
        return replace(leg, line=Line(start=leg.line.end, end=leg.line.end))

    def _track_course(self, position: PointNE, course_rad: float | None) -> None:
        last = self._last_position
        if course_rad is not None:
            self._course = course_rad
        elif last is not None and math.hypot(position.north_m - last.north_m, position.east_m - last.east_m) > 1e-3:
            self._course = math.atan2(position.east_m - last.east_m, position.north_m - last.north_m)
        self._last_position = position

    def _advance(self, position: PointNE, ground_speed_m_s: float | None) -> None:
        finished = self.leg
        following = self.peek_next()  # the orbit widened with the estimates of now
        speed = ground_speed_m_s or finished.speed_m_s or self.settings.cruise_speed_m_s
        self.completion.leg_ended(finished, following, position, speed)
        assert following is not None and self._next is not None
        self._leg_as_planned, self._next = self._next, None
        self.leg = following
        self._actions.extend(following.actions)
        self._leg_start_s = None
        self._orbit_phi = None
        self._orbit_turned_rad = 0.0
        self._met_turned_rad = None
        self._mark_if_endless()

    def _mark_if_endless(self) -> None:
        if self.leg.endless:
            self.completion.entered_endless()

    def _leg_done(self, position: PointNE, alt_m: float, time_s: float,
                  ground_speed_m_s: float | None) -> bool:
        leg = self.leg
        if leg.line is not None:
            return self.switching.line_done(leg, position, ground_speed_m_s, self.peek_next, self._wind)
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
        if self.loiter_exit is not None and (met or self._met_turned_rad is not None):
            if self._met_turned_rad is None:
                self._met_turned_rad = self._orbit_turned_rad  # once met, it stays met
            return self.loiter_exit.loiter_done(leg, position, self._course,
                                                self._orbit_turned_rad - self._met_turned_rad, self.peek_next())
        return met

    def _aligned_for_exit(self, leg: Leg, phi: float, ground_speed_m_s: float | None) -> bool:
        following = self.peek_next()
        orbit = leg.orbit
        assert orbit is not None
        bearing = loiter_exit_bearing(orbit, following)
        if bearing is None:
            return True
        speed = ground_speed_m_s or leg.speed_m_s or self.settings.cruise_speed_m_s
        rho = (turn_radius_m(speed, self.settings.bank_limit_rad) if self.plan is None
               else self.plan.turn_radius_m(speed))
        ahead = wrap_pi(orbit.direction * (bearing - phi))
        return -LOITER_EXIT_LATE_RAD <= ahead <= min(rho / orbit.radius_m, 0.5 * math.pi)
