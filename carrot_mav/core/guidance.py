"""Carrot-chasing (virtual target point) guidance for straight legs and orbits.

Straight leg: Bhadani, "Path Planning of Unmanned System using Carrot-chasing Algorithm",
steps 3-8 of its algorithm, stated for any geometry as in DESIGN.md; the extended law
adds the cross-track term ``-K2 e`` (the paper's second equation). Orbit: the loiter
variant of Sujit, Saripalli & Sousa, "Unmanned aerial vehicle path following",
IEEE Control Systems Magazine 34(1), 2014, section "Carrot-chasing algorithm".

Conventions (DESIGN.md): local north/east metres; course from north, clockwise positive;
cross-track ``e`` positive = right of the track looking along it; lateral acceleration
``u`` [m/s^2] and yaw rate [rad/s] positive = turning right.

    beta = theta_u - theta,  R = R_u cos(beta),  e = R_u sin(beta)
    S = W_i + (R + delta) (cos theta, sin theta)
    psi_d = bearing(P -> S)
    u = K1 wrap(psi_d - psi) V - K2 e,   |u| <= g tan(bank_max),   rate = u / V

Options beyond the paper (all off in ``CarrotGains.paper()``): a lookahead that grows with
ground speed, a cap on the intercept angle, curvature feed-forward on orbits, the orbit
flown as a line bent round the circle (``orbit_tangent``), and a turn rate corrected for
the wind (``wind_rate_correction``); measured one by one in README "Tuning".
This module owns the law (``follow_line``, ``follow_orbit``), its gains (``CarrotGains``),
its input (``NavState``) and output (``Guidance``); the shapes it flies are
carrot_mav.core.shapes. Every function is pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2, PointNE
from carrot_mav.core.orbit_entry import inside_exit_course
from carrot_mav.core.shapes import Line, Orbit

_EPS_M = 1e-6
_MIN_SPEED_M_S = 1.0  # below this, rates are computed as if flying at 1 m/s
_MIN_CRAB_COS = 0.5  # wind_rate_correction: crab angles beyond 60 degrees count as 60
REVERSAL_ERROR_RAD = math.radians(150.0)
"""A course error larger than this [rad] is a reversal (the adaptive pilot commits its turn)."""
UPWIND_ERROR_RAD = math.radians(172.0)
"""``reversal_upwind``: course errors larger than this [rad] are turned toward the wind's side
(the long way round is then at most 30 degrees longer)."""
REVERSAL_MIN_CROSSWIND_M_S = 0.5
"""``reversal_upwind``: a crosswind weaker than this [m/s] does not choose the side."""


@dataclass(frozen=True, kw_only=True, slots=True)
class NavState:
    """What the law needs to know about the aircraft.

    position: local north/east [m]; course_rad: course over ground [rad];
    ground_speed_m_s [m/s]; heading_rad: nose direction [rad] (used when the ground speed
    is below the fallback threshold); airspeed_m_s [m/s]; wind_m_s: the wind estimate
    (north, east) [m/s], None when unknown (no measured airspeed): the strong-wind hold
    (carrot_mav.core.strong_wind) needs it, the law itself does not; roll_rad: the measured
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
                   orbit_tangent=False, wind_rate_correction=False, reversal_upwind=False)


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


def _steering(nav: NavState, gains: CarrotGains) -> tuple[float, float]:
    """(psi, V): course and ground speed, or heading and airspeed when nearly stopped."""
    if nav.ground_speed_m_s >= gains.min_ground_speed_m_s:
        return nav.course_rad, nav.ground_speed_m_s
    return nav.heading_rad, max(nav.airspeed_m_s, nav.ground_speed_m_s, 0.0)


