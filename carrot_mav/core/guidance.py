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
This module owns the law (``follow_line``, ``follow_orbit``); its gains (``CarrotGains``),
input (``NavState``) and output (``Guidance``) are carrot_mav.core.guidance_values (imported
from here as before), the shapes it flies carrot_mav.core.shapes. Every function is pure: no
clock, no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance_values import CarrotGains, Guidance, NavState
from carrot_mav.core.orbit_entry import inside_exit_course
from carrot_mav.core.shapes import Line, Orbit
from carrot_mav.core.wind_estimate import crab_angle

__all__ = ["REVERSAL_ERROR_RAD", "REVERSAL_MIN_CROSSWIND_M_S", "UPWIND_ERROR_RAD", "CarrotGains", "Guidance",
           "NavState", "follow_line", "follow_orbit"]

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
SLOW_CRAB_MAX = 0.95
"""``slow_wind_heading``: the crosswind / airspeed ratio it corrects for is held within this."""
CRAWL_LOOKAHEAD_M = 5.0
"""``slow_wind_heading`` at a crawl: the lookahead is max(this, lookahead_time_s x ground speed) [m]
(``lookahead_m``, 20 m by default, is 25 s ahead at 0.8 m/s: the line was regained at half a metre a second)."""
CRAWL_INTERCEPT_RAD = 0.5 * math.pi
"""``slow_wind_heading`` at a crawl: the intercept may open to this [rad] (crabbing across the wind
gains the line several times faster than the 60-degree cap's course does)."""


def _steering(nav: NavState, gains: CarrotGains) -> tuple[float, float]:
    """(psi, V): course and ground speed, or heading and airspeed when nearly stopped."""
    if nav.ground_speed_m_s >= gains.min_ground_speed_m_s:
        return nav.course_rad, nav.ground_speed_m_s
    return nav.heading_rad, max(nav.airspeed_m_s, nav.ground_speed_m_s, 0.0)


def _command(psi_d: float, psi: float, speed: float, e: float, ff: float, gains: CarrotGains,
             nav: NavState | None = None) -> tuple[float, float]:
    """u = K1 wrap(psi_d - psi) V - K2 e (+ feed-forward), clamped; and the rate u / V
    (or, with ``wind_rate_correction`` while steering the course, u / (V_air cos crab))."""
    error = wrap_pi(_slow_wind_heading(psi_d, nav, gains) - psi)
    if gains.reversal_upwind and nav is not None and abs(error) > UPWIND_ERROR_RAD:
        error = _upwind_turn(error, psi_d, nav)
    u = gains.k1 * error * speed - gains.k2 * e + ff
    limit = gains.accel_limit_m_s2
    u = min(max(u, -limit), limit)
    if gains.wind_rate_correction and nav is not None and nav.ground_speed_m_s >= gains.min_ground_speed_m_s:
        crab_cos = max(math.cos(nav.course_rad - nav.heading_rad), _MIN_CRAB_COS)
        return u, u / (max(nav.airspeed_m_s, _MIN_SPEED_M_S) * crab_cos)
    return u, u / max(speed, _MIN_SPEED_M_S)


def _crawling(nav: NavState, gains: CarrotGains) -> bool:
    """The heading is steered (below min_ground_speed_m_s) with ``slow_wind_heading`` and a wind estimate."""
    return (gains.slow_wind_heading and nav.wind_m_s is not None
            and nav.ground_speed_m_s < gains.min_ground_speed_m_s)


def _approach(nav: NavState, gains: CarrotGains, speed: float) -> tuple[float, float]:
    """(lookahead [m], intercept limit [rad]): the gains', or at a crawl (``_crawling``) the crawl's."""
    delta = max(gains.lookahead_m, gains.lookahead_time_s * speed)
    if not _crawling(nav, gains):
        return delta, gains.intercept_limit_rad
    return (max(CRAWL_LOOKAHEAD_M, gains.lookahead_time_s * nav.ground_speed_m_s),
            max(gains.intercept_limit_rad, CRAWL_INTERCEPT_RAD))


