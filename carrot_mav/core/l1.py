"""L1 (nonlinear guidance logic) baseline, as ArduPilot's ``AP_L1_Control`` applies it.

S. Park, J. Deyst and J. P. How, "A New Nonlinear Guidance Logic for Trajectory
Tracking", AIAA GNC Conference 2004, AIAA-2004-4900, with ArduPilot's modifications
(libraries/AP_L1_Control), restated here in our frame:

    L1 = damping * period * V_ground / pi
    u  = 4 damping^2 V_ground^2 sin(eta) / L1,   |eta| <= pi/2,   + = turn right

Straight legs A -> B: eta = eta1 + eta2 with eta2 the angle of the ground velocity to the
track and eta1 = asin(clamp(e_left / L1, +-sin 45 deg)) (the 45-degree capture angle),
plus a cross-track integrator (gain ``xtrack_i_gain``, active within 5 degrees, clamped at
0.1 rad). Far behind A (more than L1 away and outside a +-135 degree arc about the track)
it flies straight to A; more than 3 s of ground speed past B it flies straight to B.
"Indecision prevention": pointing away from the target with |eta| > 0.9 pi, a change of
sign of eta keeps the previous turn direction.

Loiter (``loiter_accel``, the one loiter law: the controller's orbits and the fake
vehicle's own loiters): a capture law (L1 toward the centre) outside the circle, and
inside or once the commands cross, a PD law on the radial error with the centripetal term
V_t^2 / max(r / 2, r + e_r) (omega = 2 pi / period, Kx = omega^2, Kv = 2 damping omega).

This module owns the parameters (``L1Params``), the law with its memory
(``L1Controller``) and the stateless loiter law; flying our legs with it, and ArduPlane's
waypoint switching, are carrot_mav.core.l1_pilot. Frame (DESIGN.md): local north/east
metres; ``a x b = a_n b_e - a_e b_n`` (ArduPilot's ``a % b``) is positive when ``b``
points clockwise of ``a``. Pure: no clock, no I/O; time comes in as an argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2, PointNE
from carrot_mav.core.guidance import Guidance, NavState
from carrot_mav.core.shapes import Line, Orbit

_SIN_45 = 0.7071
_INDECISION_NU = 0.9 * math.pi
_INDECISION_BEARING_RAD = math.radians(120.0)


@dataclass(frozen=True, kw_only=True, slots=True)
class L1Params:
    """The L1 controller's parameters (no defaults here: the config gives them; ArduPlane's own
    defaults in brackets).

    period_s: NAVL1_PERIOD [s], > 0 (ArduPlane 17)
    damping: NAVL1_DAMPING [-], (0, 2] (0.75)
    xtrack_i_gain: NAVL1_XTRACK_I [1/s], >= 0 (0.02)
    wp_radius_m: WP_RADIUS, the largest turn distance [m], > 0 (90)
    bank_limit_rad: roll limit (LIM_ROLL_CD) [rad], (0, 1.4]
    """

    period_s: float
    damping: float
    xtrack_i_gain: float
    wp_radius_m: float
    bank_limit_rad: float

    def __post_init__(self) -> None:
        checks = ((self.period_s > 0.0, "period_s must be > 0", self.period_s),
                  (0.0 < self.damping <= 2.0, "damping must be in (0, 2]", self.damping),
                  (self.xtrack_i_gain >= 0.0, "xtrack_i_gain must be >= 0", self.xtrack_i_gain),
                  (self.wp_radius_m > 0.0, "wp_radius_m must be > 0", self.wp_radius_m),
                  (0.0 < self.bank_limit_rad <= 1.4, "bank_limit_rad must be in (0, 1.4]", self.bank_limit_rad))
        for ok, message, value in checks:
            if not ok or math.isnan(value):
                raise ValueError(f"{message}, got {value}")

    def l1_distance_m(self, ground_speed_m_s: float) -> float:
        """L1 = damping * period * V_ground / pi [m] at this ground speed [m/s]."""
        return self.damping * self.period_s * ground_speed_m_s / math.pi

    def turn_distance_m(self, ground_speed_m_s: float, turn_rad: float | None) -> float:
        """min(WP_RADIUS, L1), reduced linearly for turns under 90 degrees (None = 90)."""
        distance_90 = min(self.wp_radius_m, self.l1_distance_m(max(ground_speed_m_s, 0.1)))
        if turn_rad is None or abs(turn_rad) >= math.pi / 2:
            return distance_90
        return distance_90 * abs(turn_rad) / (math.pi / 2)


def _cross(a_n: float, a_e: float, b_n: float, b_e: float) -> float:
    """ArduPilot's Vector2f ``a % b`` in north/east components."""
    return a_n * b_e - a_e * b_n