def _command(psi_d: float, psi: float, speed: float, e: float, ff: float, gains: CarrotGains,
             nav: NavState | None = None) -> tuple[float, float]:
    """u = K1 wrap(psi_d - psi) V - K2 e (+ feed-forward), clamped; and the rate u / V
    (or, with ``wind_rate_correction`` while steering the course, u / (V_air cos crab))."""
    error = wrap_pi(psi_d - psi)
    if gains.reversal_upwind and nav is not None and abs(error) > UPWIND_ERROR_RAD:
        error = _upwind_turn(error, psi_d, nav)
    u = gains.k1 * error * speed - gains.k2 * e + ff
    limit = gains.accel_limit_m_s2
    u = min(max(u, -limit), limit)
    if gains.wind_rate_correction and nav is not None and nav.ground_speed_m_s >= gains.min_ground_speed_m_s:
        crab_cos = max(math.cos(nav.course_rad - nav.heading_rad), _MIN_CRAB_COS)
        return u, u / (max(nav.airspeed_m_s, _MIN_SPEED_M_S) * crab_cos)
    return u, u / max(speed, _MIN_SPEED_M_S)


def _upwind_turn(error: float, psi_d: float, nav: NavState) -> float:
    """The course error taken the long way round when that turns into the crosswind.

    The side is judged across the desired course ``psi_d``, which hardly moves while the
    aircraft turns, from the filtered wind estimate when the nav state carries one (else from
    this sample's ground velocity minus airspeed along the heading): judged across the
    present course, as it once was, the choice turned with the aircraft and could keep it
    circling the long way."""
    cross = _crosswind(nav, psi_d)
    if cross < -REVERSAL_MIN_CROSSWIND_M_S and error > 0.0:
        return error - 2.0 * math.pi
    if cross > REVERSAL_MIN_CROSSWIND_M_S and error < 0.0:
        return error + 2.0 * math.pi
    return error


def _crosswind(nav: NavState, course_rad: float) -> float:
    """The wind across ``course_rad`` [m/s], + = blowing toward its right: from the filtered
    estimate when the nav state carries one, else ground velocity minus airspeed along the heading."""
    if nav.wind_m_s is not None:
        wind_n, wind_e = nav.wind_m_s
    else:
        wind_n = nav.ground_speed_m_s * math.cos(nav.course_rad) - nav.airspeed_m_s * math.cos(nav.heading_rad)
        wind_e = nav.ground_speed_m_s * math.sin(nav.course_rad) - nav.airspeed_m_s * math.sin(nav.heading_rad)
    return -wind_n * math.sin(course_rad) + wind_e * math.cos(course_rad)


def follow_line(nav: NavState, line: Line, gains: CarrotGains) -> Guidance:
    """Carrot chase along the line through ``line.start`` and ``line.end``.

    A zero-length leg is flown as "go to the point"; on the point itself the desired
    course is the present course (zero command).
    """
    psi, speed = _steering(nav, gains)
    p, w = nav.position, line.start
    d_n, d_e = p.north_m - w.north_m, p.east_m - w.east_m
    if line.length_m < _EPS_M:
        to_n, to_e = line.end.north_m - p.north_m, line.end.east_m - p.east_m
        psi_d = math.atan2(to_e, to_n) if math.hypot(to_n, to_e) > _EPS_M else psi
        u, rate = _command(psi_d, psi, speed, 0.0, 0.0, gains)
        return Guidance(yaw_rate_rad_s=rate, lateral_accel_m_s2=u, desired_course_rad=psi_d,
                        vtp=line.end, xtrack_m=0.0, along_track_m=0.0)
    theta = line.bearing_rad
    c, s = math.cos(theta), math.sin(theta)
    along = d_n * c + d_e * s
    e = -d_n * s + d_e * c
    delta = max(gains.lookahead_m, gains.lookahead_time_s * speed)
    reach = along + delta
    vtp = PointNE(north_m=w.north_m + reach * c, east_m=w.east_m + reach * s)
    psi_d = math.atan2(vtp.east_m - p.east_m, vtp.north_m - p.north_m)
    if gains.intercept_limit_rad < math.pi:
        relative = wrap_pi(psi_d - theta)
        limit = gains.intercept_limit_rad
        psi_d = wrap_pi(theta + min(max(relative, -limit), limit))
    u, rate = _command(psi_d, psi, speed, e, 0.0, gains, nav)
    return Guidance(yaw_rate_rad_s=rate, lateral_accel_m_s2=u, desired_course_rad=psi_d,
                    vtp=vtp, xtrack_m=e, along_track_m=along)


