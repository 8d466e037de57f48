"""L1 (nonlinear guidance logic) baseline, as ArduPilot's ``AP_L1_Control`` applies it.

S. Park, J. Deyst and J. P. How, "A New Nonlinear Guidance Logic for Trajectory
Tracking", AIAA GNC Conference 2004, AIAA-2004-4900, with ArduPilot's modifications
(libraries/AP_L1_Control, ArduPlane/commands_logic.cpp), restated here in our frame:

    L1 = damping * period * V_ground / pi
    u  = 4 damping^2 V_ground^2 sin(eta) / L1,   |eta| <= pi/2,   + = turn right

Straight legs A -> B: eta = eta1 + eta2 with eta2 the angle of the ground velocity to the
track and eta1 = asin(clamp(e_left / L1, +-sin 45 deg)) (the 45-degree capture angle),
plus a cross-track integrator (gain ``xtrack_i_gain``, active within 5 degrees, clamped at
0.1 rad). Far behind A (more than L1 away and outside a +-135 degree arc about the track)
it flies straight to A; more than 3 s of ground speed past B it flies straight to B.
"Indecision prevention": pointing away from the target with |eta| > 0.9 pi, a change of
sign of eta keeps the previous turn direction.

Loiter: a capture law (L1 toward the centre) outside the circle, and inside or once the
commands cross, a PD law on the radial error with the centripetal term
V_t^2 / max(r / 2, r + e_r) (omega = 2 pi / period, Kx = omega^2, Kv = 2 damping omega).

Waypoint switching (ArduPlane ``verify_nav_wp``): a waypoint is reached inside
``min(WP_RADIUS, L1)`` scaled by turn / 90 degrees below a 90-degree turn (or inside the
item's own acceptance radius when it gives one), or past the finish line through B.

Output as ArduPlane flies it: the lateral acceleration becomes a bank ``atan(u / g)``
within the bank limit, i.e. a heading rate ``u / V_air`` (so ``yaw_rate_rad_s`` here is
``u / V_air``, the turn rate that gives that bank on our model).
Pure: no clock, no I/O; time comes in as an argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import GRAVITY_M_S2, Guidance, Line, NavState, Orbit, wrap_pi
from carrot_mav.core.mission import Cmd
from carrot_mav.core.sequencer import Leg, Sequencer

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
        """Ground velocity (n, e) and speed; a 0.1 m/s vector along the nose when slow or
        moving backwards (ArduPilot's fallback)."""
        speed = nav.ground_speed_m_s
        v_n, v_e = speed * math.cos(nav.course_rad), speed * math.sin(nav.course_rad)
        forwards = abs(wrap_pi(nav.course_rad - nav.heading_rad)) < math.pi / 2
        if speed < 0.1 or not forwards:
            speed = 0.1
            v_n, v_e = speed * math.cos(nav.heading_rad), speed * math.sin(nav.heading_rad)
        return v_n, v_e, speed

    def _prevent_indecision(self, nu: float, nav: NavState, target: PointNE) -> float:
        bearing = math.atan2(target.east_m - nav.position.east_m, target.north_m - nav.position.north_m)
        if (abs(nu) > _INDECISION_NU and abs(self.last_nu) > _INDECISION_NU
                and abs(wrap_pi(bearing - nav.heading_rad)) > _INDECISION_BEARING_RAD and nu * self.last_nu < 0.0):
            return self.last_nu
        return nu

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
        dt = 1e6 if self._last_waypoint_s is None else time_s - self._last_waypoint_s
        if dt > 1.0:
            self.xtrack_i = 0.0
        dt = min(max(dt, 0.0), 0.1)
        self._last_waypoint_s = time_s
        k_l1 = 4.0 * p.damping * p.damping
        v_n, v_e, speed = self._velocity(nav)
        l1 = p.l1_distance_m(speed)
        pos, a, b = nav.position, line.start, line.end
        ab_n, ab_e = b.north_m - a.north_m, b.east_m - a.east_m
        ab_len = math.hypot(ab_n, ab_e)
        if ab_len < 1e-6:
            ab_n, ab_e = b.north_m - pos.north_m, b.east_m - pos.east_m
            if math.hypot(ab_n, ab_e) < 1e-6:
                ab_n, ab_e = math.cos(nav.heading_rad), math.sin(nav.heading_rad)
        norm = math.hypot(ab_n, ab_e)
        ab_n, ab_e = ab_n / norm, ab_e / norm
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
        nu = self._prevent_indecision(nu, nav, b)
        self.last_nu = nu
        nu = min(max(nu, -math.pi / 2), math.pi / 2)
        accel = k_l1 * speed * speed / l1 * math.sin(nu)
        self.on_circle = False
        return self._output(nav, accel, bearing, l1, -cross_left, along)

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
        p = self.params
        radius, direction = orbit.radius_m, orbit.direction
        omega = 2.0 * math.pi / p.period_s
        k_x, k_v = omega * omega, 2.0 * p.damping * omega
        k_l1 = 4.0 * p.damping * p.damping
        speed = max(nav.ground_speed_m_s, 1.0)
        v_n, v_e = nav.ground_speed_m_s * math.cos(nav.course_rad), nav.ground_speed_m_s * math.sin(nav.course_rad)
        l1 = p.l1_distance_m(speed)
        c, pos = orbit.centre, nav.position
        ax_n, ax_e = pos.north_m - c.north_m, pos.east_m - c.east_m
        dist = math.hypot(ax_n, ax_e)
        if dist > 0.1:
            u_n, u_e = ax_n / dist, ax_e / dist
        elif math.hypot(v_n, v_e) >= 0.1:
            u_n, u_e = v_n / math.hypot(v_n, v_e), v_e / math.hypot(v_n, v_e)
        else:
            u_n, u_e = math.cos(nav.heading_rad), math.sin(nav.heading_rad)
        xtrack_vel_cap = _cross(u_n, u_e, v_n, v_e)
        ltrack_vel_cap = -(v_n * u_n + v_e * u_e)
        nu = self._prevent_indecision(math.atan2(xtrack_vel_cap, ltrack_vel_cap), nav, c)
        self.last_nu = nu
        nu = min(max(nu, -math.pi / 2), math.pi / 2)
        accel_capture = k_l1 * speed * speed / l1 * math.sin(nu)
        radial_err = dist - radius
        pd = radial_err * k_x - ltrack_vel_cap * k_v
        tangent_vel = xtrack_vel_cap * direction
        if ltrack_vel_cap < 0.0 and tangent_vel < 0.0:
            pd = max(pd, 0.0)
        centripetal = tangent_vel * tangent_vel / max(0.5 * radius, radius + radial_err)
        accel_circle = direction * (pd + centripetal)
        if radial_err > 0.0 and direction * accel_capture < direction * accel_circle:
            accel = accel_capture
        else:
            accel = accel_circle
            self.on_circle = True
        bearing = math.atan2(-u_e, -u_n)
        phi = math.atan2(ax_e, ax_n)
        along = radius * ((direction * phi) % (2.0 * math.pi))
        return self._output(nav, accel, bearing, l1, direction * (radius - dist), along)


def leg_xtrack_m(position: PointNE, leg: Leg) -> float:
    """Signed cross-track error to a leg, as the carrot law reports it (+ = right)."""
    if leg.line is not None:
        line = leg.line
        if line.length_m < 1e-6:
            return 0.0
        theta = line.bearing_rad
        d_n, d_e = position.north_m - line.start.north_m, position.east_m - line.start.east_m
        return -d_n * math.sin(theta) + d_e * math.cos(theta)
    assert leg.orbit is not None
    o = leg.orbit
    dist = math.hypot(position.north_m - o.centre.north_m, position.east_m - o.centre.east_m)
    return o.direction * (o.radius_m - dist)


def is_orbit_capture(leg: Leg, following: Leg | None) -> bool:
    """A line that leads into an orbit of the same item (loiter entry, RTL's line home):
    ArduPlane flies that whole item with its loiter law."""
    return (leg.line is not None and following is not None and following.orbit is not None
            and following.item_seq == leg.item_seq and following.reaches_item)


class L1Pilot:
    """The controller applied to our legs the way ArduPlane applies it to mission items."""

    def __init__(self, params: L1Params) -> None:
        self.controller = L1Controller(params)

    def guide(self, nav: NavState, leg: Leg, following: Leg | None, time_s: float) -> Guidance:
        if leg.orbit is not None:
            return self.controller.follow_orbit(nav, leg.orbit, time_s)
        assert leg.line is not None
        if is_orbit_capture(leg, following):
            assert following is not None and following.orbit is not None
            g = self.controller.follow_orbit(nav, following.orbit, time_s)
        else:
            g = self.controller.follow_line(nav, leg.line, time_s)
        return Guidance(yaw_rate_rad_s=g.yaw_rate_rad_s, lateral_accel_m_s2=g.lateral_accel_m_s2,
                        desired_course_rad=g.desired_course_rad, vtp=g.vtp,
                        xtrack_m=leg_xtrack_m(nav.position, leg), along_track_m=g.along_track_m)


class L1Sequencer(Sequencer):
    """The sequencer with ArduPlane's waypoint switching for line legs (see module doc);
    a line into an orbit of the same item ends on reaching the circle (or its finish line)."""

    def __init__(self, *args, l1: L1Params, **kwargs) -> None:
        self.l1 = l1
        super().__init__(*args, **kwargs)

    def _line_done(self, leg: Leg, position: PointNE, ground_speed_m_s: float | None) -> bool:
        line = leg.line
        assert line is not None
        to_n, to_e = line.end.north_m - position.north_m, line.end.east_m - position.east_m
        if line.length_m < 1e-6:
            return True
        theta = line.bearing_rad
        if to_n * math.cos(theta) + to_e * math.sin(theta) <= 0.0:
            return True  # past the finish line through B
        following = self.peek_next()
        if is_orbit_capture(leg, following):
            assert following is not None and following.orbit is not None
            centre = following.orbit.centre
            return math.hypot(position.north_m - centre.north_m,
                              position.east_m - centre.east_m) <= following.orbit.radius_m
        return math.hypot(to_n, to_e) <= self._acceptance_m(leg, following, ground_speed_m_s or 0.0)

    def _acceptance_m(self, leg: Leg, following: Leg | None, ground_speed_m_s: float) -> float:
        items = self.builder.mission.items
        item = items[leg.item_seq] if 0 <= leg.item_seq < len(items) else None
        if item is not None and item.command == Cmd.NAV_WAYPOINT and item.param2 > 0.0:
            return item.param2
        return self.l1.turn_distance_m(ground_speed_m_s, _turn_rad(leg, following))


def _turn_rad(leg: Leg, following: Leg | None) -> float | None:
    """Course change at the end of a line leg: to the next leg's line, or toward the next
    orbit's centre; None (ArduPlane's default, 90 degrees) when there is none."""
    assert leg.line is not None
    if following is None:
        return None
    if following.line is not None and following.line.length_m > 1e-6:
        return wrap_pi(following.line.bearing_rad - leg.line.bearing_rad)
    target = following.end_point
    end = leg.line.end
    if math.hypot(target.north_m - end.north_m, target.east_m - end.east_m) < 1e-6:
        return None
    return wrap_pi(math.atan2(target.east_m - end.east_m, target.north_m - end.north_m) - leg.line.bearing_rad)
