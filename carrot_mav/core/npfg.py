"""A simple NPFG-like path follower: the stand-in for PX4's own fixed-wing mission mode.

PX4 flies its missions with NPFG, "nonlinear path following guidance" (T. Stastny and
R. Siegwart, "On Flying Backwards: Preventing Run-away of Small, Low-speed, Fixed-wing
UAVs in Strong Winds", IROS 2019; PX4 ``src/lib/npfg``). This module states the law's
core in its simplest form, enough to score "PX4's AUTO" beside the carrot chaser and L1
on the same model (``carrot-mav compare --laws carrot,l1,npfg``) and to fly the fake
vehicle's ``px4`` personality in AUTO.MISSION:

    e_b   = V_g T zeta                       track-error boundary (T = period, zeta = damping)
    eps   = min(|e| / e_b, 1)                normalised track error
    theta = pi/2 (1 - eps)^2                 look-ahead angle, from the normal toward the tangent
    b     = cos(theta) n_toward + sin(theta) t      desired ground-velocity direction
    v_ref = a b - w_perp, a = sqrt(V_a^2 - |w_perp|^2)   air velocity that flies along b in wind w
    u     = k_p V_a sin(angle from v_air to v_ref) + (1 - eps) kappa V_g^2,  k_p = 4 pi zeta / T

(beyond 90 degrees of error, u is the full k_p V_a toward v_ref), clamped to
g tan(bank limit). Left out: NPFG's bearing feasibility and run-away prevention in winds
near or above the airspeed (the air velocity then simply points against the crosswind),
its adaptive period and its roll-time-constant terms. The wind is the one the NavState
implies: ground velocity minus airspeed along the heading.

``NpfgSwitching`` is its waypoint switching as PX4 fixed-wing does it: a waypoint is
reached inside max(acceptance radius, 0.32 e_b) (NPFG's switch distance) or past the
perpendicular at its end; no turn anticipation, so turns overshoot (PX4 SITL: 18-30 m).

Conventions (DESIGN.md): local north/east metres; course from north, clockwise positive;
cross-track ``e`` positive = right of the track; lateral acceleration + = right. Pure.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from carrot_mav.core.geo import GRAVITY_M_S2, PointNE
from carrot_mav.core.guidance import Guidance, NavState
from carrot_mav.core.legs import Leg
from carrot_mav.core.shapes import Line, Orbit

SWITCH_DISTANCE_FACTOR = 0.32
"""NPFG's switch distance as a fraction of the track-error boundary (PX4 NPFG_SW_DST_MLT)."""
_MIN_SPEED_M_S = 1.0
_EPS_M = 1e-6


@dataclass(frozen=True, kw_only=True, slots=True)
class NpfgParams:
    """NPFG's tuning, with PX4's fixed-wing defaults.

    period_s: NPFG_PERIOD, the lateral loop's period [s], > 0
    damping: NPFG_DAMPING [-], (0, 2]
    bank_limit_rad: FW_R_LIM, the bank limit [rad], (0, 1.4]
    """

    period_s: float = 10.0
    damping: float = 0.7
    bank_limit_rad: float = math.radians(50.0)

    def __post_init__(self) -> None:
        if not self.period_s > 0.0:
            raise ValueError(f"period_s must be > 0, got {self.period_s}")
        if not 0.0 < self.damping <= 2.0:
            raise ValueError(f"damping must be in (0, 2], got {self.damping}")
        if not 0.0 < self.bank_limit_rad <= 1.4:
            raise ValueError(f"bank_limit_rad must be in (0, 1.4], got {self.bank_limit_rad}")

    @property
    def time_constant_s(self) -> float:
        """T zeta [s]: the track-error boundary is this many seconds of ground speed."""
        return self.period_s * self.damping

    @property
    def p_gain_per_s(self) -> float:
        """k_p = 4 pi zeta / T [1/s]."""
        return 4.0 * math.pi * self.damping / self.period_s

    def track_error_bound_m(self, ground_speed_m_s: float) -> float:
        """e_b [m]: V_g T zeta, kept above zero at a standstill (as NPFG)."""
        t = self.time_constant_s
        if ground_speed_m_s > 1.0:
            return ground_speed_m_s * t
        return 0.5 * t * (ground_speed_m_s * ground_speed_m_s + 1.0)


@dataclass(frozen=True, kw_only=True, slots=True)
class PathPoint:
    """The path near the aircraft: closest point, unit tangent (north, east) in the direction
    of travel, curvature [1/m] (+ = turning right), signed track error [m] (+ = right of the
    path) and distance along it [m]."""

    point: PointNE
    tangent: tuple[float, float]
    curvature_per_m: float
    xtrack_m: float
    along_m: float


def line_path(position: PointNE, line: Line) -> PathPoint:
    """The line through ``line.start`` and ``line.end`` near ``position``."""
    theta = line.bearing_rad
    c, s = math.cos(theta), math.sin(theta)
    d_n, d_e = position.north_m - line.start.north_m, position.east_m - line.start.east_m
    along = d_n * c + d_e * s
    point = PointNE(north_m=line.start.north_m + along * c, east_m=line.start.east_m + along * s)
    return PathPoint(point=point, tangent=(c, s), curvature_per_m=0.0, xtrack_m=-d_n * s + d_e * c, along_m=along)


