"""A pilot = a sequencer plus the law that flies its legs, chosen by name.

``LAWS`` is the one list of law names (the config, the command line and compare use it).
``carrot`` and ``carrot-paper`` use the plain sequencer and the carrot chaser (``carrot``
with the strong-wind hold of carrot_mav.core.strong_wind and, when ``LawChoice.adaptive`` is
enabled, the plan learnt from the airframe of carrot_mav.core.airframe_plan; ``carrot-paper``
is the paper's law as it stands); ``l1`` uses ArduPlane's waypoint switching (``L1Sequencer``) and its L1
controller; ``npfg`` the NPFG-like follower that stands in for PX4's mission mode
(carrot_mav.core.npfg), with PX4's waypoint switching.
Shared by the offline simulator, the companion's follower and the fake vehicle's AUTO,
so that a law behaves the same in all three. Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

from carrot_mav.core.airframe_plan import AdaptiveSettings, AirframePlan
from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.guidance import REVERSAL_ERROR_RAD, CarrotGains, Guidance, NavState, follow_line, follow_orbit
from carrot_mav.core.l1 import L1Params
from carrot_mav.core.l1_pilot import L1Pilot, L1Sequencer
from carrot_mav.core.legs import Leg
from carrot_mav.core.mission import Mission
from carrot_mav.core.npfg import NpfgParams, NpfgSwitching, follow_leg
from carrot_mav.core.orbit_entry import INSIDE_EXIT_MAX_TURN_RATIO, ahead_on_arc
from carrot_mav.core.reversal_bulb import BULB_MAX_WIND_RATIO, bulb_done, bulb_orbit, reverses
from carrot_mav.core.sequencer import Sequencer
from carrot_mav.core.sequencer_settings import SequencerSettings
from carrot_mav.core.shapes import Line, Orbit
from carrot_mav.core.strong_wind import WindHold
from carrot_mav.core.turn_predict import turn_side
from carrot_mav.core.upwind_turn import UpwindTurn

LAWS = ("carrot", "carrot-paper", "l1", "npfg")
"""The guidance laws, by name: the carrot chaser with our defaults, with the paper's, ArduPilot's L1,
and the NPFG-like stand-in for PX4's own mission mode."""

POINT_M = 1e-6
"""A line shorter than this [m] is a point: the adaptive law flies to it (``CarrotPilot._to_point``)."""
POINT_TURN_MARGIN = 1.2
"""Flying to a point: the turn circle it must lie outside of is this x the planned turn radius [-]."""
POINT_RELEASE_RAD = math.radians(20.0)
"""Flying to a point: the turn chosen is held at the limit until the point is this near ahead [rad]."""

REVERSAL_RELEASE_RAD = math.radians(10.0)
"""On a line, a reversal turn once committed to is held until the course error is this much under
REVERSAL_ERROR_RAD [rad]: a turn begun near 150 degrees of error can dip under it and rise again as the
line law's desired course moves, and the side chosen afresh then swung the turn round the other way."""

ORBIT_RATE_MAX_DT_S = 1.0
"""The course rate is measured between two calls at most this far apart [s] (else taken as 0)."""
ORBIT_RATE_FILTER_S = 0.3
"""Time constant of the low-pass filter on the measured course rate [s]."""

Steer = Callable[[NavState, Leg, float], Guidance]
"""(nav, active leg, time_s) -> the law's output."""


@dataclass(frozen=True, kw_only=True, slots=True)
class LawChoice:
    """Everything that selects and tunes a law (``npfg``: the NPFG tuning, PX4's defaults
    unless given; ``adaptive``: how the ``carrot`` law learns the airframe, None = it does not)."""

    law: str
    gains: CarrotGains
    settings: SequencerSettings
    l1: L1Params
    npfg: NpfgParams = NpfgParams()
    adaptive: AdaptiveSettings | None = None

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ValueError(f"law must be one of {', '.join(LAWS)}, got {self.law!r}")


def make_pilot(mission: Mission, origin: GeoPoint, choice: LawChoice, *, start: PointNE,
               start_alt_m: float, start_seq: int = 1) -> tuple[Sequencer, Steer]:
    """The sequencer (flying from item ``start_seq``) and the steering function for ``choice.law``."""
    if choice.law == "l1":
        # the carrot-only switching options do not apply to it (ArduPlane's own loiter exit,
        # lined up with the next waypoint, is the L1 sequencer's)
        settings = replace(choice.settings, turn_anticipation=False, orbit_entry_anticipation=False,
                           loiter_exit_alignment=False, anticipation_wind=False)
        l1_sequencer = L1Sequencer(mission, origin, settings, start=start, start_alt_m=start_alt_m,
                                   start_seq=start_seq, l1=choice.l1)
        pilot = L1Pilot(choice.l1)
        return l1_sequencer, lambda nav, leg, t: pilot.guide(nav, leg, l1_sequencer.peek_next(), t)
    if choice.law == "npfg":
        return _npfg_pilot(mission, origin, choice, start=start, start_alt_m=start_alt_m, start_seq=start_seq)
    plan = None
    if choice.law == "carrot" and choice.adaptive is not None and choice.adaptive.enabled:
        plan = AirframePlan(choice.adaptive, bank_limit_rad=choice.gains.bank_limit_rad,
                            cruise_speed_m_s=choice.settings.cruise_speed_m_s)
    sequencer = Sequencer(mission, origin, choice.settings, start=start, start_alt_m=start_alt_m,
                          start_seq=start_seq, plan=plan)
    return sequencer, CarrotPilot(choice.gains, strong_wind=choice.law == "carrot", plan=plan)