class L1Controller:
    """The L1 law with its memory (integrator, last eta, loiter-captured flag)."""

    def __init__(self, params: L1Params) -> None:
        self.params = params
        self.xtrack_i = 0.0
        self.last_nu = 0.0
        self.on_circle = False
        self._last_waypoint_s: float | None = None

    def _velocity(self, nav: NavState) -> tuple[float, float, float]:
        """Ground velocity (n, e) and speed; a 0.1 m/s vector along the nose below 0.1 m/s
        of ground speed (ArduPilot's fallback; a course far from the heading, as in a
        headwind stronger than the airspeed, keeps the real ground velocity)."""
        speed = nav.ground_speed_m_s
        v_n, v_e = speed * math.cos(nav.course_rad), speed * math.sin(nav.course_rad)
        if speed < 0.1:
            speed = 0.1
            v_n, v_e = speed * math.cos(nav.heading_rad), speed * math.sin(nav.heading_rad)
        return v_n, v_e, speed

    def _output(self, nav: NavState, accel: float, bearing: float, l1_m: float, xtrack: float,
                along: float) -> Guidance:
        limit = GRAVITY_M_S2 * math.tan(self.params.bank_limit_rad)
        accel = min(max(accel, -limit), limit)
        airspeed = max(nav.airspeed_m_s, 1.0)
        p = nav.position
        vtp = PointNE(north_m=p.north_m + l1_m * math.cos(bearing), east_m=p.east_m + l1_m * math.sin(bearing))
        return Guidance(yaw_rate_rad_s=accel / airspeed, lateral_accel_m_s2=accel, desired_course_rad=wrap_pi(bearing),
                        vtp=vtp, xtrack_m=xtrack, along_track_m=along)

    def follow_line(self, nav: NavState, line: Line, time_s: float) -> Guidance:
        """``update_waypoint(A = line.start, B = line.end)``."""
        p = self.params
        dt = self._waypoint_dt(time_s)
        k_l1 = 4.0 * p.damping * p.damping
        v_n, v_e, speed = self._velocity(nav)
        l1 = p.l1_distance_m(speed)
        pos, a, b = nav.position, line.start, line.end
        ab_n, ab_e, ab_len = _track_unit(line, pos, nav.heading_rad)
        ax_n, ax_e = pos.north_m - a.north_m, pos.east_m - a.east_m
        cross_left = _cross(ax_n, ax_e, ab_n, ab_e)
        dist_a = math.hypot(ax_n, ax_e)
        along = ax_n * ab_n + ax_e * ab_e
        if dist_a > l1 and along / max(dist_a, 1.0) < -_SIN_45:
            nu, bearing = self._to_point(v_n, v_e, ax_n, ax_e)
        elif along > ab_len + speed * 3.0:
            nu, bearing = self._to_point(v_n, v_e, pos.north_m - b.north_m, pos.east_m - b.east_m)
        else:
            nu2 = math.atan2(_cross(v_n, v_e, ab_n, ab_e), v_n * ab_n + v_e * ab_e)
            nu1 = math.asin(min(max(cross_left / max(l1, 0.1), -_SIN_45), _SIN_45))
            if p.xtrack_i_gain <= 0.0:
                self.xtrack_i = 0.0
            elif abs(nu1) < math.radians(5.0):
                self.xtrack_i = min(max(self.xtrack_i + nu1 * p.xtrack_i_gain * dt, -0.1), 0.1)
            nu1 += self.xtrack_i
            nu = nu1 + nu2
            bearing = math.atan2(ab_e, ab_n) + nu1
        nu = _prevent_indecision(nu, self.last_nu, nav.position, nav.heading_rad, b)
        self.last_nu = nu
        nu = min(max(nu, -math.pi / 2), math.pi / 2)
        accel = k_l1 * speed * speed / l1 * math.sin(nu)
        self.on_circle = False
        return self._output(nav, accel, bearing, l1, -cross_left, along)

    def _waypoint_dt(self, time_s: float) -> float:
        """The integrator's time step [s] since the last straight-leg call, within [0, 0.1]; after
        a gap of more than 1 s (or on the first call) the integrator starts again from 0."""
        dt = 1e6 if self._last_waypoint_s is None else time_s - self._last_waypoint_s
        if dt > 1.0:
            self.xtrack_i = 0.0
        dt = min(max(dt, 0.0), 0.1)
        self._last_waypoint_s = time_s
        return dt

    @staticmethod
    def _to_point(v_n: float, v_e: float, away_n: float, away_e: float) -> tuple[float, float]:
        """eta and bearing to fly straight to a point; ``away`` = point -> aircraft."""
        dist = math.hypot(away_n, away_e)
        if dist < 1e-9:
            return 0.0, math.atan2(v_e, v_n)
        u_n, u_e = -away_n / dist, -away_e / dist
        return math.atan2(_cross(v_n, v_e, u_n, u_e), v_n * u_n + v_e * u_e), math.atan2(u_e, u_n)

    def follow_orbit(self, nav: NavState, orbit: Orbit, time_s: float) -> Guidance:
        """``update_loiter(centre, radius, direction)`` (no altitude radius scaling)."""
        del time_s  # the loiter law has no memory of time
        speed = nav.ground_speed_m_s
        loiter = loiter_accel(position=nav.position, velocity_ne_m_s=(speed * math.cos(nav.course_rad),
                                                                      speed * math.sin(nav.course_rad)),
                              ground_speed_m_s=speed, heading_rad=nav.heading_rad, orbit=orbit,
                              params=self.params, last_eta_rad=self.last_nu)
        self.last_nu = loiter.eta_rad
        if loiter.on_circle:
            self.on_circle = True
        c, pos, direction = orbit.centre, nav.position, orbit.direction
        phi = math.atan2(pos.east_m - c.east_m, pos.north_m - c.north_m)
        along = orbit.radius_m * ((direction * phi) % (2.0 * math.pi))
        return self._output(nav, loiter.lateral_accel_m_s2, loiter.bearing_rad, loiter.l1_m,
                            direction * (orbit.radius_m - loiter.distance_m), along)