def orbit_path(position: PointNE, orbit: Orbit, heading_rad: float) -> PathPoint:
    """The circle near ``position`` (on the centre: the point the heading points to)."""
    d, r, c = orbit.direction, orbit.radius_m, orbit.centre
    d_n, d_e = position.north_m - c.north_m, position.east_m - c.east_m
    dist = math.hypot(d_n, d_e)
    phi = math.atan2(d_e, d_n) if dist > _EPS_M else heading_rad - d * 0.5 * math.pi
    point = PointNE(north_m=c.north_m + r * math.cos(phi), east_m=c.east_m + r * math.sin(phi))
    tangent = (-d * math.sin(phi), d * math.cos(phi))
    return PathPoint(point=point, tangent=tangent, curvature_per_m=d / r, xtrack_m=d * (r - dist),
                     along_m=r * ((d * phi) % (2.0 * math.pi)))


def _cross(a: tuple[float, float], b: tuple[float, float]) -> float:
    """a x b in the north/east plane: + when b is clockwise (to the right) of a."""
    return a[0] * b[1] - a[1] * b[0]


def guide(nav: NavState, path: PathPoint, params: NpfgParams) -> Guidance:
    """NPFG's lateral acceleration toward and along ``path`` (see the module doc)."""
    v_g = max(nav.ground_speed_m_s, 0.0)
    v_a = max(nav.airspeed_m_s, _MIN_SPEED_M_S)
    air = (v_a * math.cos(nav.heading_rad), v_a * math.sin(nav.heading_rad))
    wind = (v_g * math.cos(nav.course_rad) - air[0], v_g * math.sin(nav.course_rad) - air[1])
    bound = params.track_error_bound_m(v_g)
    eps = min(abs(path.xtrack_m) / bound, 1.0)
    look_ahead = 0.5 * math.pi * (1.0 - eps) ** 2
    t_n, t_e = path.tangent
    side = 1.0 if path.xtrack_m >= 0.0 else -1.0
    toward = (side * t_e, -side * t_n)  # the path normal pointing from the aircraft to the path
    b = (math.cos(look_ahead) * toward[0] + math.sin(look_ahead) * t_n,
         math.cos(look_ahead) * toward[1] + math.sin(look_ahead) * t_e)
    along_b = wind[0] * b[0] + wind[1] * b[1]
    w_perp = (wind[0] - along_b * b[0], wind[1] - along_b * b[1])
    a = math.sqrt(max(v_a * v_a - (w_perp[0] ** 2 + w_perp[1] ** 2), 0.0))
    ref = (a * b[0] - w_perp[0], a * b[1] - w_perp[1])
    ref_norm = math.hypot(*ref)
    ref = (ref[0] / ref_norm * v_a, ref[1] / ref_norm * v_a) if ref_norm > _EPS_M else air
    cross = _cross(air, ref)
    if air[0] * ref[0] + air[1] * ref[1] < 0.0:
        u = params.p_gain_per_s * (v_a if cross >= 0.0 else -v_a)
    else:
        u = params.p_gain_per_s * cross / v_a
    u += (1.0 - eps) * path.curvature_per_m * v_g * v_g
    limit = GRAVITY_M_S2 * math.tan(params.bank_limit_rad)
    u = min(max(u, -limit), limit)
    vtp = PointNE(north_m=path.point.north_m + bound * t_n, east_m=path.point.east_m + bound * t_e)
    return Guidance(yaw_rate_rad_s=u / max(v_g, _MIN_SPEED_M_S), lateral_accel_m_s2=u,
                    desired_course_rad=math.atan2(b[1], b[0]), vtp=vtp, xtrack_m=path.xtrack_m,
                    along_track_m=path.along_m)


def follow_leg(nav: NavState, leg: Leg, params: NpfgParams) -> Guidance:
    """NPFG along the leg's shape; a zero-length line is flown as "go to its point"."""
    if leg.orbit is not None:
        return guide(nav, orbit_path(nav.position, leg.orbit, nav.heading_rad), params)
    assert leg.line is not None
    line = leg.line
    if line.length_m < _EPS_M:
        to_n, to_e = line.end.north_m - nav.position.north_m, line.end.east_m - nav.position.east_m
        if math.hypot(to_n, to_e) < _EPS_M:
            to_n, to_e = math.cos(nav.course_rad), math.sin(nav.course_rad)
        line = Line(start=PointNE(north_m=line.end.north_m - to_n, east_m=line.end.east_m - to_e), end=line.end)
    return guide(nav, line_path(nav.position, line), params)


class NpfgSwitching:
    """PX4 fixed-wing waypoint switching (the sequencer's line rule, see the module doc).

    params: NPFG's tuning (the switch distance scales with its track-error boundary).
    """

    def __init__(self, params: NpfgParams) -> None:
        self.params = params

    def line_done(self, leg: Leg, position: PointNE, ground_speed_m_s: float | None,
                  following: Callable[[], Leg | None], wind_m_s: tuple[float, float] | None) -> bool:
        """See ``carrot_mav.core.switching.LineSwitching.line_done`` (wind and the next leg unused)."""
        del following, wind_m_s
        line = leg.line
        assert line is not None
        to_n, to_e = line.end.north_m - position.north_m, line.end.east_m - position.east_m
        if line.length_m < _EPS_M:
            return True
        theta = line.bearing_rad
        if to_n * math.cos(theta) + to_e * math.sin(theta) <= 0.0:
            return True
        switch = SWITCH_DISTANCE_FACTOR * self.params.track_error_bound_m(ground_speed_m_s or 0.0)
        return math.hypot(to_n, to_e) <= max(leg.acceptance_radius_m, switch)
