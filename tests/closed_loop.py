"""A minimal closed loop (law + point-mass model) for tests of the law alone."""

from __future__ import annotations

import math

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import CarrotGains, NavState, follow_line, follow_orbit
from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.core.shapes import Line, Orbit


def fly(shape: Line | Orbit, gains: CarrotGains, state: AircraftState, *, seconds: float,
        dt_s: float = 0.05, wind: Wind = Wind(), params: ModelParams | None = None):
    """Fly the law on one shape; returns (times, xtrack errors, final state)."""
    params = params or ModelParams(bank_limit_rad=gains.bank_limit_rad)
    law = follow_line if isinstance(shape, Line) else follow_orbit
    times, errors = [], []
    for k in range(int(round(seconds / dt_s)) + 1):
        vn, ve = state.ground_velocity(wind)
        nav = NavState(position=PointNE(north_m=state.north_m, east_m=state.east_m),
                       course_rad=math.atan2(ve, vn), ground_speed_m_s=math.hypot(vn, ve),
                       heading_rad=state.heading_rad, airspeed_m_s=state.airspeed_m_s)
        g = law(nav, shape, gains)
        times.append(k * dt_s)
        errors.append(g.xtrack_m)
        state = step(state, Command(turn_rate_rad_s=g.yaw_rate_rad_s), params, wind, dt_s)
    return times, errors, state


def settle_time(times, errors, tolerance_m: float) -> float | None:
    """First time after which |e| stays below the tolerance, or None."""
    last_bad = None
    for t, e in zip(times, errors):
        if abs(e) >= tolerance_m:
            last_bad = t
    if last_bad is None:
        return 0.0
    return None if last_bad >= times[-1] else last_bad
