"""Turns planned from the airframe the carrot law is really flying: the adaptive law's plan.

``AirframePlan`` holds an ``AirframeEstimator`` (carrot_mav.core.airframe_estimate) and gives
the sequencer and the law what they plan with, from the estimates, the bank limit and the
speed:

- the lateral acceleration the airframe really gives at the bank limit,
  a = g tan(bank limit) x eta, and so the minimum turn radius R = V^2 / a;
- the turn lead: anticipated turns start ``lead_per_tau`` x tau x V earlier (the distance
  flown while the bank builds up);
- the lookahead time: at least ``lookahead_per_tau`` x tau seconds of ground speed (a slow
  roll needs a farther carrot, or the loop overshoots);
- capture before anticipation: the end of a line is anticipated only once the aircraft has
  captured that line (|cross-track| <= max(``capture_m``, 0.1 R)), so anticipation never
  chains from one corner into the next;
- feasible orbits: an orbit whose radius is below ``orbit_margin`` x R (at its airspeed) is
  flown on that radius instead, with a note; one planned below ``TINY_ORBIT_RATIO`` of it is a
  loiter round a point (``tiny``);
- corners before the airframe is learnt (``corner_caution``, ``corner_lead_m``): in a wind near the
  airspeed a corner's roll lead hedges a roll time constant that is still the starting guess;
- orbits in wind (``wind_orbit``, ``wind_bias_m``): where the downwind side of a circle needs more
  than the bank limit, the law steers for a circle tightened where the tangent runs with the wind.

Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from carrot_mav.core.airframe_estimate import AirframeEstimator
from carrot_mav.core.geo import GRAVITY_M_S2, PointNE
from carrot_mav.core.guidance import CarrotGains
from carrot_mav.core.leg import Leg
from carrot_mav.core.shapes import Orbit

WIND_BIAS_MAX_RATIO = 0.7
"""``wind_bias_m``: no bias with the wind estimate over this x the airspeed [-]."""
WIND_BIAS_MAX_SHARE = 0.5
"""``wind_bias_m``: the circle steered for is at least (1 - this) x the orbit's radius [-]."""
_EPS_M_S = 0.1
UNLEARNT_ROLL_TAU_S = 0.8
"""``corner_lead_m``: a corner planned before the roll fit has moved takes tau as at least this [s]
(the starting 0.5 s is the fastest third of the grid's 0.2-1.2 s)."""
CAUTION_WIND_RATIOS = (0.5, 0.8)
"""``corner_caution``: none in a wind below the first x the airspeed, all of it above the second [-]."""

TINY_ORBIT_RATIO = 0.25
"""An orbit planned below this fraction of the radius it is flown at is a loiter round a point [-]."""