def _track_unit(line: Line, position: PointNE, heading_rad: float) -> tuple[float, float, float]:
    """The unit vector (north, east) along A -> B and |AB| [m]; a zero-length leg points from the
    aircraft to B, or along the nose when the aircraft is on B."""
    a, b = line.start, line.end
    ab_n, ab_e = b.north_m - a.north_m, b.east_m - a.east_m
    ab_len = math.hypot(ab_n, ab_e)
    if ab_len < 1e-6:
        ab_n, ab_e = b.north_m - position.north_m, b.east_m - position.east_m
        if math.hypot(ab_n, ab_e) < 1e-6:
            ab_n, ab_e = math.cos(heading_rad), math.sin(heading_rad)
    norm = math.hypot(ab_n, ab_e)
    return ab_n / norm, ab_e / norm, ab_len


def _radial_unit(away_n: float, away_e: float, dist: float, v_n: float, v_e: float,
                 heading_rad: float) -> tuple[float, float]:
    """The unit vector (north, east) from the centre to the aircraft; on the centre (within
    0.1 m), along the ground velocity, or along the nose when that is under 0.1 m/s."""
    if dist > 0.1:
        return away_n / dist, away_e / dist
    if math.hypot(v_n, v_e) >= 0.1:
        return v_n / math.hypot(v_n, v_e), v_e / math.hypot(v_n, v_e)
    return math.cos(heading_rad), math.sin(heading_rad)


