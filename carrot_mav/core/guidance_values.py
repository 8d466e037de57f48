"""The values the carrot-chasing law (carrot_mav.core.guidance) works on: what it reads of the
aircraft (``NavState``), its gains and limits (``CarrotGains``) and what it returns
(``Guidance``). ``NavState`` and ``Guidance`` are shared by every law here (L1, NPFG).

Conventions (DESIGN.md): local north/east metres; course from north, clockwise positive;
cross-track positive = right of the track; lateral acceleration [m/s^2] and yaw rate [rad/s]
positive = turning right. Pure data and its checks: no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.geo import GRAVITY_M_S2, PointNE


@dataclass(frozen=True, kw_only=True, slots=True)
class NavState:
    """What the law needs to know about the aircraft.

    position: local north/east [m]; course_rad: course over ground [rad];
    ground_speed_m_s [m/s]; heading_rad: nose direction [rad] (used when the ground speed
    is below the fallback threshold); airspeed_m_s [m/s]; wind_m_s: the wind estimate
    (north, east) [m/s], None when unknown (no measured airspeed): the strong-wind hold
    (carrot_mav.core.strong_wind) needs it, the law uses it for the side of a reversal and for
    ``slow_wind_heading``; roll_rad: the measured
    bank [rad] (ATTITUDE roll), None when unknown: the adaptive law learns the airframe from it.
    """

    position: PointNE
    course_rad: float
    ground_speed_m_s: float
    heading_rad: float
    airspeed_m_s: float
    wind_m_s: tuple[float, float] | None = None
    roll_rad: float | None = None


@dataclass(frozen=True, kw_only=True, slots=True)
class CarrotGains:
    """Gains and limits of the carrot chaser (no defaults: the config or ``paper()`` gives them).

    lookahead_m: delta, distance of the VTP ahead of the projection [m], > 0
    lookahead_time_s: if > 0, the lookahead is at least this many seconds of ground
        speed (delta_eff = max(delta, T V_ground)) [s], >= 0
    k1: heading-error gain [1/s], > 0
    k2: cross-track gain [1/s^2], >= 0 (0 = the paper's basic law)
    orbit_lookahead_rad: lambda, angle of the VTP ahead on the circle [rad], (0, pi/2]
    bank_limit_rad: bank limit giving |u| <= g tan(bank) [rad], (0, 1.4]
    intercept_limit_rad: largest angle between the desired course and the track [rad],
        (0, pi]; pi = no limit
    curvature_feedforward: add the orbit's centripetal acceleration V^2 / r to u, and aim
        at the tangent rather than the chord when on the circle
    min_ground_speed_m_s: below this ground speed the law steers the heading, not the
        course [m/s], >= 0
    orbit_tangent: fly an orbit like a line bent round the circle: desired course = the
        tangent at the aircraft's bearing from the centre, turned toward the circle by
        atan(e_r / delta) within the intercept limit (delta as on lines, in metres); with
        ``curvature_feedforward`` the feed-forward is V V_t / max(r/2, distance)
        (V_t = ground speed along the tangent), exact for that course field
    wind_rate_correction: output the heading rate that gives the course rate u / V_ground
        in wind, u / (V_air cos(course - heading)), instead of u / V_ground
    reversal_upwind: when the desired course is more than 150 degrees away, turn toward the
        side the wind comes from (estimated as ground velocity minus airspeed along the
        heading): the drift then shrinks the loop instead of stretching it
    slow_wind_heading: below ``min_ground_speed_m_s``, where the heading is steered, steer the
        heading that the wind triangle (the nav state's wind estimate) says flies the desired
        course, not the desired course itself (without it a crosswind at a crawl leaves a
        standing cross-track offset), with a shorter lookahead and a wider intercept
        (guidance.CRAWL_LOOKAHEAD_M, CRAWL_INTERCEPT_RAD) and the orbit feed-forward from the
        wind triangle's ground velocity; off by default, the adaptive law turns it on
    """

    lookahead_m: float
    lookahead_time_s: float
    k1: float
    k2: float
    orbit_lookahead_rad: float
    bank_limit_rad: float
    intercept_limit_rad: float
    curvature_feedforward: bool
    min_ground_speed_m_s: float
    orbit_tangent: bool
    wind_rate_correction: bool
    reversal_upwind: bool
    slow_wind_heading: bool

    def __post_init__(self) -> None:
        _check(self.lookahead_m > 0.0, "lookahead_m must be > 0", self.lookahead_m)
        _check(self.lookahead_time_s >= 0.0, "lookahead_time_s must be >= 0", self.lookahead_time_s)
        _check(self.k1 > 0.0, "k1 must be > 0", self.k1)
        _check(self.k2 >= 0.0, "k2 must be >= 0", self.k2)
        _check(0.0 < self.orbit_lookahead_rad <= math.pi / 2, "orbit_lookahead_rad must be in (0, pi/2]",
               self.orbit_lookahead_rad)
        _check(0.0 < self.bank_limit_rad <= 1.4, "bank_limit_rad must be in (0, 1.4]", self.bank_limit_rad)
        _check(0.0 < self.intercept_limit_rad <= math.pi, "intercept_limit_rad must be in (0, pi]",
               self.intercept_limit_rad)
        _check(self.min_ground_speed_m_s >= 0.0, "min_ground_speed_m_s must be >= 0",
               self.min_ground_speed_m_s)

    @property
    def accel_limit_m_s2(self) -> float:
        """The bank limit as a lateral acceleration, g tan(bank_limit_rad) [m/s^2]."""
        return lateral_accel_limit(self.bank_limit_rad)

    @classmethod
    def paper(cls, *, k1: float, k2: float, lookahead_m: float) -> CarrotGains:
        """The paper's law with these gains: fixed delta, no intercept cap, no feed-forward,
        none of the options, a 45 degree bank limit and a 20 degree orbit lookahead."""
        return cls(lookahead_m=lookahead_m, lookahead_time_s=0.0, k1=k1, k2=k2,
                   orbit_lookahead_rad=math.radians(20.0), bank_limit_rad=math.radians(45.0),
                   intercept_limit_rad=math.pi, curvature_feedforward=False, min_ground_speed_m_s=3.0,
                   orbit_tangent=False, wind_rate_correction=False, reversal_upwind=False,
                   slow_wind_heading=False)


def _check(ok: bool, message: str, value: float) -> None:
    if not ok or math.isnan(value):
        raise ValueError(f"{message}, got {value}")


@dataclass(frozen=True, kw_only=True, slots=True)
class Guidance:
    """The law's output.

    yaw_rate_rad_s: commanded turn rate [rad/s], + = right: the course rate u / V, or with
        ``wind_rate_correction`` the heading rate that gives it, u / (V_air cos crab)
    lateral_accel_m_s2: u [m/s^2], + = right, within the bank limit
    desired_course_rad: bearing to the VTP [rad]
    vtp: the virtual target point (local metres)
    xtrack_m: signed cross-track error [m], + = right of the track
    along_track_m: distance along the leg from its start (arc length on an orbit,
        measured from north in the direction of travel) [m]
    """

    yaw_rate_rad_s: float
    lateral_accel_m_s2: float
    desired_course_rad: float
    vtp: PointNE
    xtrack_m: float
    along_track_m: float


def lateral_accel_limit(bank_limit_rad: float) -> float:
    """Largest lateral acceleration of a coordinated turn at this bank: g tan(bank) [m/s^2]."""
    return GRAVITY_M_S2 * math.tan(bank_limit_rad)