@dataclass(frozen=True, kw_only=True, slots=True)
class AdaptiveSettings:
    """How the adaptive carrot law learns and plans (no defaults: the config gives them).

    enabled: learn and plan from the airframe (False: the fixed plan of the settings)
    roll_tau_s: nominal roll time constant, the estimate's start [s], > 0
    turn_efficiency: nominal turn efficiency, the estimate's start [-], (0, 1.5]
    efficiency_learn_s: filter time of the efficiency estimate [s], > 0
    roll_window_s: memory of the roll fit, in seconds of valid samples [s], > 0
    lead_per_tau: turn lead = this x tau x ground speed [-], >= 0
    lookahead_per_tau: lookahead time >= this x tau [-], >= 0
    capture_m: a line counts as captured within max(this, 0.1 R) of it [m], > 0
    orbit_margin: orbits are flown no tighter than this x the minimum turn radius [-], >= 1
    reversal_upwind: in a reversal (course error over 150 degrees) turn toward the side the wind
        comes from (``CarrotGains.reversal_upwind``), whatever the gains say
    slow_wind_heading: below the law's minimum ground speed, steer the heading that flies the
        desired course in the estimated wind (``CarrotGains.slow_wind_heading``)
    fly_back: a line that would end with its waypoint not reached, while a turn toward the waypoint
        can still reach it (outside 1.2 x the planned turn circle), is held and the aircraft flies
        back to the waypoint instead of skipping it
    """

    enabled: bool
    roll_tau_s: float
    turn_efficiency: float
    efficiency_learn_s: float
    roll_window_s: float
    lead_per_tau: float
    lookahead_per_tau: float
    capture_m: float
    orbit_margin: float
    reversal_upwind: bool
    fly_back: bool
    slow_wind_heading: bool

    def __post_init__(self) -> None:
        for name in ("roll_tau_s", "turn_efficiency", "efficiency_learn_s", "roll_window_s", "capture_m"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be > 0, got {value}")
        for name in ("lead_per_tau", "lookahead_per_tau"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be >= 0, got {value}")
        if not math.isfinite(self.orbit_margin) or self.orbit_margin < 1.0:
            raise ValueError(f"orbit_margin must be >= 1, got {self.orbit_margin}")


class AirframePlan:
    """The estimator and what is planned from it (see the module doc); ``bank_limit_rad`` [rad]
    is the bank the airframe may use, ``cruise_speed_m_s`` [m/s] the airspeed before any change."""

    def __init__(self, settings: AdaptiveSettings, *, bank_limit_rad: float, cruise_speed_m_s: float) -> None:
        self.settings = settings
        self.bank_limit_rad = bank_limit_rad
        self.cruise_speed_m_s = cruise_speed_m_s
        self.estimator = AirframeEstimator(roll_tau_s=settings.roll_tau_s, turn_efficiency=settings.turn_efficiency,
                                           bank_limit_rad=bank_limit_rad,
                                           efficiency_learn_s=settings.efficiency_learn_s,
                                           roll_window_s=settings.roll_window_s)
        self.widened: dict[int, float] = {}
        """Orbit item seq -> the radius it was flown at, for the orbits below the minimum [m]."""
        self.planned: dict[int, float] = {}
        """Orbit item seq -> its radius as planned, for the orbits widened [m]."""

    @property
    def accel_m_s2(self) -> float:
        """Lateral acceleration at the bank limit, g tan(bank limit) x eta [m/s^2]."""
        return GRAVITY_M_S2 * math.tan(self.bank_limit_rad) * self.estimator.turn_efficiency

    def turn_radius_m(self, speed_m_s: float) -> float:
        """Minimum turn radius at this speed, V^2 / a [m]."""
        return speed_m_s * speed_m_s / self.accel_m_s2

    def lead_m(self, speed_m_s: float) -> float:
        """How much earlier an anticipated turn starts: lead_per_tau x tau x V [m]."""
        return self.settings.lead_per_tau * self.estimator.roll_tau_s * speed_m_s

    def corner_caution(self, wind_m_s: tuple[float, float] | None, airspeed_m_s: float) -> float:
        """How far [0, 1] a corner's anticipation hedges the estimates not yet learnt, in the estimated
        wind ``wind_m_s`` (north, east) [m/s] at ``airspeed_m_s`` [m/s]: 0 below CAUTION_WIND_RATIOS[0] x the
        airspeed, 1 above CAUTION_WIND_RATIOS[1], linear between. In a wind near the airspeed the turn out
        of a tailwind drifts downwind for as long as it lasts (dpsi V / a): a turn planned with a starting
        guess too quick begins late and overshoots (slow_square's first corner), while in lighter wind the
        starting guess is the better plan (the nominal bench, where it is the truth). Only the roll lead
        hedges: the efficiency scales the wind-turn term, the largest in such a wind, and hedged too it
        turned the nominal airframe's first corner 17 m early (test_slow_wind_heading, wind from 180)."""
        if wind_m_s is None:
            return 0.0
        low, high = CAUTION_WIND_RATIOS
        ratio = math.hypot(*wind_m_s) / max(airspeed_m_s, 1.0)
        return min(max((ratio - low) / (high - low), 0.0), 1.0)

    def corner_lead_m(self, speed_m_s: float, caution: float) -> float:
        """A corner's roll lead [m] at ``speed_m_s`` [m/s]: ``lead_m``, with tau moved ``caution`` [0, 1] of
        the way up to UNLEARNT_ROLL_TAU_S while the roll fit has not moved it (``roll_fitted``)."""
        est = self.estimator
        tau = est.roll_tau_s
        if not est.roll_fitted:
            tau += caution * max(UNLEARNT_ROLL_TAU_S - tau, 0.0)
        return self.settings.lead_per_tau * tau * speed_m_s

    def capture_m(self, speed_m_s: float) -> float:
        """A line is captured within this of it [m]: max(capture_m, 0.1 R)."""
        return max(self.settings.capture_m, 0.1 * self.turn_radius_m(speed_m_s))

    def gains(self, gains: CarrotGains) -> CarrotGains:
        """``gains`` with the lookahead time raised to lookahead_per_tau x tau when that is longer
        (and the upwind reversal when ``reversal_upwind``)."""
        floor = self.settings.lookahead_per_tau * self.estimator.roll_tau_s
        if self.settings.reversal_upwind and not gains.reversal_upwind:
            gains = replace(gains, reversal_upwind=True)
        if self.settings.slow_wind_heading and not gains.slow_wind_heading:
            gains = replace(gains, slow_wind_heading=True)
        if floor <= gains.lookahead_time_s:
            return gains
        return replace(gains, lookahead_time_s=floor)

    def observe(self, time_s: float, heading_rad: float, roll_rad: float | None, airspeed_m_s: float) -> None:
        """Feed the estimator a sample: vehicle time [s], heading [rad], measured bank [rad] or
        None, airspeed [m/s]."""
        self.estimator.observe(time_s, heading_rad, roll_rad=roll_rad, airspeed_m_s=airspeed_m_s)

    def command_rate(self, rate_rad_s: float, airspeed_m_s: float) -> None:
        """The law's turn rate [rad/s] just commanded: taken as the ideal coordinated bank
        atan(V r / g) until the output stage says what bank it sent (``command_bank``)."""
        self.estimator.command(math.atan(max(airspeed_m_s, 0.0) * rate_rad_s / GRAVITY_M_S2))

    def command_bank(self, bank_rad: float) -> None:
        """The bank [rad] the output stage really sent for the last command."""
        self.estimator.command(bank_rad)

    def tiny(self, leg: Leg) -> bool:
        """``leg`` is an orbit widened from less than TINY_ORBIT_RATIO x the radius it is flown at
        (a loiter round a point: the circle is all the airframe's, none of the plan's)."""
        if leg.orbit is None or leg.item_seq not in self.planned:
            return False
        return self.planned[leg.item_seq] < TINY_ORBIT_RATIO * leg.orbit.radius_m

    def feasible(self, leg: Leg) -> tuple[Leg, str | None]:
        """``leg``, or for an orbit tighter than orbit_margin x R at its airspeed, the same orbit on
        that radius and a note saying so."""
        orbit = leg.orbit
        if orbit is None:
            return leg, None
        speed = leg.speed_m_s or self.cruise_speed_m_s
        tightest = self.settings.orbit_margin * self.turn_radius_m(speed)
        if orbit.radius_m >= tightest:
            self.planned.pop(leg.item_seq, None)
            return leg, None
        self.widened[leg.item_seq] = tightest
        self.planned[leg.item_seq] = orbit.radius_m
        margin = "" if self.settings.orbit_margin == 1.0 else f"{self.settings.orbit_margin:g} x "
        note = (f"item {leg.item_seq}: orbit radius {orbit.radius_m:.0f} m is below {margin}"
                f"the minimum turn radius {self.turn_radius_m(speed):.0f} m at {speed:.1f} m/s (bank limit "
                f"{math.degrees(self.bank_limit_rad):.0f} deg, turn efficiency {self.estimator.turn_efficiency:.2f}): "
                f"flown on {tightest:.0f} m (an air circle: in wind the ground track drifts wider downwind)")
        return replace(leg, orbit=replace(orbit, radius_m=tightest)), note

    def wind_orbit(self, orbit: Orbit, position: PointNE, airspeed_m_s: float,
                   wind_m_s: tuple[float, float] | None) -> Orbit:
        """The circle the law steers for at ``position`` on ``orbit`` in the estimated wind ``wind_m_s``
        (north, east) [m/s] at ``airspeed_m_s`` [m/s]: ``orbit`` itself, or where the bank limit cannot hold
        it downwind, a circle tightened where its tangent runs with the wind (see ``wind_bias_m``)."""
        bias = wind_bias_m(orbit, position, airspeed_m_s, wind_m_s, self.accel_m_s2)
        return orbit if bias <= 0.0 else replace(orbit, radius_m=orbit.radius_m - bias)


def wind_bias_m(orbit: Orbit, position: PointNE, airspeed_m_s: float, wind_m_s: tuple[float, float] | None,
                accel_m_s2: float) -> float:
    """How much tighter than ``orbit`` [m] the law steers at ``position`` in the wind ``wind_m_s`` [m/s].

    Downwind a circle needs (V + w)^2 / r of lateral acceleration; where that is more than the bank
    limit's ``accel_m_s2`` [m/s^2] the track is blown out past the circle by about
    excess = (V + w)^2 / a - r. Steering for a circle tighter by excess x (the share of the wind
    along the tangent at the aircraft's bearing from the centre, 0 where the tangent runs across or
    into the wind) begins the downwind turn inside the circle, so the blown-out arc straddles it
    instead of lying all outside; upwind, where the circle can be held, nothing changes. At most
    ``WIND_BIAS_MAX_SHARE`` x r; none without a wind estimate or with the wind over
    ``WIND_BIAS_MAX_RATIO`` x the airspeed (a crawl upwind: a tighter circle only swings wider)."""
    if wind_m_s is None:
        return 0.0
    wind = math.hypot(*wind_m_s)
    airspeed = max(airspeed_m_s, 1.0)
    if wind < _EPS_M_S or wind > WIND_BIAS_MAX_RATIO * airspeed:
        return 0.0
    excess = (airspeed + wind) ** 2 / accel_m_s2 - orbit.radius_m
    if excess <= 0.0:
        return 0.0
    d_n = position.north_m - orbit.centre.north_m
    d_e = position.east_m - orbit.centre.east_m
    tangent = math.atan2(d_e, d_n) + orbit.direction * 0.5 * math.pi
    share = (wind_m_s[0] * math.cos(tangent) + wind_m_s[1] * math.sin(tangent)) / wind
    return min(max(share, 0.0) * excess, WIND_BIAS_MAX_SHARE * orbit.radius_m)