def _prevent_indecision(nu: float, last_nu: float, position: PointNE, heading_rad: float, target: PointNE) -> float:
    """ArduPilot's indecision prevention: pointing away from ``target`` with |eta| beyond
    0.9 pi, a change of sign of eta keeps the last one."""
    bearing = math.atan2(target.east_m - position.east_m, target.north_m - position.north_m)
    if (abs(nu) > _INDECISION_NU and abs(last_nu) > _INDECISION_NU
            and abs(wrap_pi(bearing - heading_rad)) > _INDECISION_BEARING_RAD and nu * last_nu < 0.0):
        return last_nu
    return nu


@dataclass(frozen=True, kw_only=True, slots=True)
class LoiterCommand:
    """The loiter law's output.

    lateral_accel_m_s2: u [m/s^2], + = right (not yet limited to the bank limit)
    eta_rad: the capture law's eta after indecision prevention, before the +-pi/2 clamp
        [rad] (the next call's ``last_eta_rad``)
    on_circle: the circle law (not the capture law) gave ``u``
    bearing_rad: bearing from the aircraft to the centre [rad]
    distance_m: distance from the centre [m]
    l1_m: the L1 distance at this ground speed [m]
    """

    lateral_accel_m_s2: float
    eta_rad: float
    on_circle: bool
    bearing_rad: float
    distance_m: float
    l1_m: float


def loiter_accel(*, position: PointNE, velocity_ne_m_s: tuple[float, float], ground_speed_m_s: float,
                 heading_rad: float, orbit: Orbit, params: L1Params, last_eta_rad: float = 0.0) -> LoiterCommand:
    """ArduPilot's ``update_loiter`` (see the module doc): capture, then hold ``orbit``.

    position: local north/east [m]; velocity_ne_m_s: ground velocity (north, east) [m/s];
    ground_speed_m_s: its magnitude as the caller measures it [m/s] (rates use at least
    1 m/s); heading_rad: nose direction [rad], the outward direction on the centre itself
    when the aircraft is (nearly) stopped; last_eta_rad: the previous call's ``eta_rad``
    for indecision prevention (0 = no memory: never applied).
    """
    omega = 2.0 * math.pi / params.period_s
    k_x, k_v = omega * omega, 2.0 * params.damping * omega
    k_l1 = 4.0 * params.damping * params.damping
    speed = max(ground_speed_m_s, 1.0)
    v_n, v_e = velocity_ne_m_s
    l1 = params.l1_distance_m(speed)
    c, radius, direction = orbit.centre, orbit.radius_m, orbit.direction
    ax_n, ax_e = position.north_m - c.north_m, position.east_m - c.east_m
    dist = math.hypot(ax_n, ax_e)
    u_n, u_e = _radial_unit(ax_n, ax_e, dist, v_n, v_e, heading_rad)
    xtrack_vel_cap = _cross(u_n, u_e, v_n, v_e)  # + = moving clockwise about the centre
    ltrack_vel_cap = -(v_n * u_n + v_e * u_e)  # + = moving toward the centre
    nu = _prevent_indecision(math.atan2(xtrack_vel_cap, ltrack_vel_cap), last_eta_rad, position, heading_rad, c)
    eta = nu
    nu = min(max(nu, -math.pi / 2), math.pi / 2)
    accel_capture = k_l1 * speed * speed / l1 * math.sin(nu)
    radial_err = dist - radius
    pd = radial_err * k_x - ltrack_vel_cap * k_v
    tangent_vel = xtrack_vel_cap * direction
    if ltrack_vel_cap < 0.0 and tangent_vel < 0.0:  # flying out and the wrong way round
        pd = max(pd, 0.0)
    centripetal = tangent_vel * tangent_vel / max(0.5 * radius, radius + radial_err)
    accel_circle = direction * (pd + centripetal)
    on_circle = not (radial_err > 0.0 and direction * accel_capture < direction * accel_circle)
    return LoiterCommand(lateral_accel_m_s2=accel_circle if on_circle else accel_capture, eta_rad=eta,
                         on_circle=on_circle, bearing_rad=math.atan2(-u_e, -u_n), distance_m=dist, l1_m=l1)