class CarrotPilot:
    """The carrot chaser as a ``Steer``, with the strong-wind hold when ``strong_wind``
    (``hold``: the ``WindHold``, or None) and, with a ``plan``, learning the airframe from each
    ``NavState`` (its roll) and the turn rates it commands, and flying with the plan's lookahead."""

    def __init__(self, gains: CarrotGains, *, strong_wind: bool, plan: AirframePlan | None = None) -> None:
        self.gains = gains
        self.plan = plan
        self._turn_sign = 0.0  # the side a reversal turn is committed to (adaptive law), 0 = none
        self._prev: Line | None = None  # the line flown before the present one (adaptive law)
        self._line: Line | None = None
        self._away: float | None = 0.0  # flying to a point: the side held (+1 right), 0 = none yet, None = done
        self._bulb: Orbit | None = None  # the bulb turn's circle, while one is flown (adaptive law)
        self._bulb_line: Line | None = None  # the reversed line the bulb was decided for
        self._last_course: tuple[float, float] | None = None  # (time [s], course [rad]) of the last call
        self._course_rate = 0.0  # the course rate measured between the last two calls [rad/s]
        self.hold = WindHold(k1=gains.k1, accel_limit_m_s2=gains.accel_limit_m_s2) if strong_wind else None
        self._upwind = UpwindTurn()  # the end orbit in strong wind (adaptive law)

    def __call__(self, nav: NavState, leg: Leg, time_s: float) -> Guidance:
        """The law's output for ``leg`` at ``time_s`` [s] (held when the wind says so)."""
        gains = self.gains
        if self.plan is not None:
            self.plan.observe(time_s, nav.heading_rad, nav.roll_rad, nav.airspeed_m_s)
            gains = self.plan.gains(gains)
        if leg.line is None:
            self._prev = self._line = None  # an orbit: no corner to choose a side at, now or after it
        elif leg.line != self._line and leg.line.length_m >= POINT_M:
            self._prev, self._line = self._line, leg.line
        if self.plan is not None and leg.line is not None and leg.line.length_m < POINT_M:
            guidance = self._to_point(nav, leg.line, gains)  # the sequencer's way back to a waypoint
        else:
            self._away = 0.0
            guidance = self._orbit_led(nav, leg, gains, time_s)
            if self.plan is not None and leg.line is not None:
                guidance = self._bulb_turn(nav, leg.line, gains, guidance)
            elif self.plan is not None and leg.orbit is not None and (leg.end or not leg.reaches_item and leg.endless):
                guidance = self._upwind.apply(nav, leg.orbit, leg.index, guidance, gains.accel_limit_m_s2,
                                              self.plan.accel_m_s2)
        if self.plan is not None and not self._away:
            guidance = self._committed(nav, guidance, gains)
        if self.hold is not None:
            guidance = self.hold.apply(nav, guidance, time_s, leg.line.end if leg.line is not None else None)
        if self.plan is not None:
            self.plan.command_rate(guidance.yaw_rate_rad_s, nav.airspeed_m_s)
        return guidance

    def _to_point(self, nav: NavState, point: Line, gains: CarrotGains) -> Guidance:
        """Go to ``point.end`` (the sequencer's way back to an unreached waypoint). The side is
        chosen once: toward the point when it lies outside the circle the aircraft would turn on
        toward it (``plan``'s turn radius at the ground speed x ``POINT_TURN_MARGIN``, plus the
        roll lead), else away from it, the long way round; the turn is held at the limit until
        the point is within ``POINT_RELEASE_RAD`` ahead, then the law flies straight at it."""
        assert self.plan is not None
        guidance = follow_line(nav, point, gains)
        error = wrap_pi(guidance.desired_course_rad - nav.course_rad)
        if self._away == 0.0:
            toward = 1.0 if error >= 0.0 else -1.0
            speed = max(nav.ground_speed_m_s, nav.airspeed_m_s, 1.0)
            radius = POINT_TURN_MARGIN * self.plan.turn_radius_m(speed) + self.plan.lead_m(speed)
            side = nav.course_rad + toward * 0.5 * math.pi
            c_n = nav.position.north_m + radius * math.cos(side)
            c_e = nav.position.east_m + radius * math.sin(side)
            inside = math.hypot(point.end.north_m - c_n, point.end.east_m - c_e) < radius
            self._away = -toward if inside else toward
        if self._away is None or abs(error) < POINT_RELEASE_RAD:
            self._away = None  # released: straight at the point from here on
            return guidance
        u = self._away * gains.accel_limit_m_s2
        rate = (guidance.yaw_rate_rad_s * u / guidance.lateral_accel_m_s2 if guidance.lateral_accel_m_s2 != 0.0
                else u / max(nav.ground_speed_m_s, 1.0))
        return replace(guidance, lateral_accel_m_s2=u, yaw_rate_rad_s=rate)

    def _bulb_turn(self, nav: NavState, line: Line, gains: CarrotGains, guidance: Guidance) -> Guidance:
        """On a line that reverses the one before it, a reversal is flown as a bulb turn
        (carrot_mav.core.reversal_bulb) on the turn radius at the airspeed plus the wind, unless the wind
        is over BULB_MAX_WIND_RATIO x the airspeed (the circle would grow too wide): the bulb's circle is
        chosen when the reversal begins and flown until the aircraft is round it."""
        assert self.plan is not None
        if self._bulb_line != line:
            error = wrap_pi(guidance.desired_course_rad - nav.course_rad)
            if abs(error) <= REVERSAL_ERROR_RAD or not reverses(self._prev, line):
                return guidance
            wind = math.hypot(*nav.wind_m_s) if nav.wind_m_s is not None else 0.0
            airspeed = max(nav.airspeed_m_s, 1.0)
            side = 1.0 if guidance.lateral_accel_m_s2 >= 0.0 else -1.0
            self._bulb_line = line  # decided once: a bulb, or (no room for one, or strong wind) the plain reversal
            self._bulb = (bulb_orbit(nav.position, line, self.plan.turn_radius_m(airspeed), side)
                          if wind <= BULB_MAX_WIND_RATIO * airspeed else None)
        orbit = self._bulb
        if orbit is None:
            return guidance
        if bulb_done(nav.position, nav.course_rad, line, orbit):
            self._bulb = None
            return guidance
        return follow_orbit(nav, orbit, gains)

    def _orbit_led(self, nav: NavState, leg: Leg, gains: CarrotGains, time_s: float) -> Guidance:
        """``carrot_steer``; with a ``plan``, a loiter (an orbit not at the mission's end) not yet captured
        (farther from its circle than the plan's ``capture_m``) is flown from where the aircraft will be
        one roll lead (lead_per_tau x tau) on along the arc it is turning on (``ahead_on_arc``), with
        the cross-track error of now: the S-turn onto a circle reverses its bank a roll lag earlier.
        With a ``plan`` every orbit is steered for the plan's circle in the wind (``AirframePlan.wind_orbit``),
        its cross-track and along-track still measured on the leg's own circle."""
        self._measure_course_rate(nav, time_s)
        if self.plan is None or leg.orbit is None:
            return carrot_steer(nav, leg, gains, inside_exit=self._inside_exit(nav, leg))
        steered = replace(leg, orbit=self.plan.wind_orbit(leg.orbit, nav.position, nav.airspeed_m_s, nav.wind_m_s))
        inside_exit = self._inside_exit(nav, steered)
        orbit = leg.orbit
        dist = math.hypot(nav.position.north_m - orbit.centre.north_m, nav.position.east_m - orbit.centre.east_m)
        if (leg.end or nav.ground_speed_m_s < gains.min_ground_speed_m_s
                or abs(dist - orbit.radius_m) <= self.plan.capture_m(max(nav.airspeed_m_s, 1.0))):
            return _on_leg(carrot_steer(nav, steered, gains, inside_exit=inside_exit), orbit, steered, dist)
        lead_s = self.plan.settings.lead_per_tau * self.plan.estimator.roll_tau_s
        guidance = carrot_steer(ahead_on_arc(nav, self._course_rate, lead_s), steered, gains, inside_exit=inside_exit)
        return _on_leg(guidance, orbit, steered, dist)

    def _measure_course_rate(self, nav: NavState, time_s: float) -> None:
        """The course rate [rad/s] from this call's course and the last one's, low-passed
        (ORBIT_RATE_FILTER_S: the raw difference of two GPS courses 0.05 s apart is noise of about
        0.3 rad/s); 0 after a gap of more than ORBIT_RATE_MAX_DT_S."""
        last, self._last_course = self._last_course, (time_s, nav.course_rad)
        if last is None or not 0.0 < time_s - last[0] <= ORBIT_RATE_MAX_DT_S:
            self._course_rate = 0.0
            return
        dt = time_s - last[0]
        gain = dt / (dt + ORBIT_RATE_FILTER_S)
        self._course_rate += gain * (wrap_pi(nav.course_rad - last[1]) / dt - self._course_rate)

    def _inside_exit(self, nav: NavState, leg: Leg) -> bool:
        """Fly on to where the course leaves the orbit's circle (``follow_orbit``'s ``inside_exit``):
        the adaptive law, on an orbit the airframe can turn well inside (carrot_mav.core.orbit_entry)."""
        if self.plan is None or leg.orbit is None:
            return False
        if nav.wind_m_s is not None and nav.airspeed_m_s - math.hypot(*nav.wind_m_s) < self.gains.min_ground_speed_m_s:
            return False  # a crawl into the wind: flying on is a dash downwind (and the course is unreliable)
        return self.plan.turn_radius_m(max(nav.airspeed_m_s, 1.0)) <= INSIDE_EXIT_MAX_TURN_RATIO * leg.orbit.radius_m

    def _committed(self, nav: NavState, guidance: Guidance, gains: CarrotGains) -> Guidance:
        """In a reversal (course error over 150 degrees) keep turning the way the turn began, at
        the limit: near 180 degrees the error's sign flips with every wobble, and a turn that
        changes its mind swings wide. On a line after a line the side is chosen once, when the
        reversal begins, by ``turn_side`` (the side whose predicted turn strays less from the path),
        and on a line the turn is held until the error is REVERSAL_RELEASE_RAD under 150 degrees."""
        error = wrap_pi(guidance.desired_course_rad - nav.course_rad)
        release = REVERSAL_ERROR_RAD
        if self._turn_sign != 0.0 and self._line is not None:
            release -= REVERSAL_RELEASE_RAD
        if abs(error) <= release or guidance.lateral_accel_m_s2 == 0.0:
            self._turn_sign = 0.0
            return guidance
        if self._turn_sign == 0.0:
            self._turn_sign = math.copysign(1.0, guidance.lateral_accel_m_s2)
            if self._prev is not None and self._line is not None and self.plan is not None:
                self._turn_sign = turn_side(nav.position, nav.heading_rad, max(nav.airspeed_m_s, 1.0),
                                            self.plan.accel_m_s2, nav.wind_m_s, (self._prev, self._line),
                                            self._turn_sign)
        u = self._turn_sign * gains.accel_limit_m_s2
        rate = guidance.yaw_rate_rad_s * u / guidance.lateral_accel_m_s2
        return replace(guidance, lateral_accel_m_s2=u, yaw_rate_rad_s=rate)