def _slow_wind_heading(psi_d: float, nav: NavState | None, gains: CarrotGains) -> float:
    """The direction to steer for the desired course ``psi_d`` [rad]: ``psi_d`` itself, or while
    the heading is steered (below min_ground_speed_m_s) with ``slow_wind_heading`` and a wind
    estimate, the heading whose air velocity plus the wind points along it:
    psi_d - asin(crosswind / V_air) (carrot_mav.core.wind_estimate.crab_angle), the ratio held
    within +-SLOW_CRAB_MAX."""
    if nav is None or not _crawling(nav, gains):
        return psi_d
    airspeed = max(nav.airspeed_m_s, _MIN_SPEED_M_S)
    limit = SLOW_CRAB_MAX * airspeed
    crab = crab_angle(min(max(_crosswind(nav, psi_d), -limit), limit), airspeed)
    return psi_d if crab is None else psi_d - crab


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
    delta, limit = _approach(nav, gains, speed)
    reach = along + delta
    vtp = PointNE(north_m=w.north_m + reach * c, east_m=w.east_m + reach * s)
    psi_d = math.atan2(vtp.east_m - p.east_m, vtp.north_m - p.north_m)
    if limit < math.pi:
        relative = wrap_pi(psi_d - theta)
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


def _along_tangent_m_s(nav: NavState, gains: CarrotGains, psi: float, speed: float, tangent: float) -> float:
    """The speed along the orbit's tangent [m/s] the feed-forward turns with: ``speed`` along ``psi``, or at
    a crawl the ground velocity the wind triangle gives (air velocity along the heading plus the wind
    estimate; the airspeed along the heading overstated the turn tenfold, and the loop swung inside)."""
    if not _crawling(nav, gains):
        return speed * math.cos(psi - tangent)
    assert nav.wind_m_s is not None
    g_n = nav.airspeed_m_s * math.cos(psi) + nav.wind_m_s[0]
    g_e = nav.airspeed_m_s * math.sin(psi) + nav.wind_m_s[1]
    return g_n * math.cos(tangent) + g_e * math.sin(tangent)


def _follow_orbit_tangent(nav: NavState, orbit: Orbit, gains: CarrotGains, psi: float, speed: float,
                          d_n: float, d_e: float, dist: float, inside_exit: bool = False) -> Guidance:
    """The ``orbit_tangent`` variant of ``follow_orbit`` (see CarrotGains)."""
    d, r, c = orbit.direction, orbit.radius_m, orbit.centre
    phi = math.atan2(d_e, d_n) if dist > _EPS_M else psi - d * 0.5 * math.pi
    tangent = phi + d * 0.5 * math.pi
    delta, limit = _approach(nav, gains, speed)
    intercept = max(min(math.atan2(dist - r, delta) * 1.0, limit), -limit)
    psi_d = wrap_pi(tangent + d * intercept)
    if inside_exit and dist < r:
        psi_d = inside_exit_course(nav.position, psi, orbit, psi_d, _crosswind(nav, psi), nav.airspeed_m_s)
    ff = 0.0
    if gains.curvature_feedforward:
        v_tangent = max(_along_tangent_m_s(nav, gains, psi, speed, tangent), 0.0)
        ff = d * speed * v_tangent / max(0.5 * r, dist)
    e = d * (r - dist)
    u, rate = _command(psi_d, psi, speed, e, ff, gains, nav)
    ahead = phi + d * min(delta / r, 0.5 * math.pi)
    vtp = PointNE(north_m=c.north_m + r * math.cos(ahead), east_m=c.east_m + r * math.sin(ahead))
    along = r * ((d * phi) % (2.0 * math.pi))
    return Guidance(yaw_rate_rad_s=rate, lateral_accel_m_s2=u, desired_course_rad=psi_d,
                    vtp=vtp, xtrack_m=e, along_track_m=along)