def follow_orbit(nav: NavState, orbit: Orbit, gains: CarrotGains, *, inside_exit: bool = False) -> Guidance:
    """Carrot chase around a circle: the VTP leads the aircraft's bearing from the centre
    by the lookahead angle, in the direction of travel.

    On the centre itself the VTP is put on the circle straight ahead (zero command).
    ``inside_exit`` (the adaptive law, with ``orbit_tangent``): inside the circle, a desired
    course more than 90 degrees against the orbit's direction, unless that turn heads into a
    strong crosswind, is replaced by the tangent where the present course leaves the circle
    (carrot_mav.core.orbit_entry).
    """
    psi, speed = _steering(nav, gains)
    d = orbit.direction
    r = orbit.radius_m
    c, p = orbit.centre, nav.position
    d_n, d_e = p.north_m - c.north_m, p.east_m - c.east_m
    dist = math.hypot(d_n, d_e)
    if gains.orbit_tangent:
        return _follow_orbit_tangent(nav, orbit, gains, psi, speed, d_n, d_e, dist, inside_exit)
    phi = math.atan2(d_e, d_n) if dist > _EPS_M else psi
    if dist > _EPS_M:
        target = phi + d * gains.orbit_lookahead_rad
    else:
        target = psi
    vtp = PointNE(north_m=c.north_m + r * math.cos(target), east_m=c.east_m + r * math.sin(target))
    psi_d = math.atan2(vtp.east_m - p.east_m, vtp.north_m - p.north_m)
    e = d * (r - dist)
    ff = 0.0
    if gains.curvature_feedforward:
        # On the circle the chord to the VTP points lambda/2 inside the tangent; with the
        # turn supplied by the feed-forward, steer to the tangent there instead, or the
        # loop settles where the chord is tangent (radius r cos(lambda)).
        psi_d = wrap_pi(psi_d - d * 0.5 * gains.orbit_lookahead_rad)
        ff = d * speed * speed / r
    u, rate = _command(psi_d, psi, speed, e, ff, gains, nav)
    along = r * ((d * phi) % (2.0 * math.pi))
    return Guidance(yaw_rate_rad_s=rate, lateral_accel_m_s2=u, desired_course_rad=psi_d,
                    vtp=vtp, xtrack_m=e, along_track_m=along)


def _follow_orbit_tangent(nav: NavState, orbit: Orbit, gains: CarrotGains, psi: float, speed: float,
                          d_n: float, d_e: float, dist: float, inside_exit: bool = False) -> Guidance:
    """The ``orbit_tangent`` variant of ``follow_orbit`` (see CarrotGains)."""
    d, r, c = orbit.direction, orbit.radius_m, orbit.centre
    phi = math.atan2(d_e, d_n) if dist > _EPS_M else psi - d * 0.5 * math.pi
    tangent = phi + d * 0.5 * math.pi
    delta = max(gains.lookahead_m, gains.lookahead_time_s * speed)
    intercept = min(math.atan2(dist - r, delta) * 1.0, gains.intercept_limit_rad)
    intercept = max(intercept, -gains.intercept_limit_rad)
    psi_d = wrap_pi(tangent + d * intercept)
    if inside_exit and dist < r:
        psi_d = inside_exit_course(nav.position, psi, orbit, psi_d, _crosswind(nav, psi), nav.airspeed_m_s)
    ff = 0.0
    if gains.curvature_feedforward:
        v_tangent = max(speed * math.cos(psi - tangent), 0.0)
        ff = d * speed * v_tangent / max(0.5 * r, dist)
    e = d * (r - dist)
    u, rate = _command(psi_d, psi, speed, e, ff, gains, nav)
    ahead = phi + d * min(delta / r, 0.5 * math.pi)
    vtp = PointNE(north_m=c.north_m + r * math.cos(ahead), east_m=c.east_m + r * math.sin(ahead))
    along = r * ((d * phi) % (2.0 * math.pi))
    return Guidance(yaw_rate_rad_s=rate, lateral_accel_m_s2=u, desired_course_rad=psi_d,
                    vtp=vtp, xtrack_m=e, along_track_m=along)