def airframe_plan_of(steer: Steer) -> AirframePlan | None:
    """The adaptive law's ``AirframePlan`` inside a steering function from ``make_pilot``, if any."""
    return steer.plan if isinstance(steer, CarrotPilot) else None


def wind_hold_of(steer: Steer) -> WindHold | None:
    """The strong-wind hold inside a steering function from ``make_pilot``, if it has one."""
    return steer.hold if isinstance(steer, CarrotPilot) else None


def _on_leg(guidance: Guidance, orbit: Orbit, steered: Leg, dist_m: float) -> Guidance:
    """``guidance`` computed on ``steered``'s circle, its cross-track and along-track on ``orbit`` (the leg's),
    the aircraft ``dist_m`` [m] from its centre."""
    along = guidance.along_track_m
    if steered.orbit is not None and steered.orbit.radius_m != orbit.radius_m:
        along *= orbit.radius_m / steered.orbit.radius_m
    return replace(guidance, xtrack_m=orbit.direction * (orbit.radius_m - dist_m), along_track_m=along)


def carrot_steer(nav: NavState, leg: Leg, gains: CarrotGains, *, inside_exit: bool = False) -> Guidance:
    """The carrot chaser for the leg's shape (``inside_exit``: see ``follow_orbit``)."""
    if leg.line is not None:
        return follow_line(nav, leg.line, gains)
    assert leg.orbit is not None
    return follow_orbit(nav, leg.orbit, gains, inside_exit=inside_exit)


def _npfg_pilot(mission: Mission, origin: GeoPoint, choice: LawChoice, *, start: PointNE, start_alt_m: float,
                start_seq: int) -> tuple[Sequencer, Steer]:
    """PX4's way: no turn anticipation, NPFG's switch distance, NPFG on every leg."""
    settings = replace(choice.settings, turn_anticipation=False, orbit_entry_anticipation=False,
                       loiter_exit_alignment=False, anticipation_wind=False)
    params = choice.npfg
    sequencer = Sequencer(mission, origin, settings, start=start, start_alt_m=start_alt_m, start_seq=start_seq,
                          switching=NpfgSwitching(params))
    return sequencer, lambda nav, leg, t: follow_leg(nav, leg, params)
