"""Vectorised closed loop: one mission, many lanes (gain sets x wind cases) at once.

Each lane is the scalar simulator (carrot_mav.lab.simulate, law ``carrot``) with its own
guidance gains, anticipation switches and wind: the same sequencer rules, the same
carrot law (every option of ``CarrotGains``), the same point-mass model
(carrot_mav.core.model.step) and the same summary metrics, as numpy arrays of shape (lanes,).
tests/test_sweep.py checks that the trajectories agree with the scalar loop within 1e-6 m.
Lanes that finish (settled on the final orbit) are frozen while the rest fly on.

This module owns the loop (``run_lanes``) and the path metrics; the lanes and their state are
in carrot_mav.lab.sweep_lanes, the sequencer in carrot_mav.lab.sweep_sequencing, the law and
the model in carrot_mav.lab.sweep_step.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from carrot_mav.core.errors import ConfigError
from carrot_mav.core.metrics import CAPTURE_M, planned_shapes
from carrot_mav.core.mission import Mission
from carrot_mav.core.shapes import Line
from carrot_mav.core.strong_wind import ENTER_RATIO as HOLD_RATIO
from carrot_mav.files.config import Config
from carrot_mav.lab.simulate import lab_mission, model_params, start_aircraft_state, start_plan
from carrot_mav.lab.sweep_lanes import Lane, LaneState, LegTable, gain_arrays, lanes_from
from carrot_mav.lab.sweep_sequencing import sequence_lanes
from carrot_mav.lab.sweep_step import guide_lanes, step_lanes

__all__ = ["Lane", "SweepResult", "lanes_from", "metrics_block", "run_lanes"]


@dataclass(frozen=True, kw_only=True)
class SweepResult:
    """Per-lane summary arrays (DESIGN.md keys) and, if recorded, the trajectories
    (steps x lanes, NaN once a lane has stopped)."""

    metrics: dict[str, np.ndarray]
    lanes: list[Lane]
    steps: int
    lane_steps: int
    north_m: np.ndarray | None = None
    east_m: np.ndarray | None = None


def run_lanes(mission: Mission, config: Config, lanes: Sequence[Lane], *, record: bool = False,
              block_steps: int = 200, progress: Callable[[float], None] | None = None) -> SweepResult:
    """Fly every lane; ``config`` gives the model, the time step and the sequencer radii."""
    mission = lab_mission(mission, config)
    _, _, plan = start_plan(mission, config)
    settings = config.sequencer_settings
    if not plan.finite:
        raise ValueError("the mission repeats forever: set sequencer.max_jump_repeats")
    legs = list(plan.legs)
    table = LegTable(legs, settings)
    s0 = start_aircraft_state(mission, legs, config)
    _refuse_strong_wind(lanes, legs, s0.airspeed_m_s, config.model.cruise_airspeed_m_s)
    dt = config.simulation.dt_s
    limit_s = mission.duration_s or config.simulation.max_time_s
    settle_s = config.simulation.settle_time_s
    steps = math.ceil(limit_s / dt - 1e-9)
    n = len(lanes)
    st = LaneState.start(s0, n, lanes, gain_arrays(lanes), table, settings, model_params(config),
                         config.model.cruise_airspeed_m_s, dt)
    shapes = planned_shapes(legs)
    expected = min(steps, max(1.0, _expected_s(legs, config) / dt))  # for the progress bar only
    rec_n, rec_e = ([], []) if record else (None, None)
    buf_n, buf_e, buf_cap = [], [], []
    lane_steps = 0
    for k in range(steps + 1):
        t = k * dt
        act = st.active
        sequence_lanes(st, t)
        newly = act & st.complete & np.isnan(st.complete_at)
        st.complete_at[newly] = t
        g_u, g_rate, g_e = guide_lanes(st)
        _record_step(st, act, t, g_u, g_e, dt)
        lane_steps += int(np.count_nonzero(act))
        buf_n.append(np.where(act, st.north, np.nan))
        buf_e.append(np.where(act, st.east, np.nan))
        buf_cap.append(st.captured.copy())
        if record:
            rec_n.append(buf_n[-1])
            rec_e.append(buf_e[-1])
        if len(buf_n) >= block_steps:
            metrics_block(st, buf_n, buf_e, buf_cap, shapes)
            buf_n, buf_e, buf_cap = [], [], []
            if progress is not None:
                progress(min(k / expected, 0.99))
        if k == steps:
            break
        if mission.duration_s is None:
            st.active = act & ~(~np.isnan(st.complete_at) & (t - st.complete_at >= settle_s))
        if not st.active.any():
            break
        step_lanes(st, g_rate)
    if buf_n:
        metrics_block(st, buf_n, buf_e, buf_cap, shapes)
    if progress is not None:
        progress(1.0)
    return SweepResult(metrics=st.summary(), lanes=list(lanes), steps=k + 1, lane_steps=lane_steps,
                       north_m=np.array(rec_n) if record else None, east_m=np.array(rec_e) if record else None)


def _refuse_strong_wind(lanes: Sequence[Lane], legs, start_airspeed_m_s: float, cruise_m_s: float) -> None:
    """The engine does not fly the carrot law's strong-wind hold (carrot_mav.core.strong_wind):
    a wind that could engage it is refused, not flown differently from ``simulate``."""
    slowest = min([start_airspeed_m_s, cruise_m_s] + [leg.speed_m_s for leg in legs if leg.speed_m_s])
    strongest = max((lane.wind.speed_m_s for lane in lanes), default=0.0)
    if strongest >= HOLD_RATIO * slowest:
        raise ConfigError(f"winds: {strongest:g} m/s reaches {HOLD_RATIO:g} x the slowest airspeed ({slowest:g} m/s), "
                          "where the carrot law holds against the wind; the sweep engine does not: simulate it")


def _expected_s(legs, config: Config) -> float:
    """A rough flight time: lines and loiters at cruise speed, plus the settling time."""
    speed = config.model.cruise_airspeed_m_s
    total = config.simulation.settle_time_s
    for leg in legs:
        if leg.line is not None:
            total += leg.line.length_m / speed
        elif leg.exit == "turns":
            total += 2.0 * math.pi * leg.orbit.radius_m * leg.exit_value / speed
        elif leg.exit == "time":
            total += leg.exit_value
    return 1.2 * total


def _record_step(st, act: np.ndarray, t: float, u: np.ndarray, e: np.ndarray, dt: float) -> None:
    """Per-step bookkeeping on the active lanes: capture, cross-track sums, effort."""
    st.captured |= act & (np.abs(e) < CAPTURE_M)
    first = act & st.captured & np.isnan(st.capture_time)
    st.capture_time[first] = t
    on = act & st.captured
    st.x_sum2 += np.where(on, e * e, 0.0)
    st.x_max = np.where(on, np.maximum(st.x_max, np.abs(e)), st.x_max)
    st.x_count += on
    st.final_e = np.where(act, e, st.final_e)
    st.effort += np.where(act, u * u * dt, 0.0)
    st.last_t = np.where(act, t, st.last_t)


def metrics_block(st: LaneState, buf_n, buf_e, buf_cap, shapes) -> None:
    """Distance to the planned path for a block of steps, into the per-lane sums."""
    n, e, cap = np.array(buf_n), np.array(buf_e), np.array(buf_cap)
    dist = _distance_to_path(n, e, shapes)
    on = cap & ~np.isnan(n)
    dist = np.where(on, dist, 0.0)
    st.p_sum2 += np.sum(dist * dist, axis=0)
    st.p_max = np.maximum(st.p_max, np.max(dist, axis=0))
    st.p_count += np.sum(on, axis=0)


def _distance_to_path(n: np.ndarray, e: np.ndarray, shapes) -> np.ndarray:
    """metrics.distance_to_path, on squared distances for the segments (one square root)."""
    best2 = np.full(n.shape, np.inf)
    circle = np.full(n.shape, np.inf)
    for shape in shapes:
        if isinstance(shape, Line):
            a_n, a_e = shape.start.north_m, shape.start.east_m
            d_n, d_e = shape.end.north_m - a_n, shape.end.east_m - a_e
            length2 = d_n * d_n + d_e * d_e
            r_n, r_e = n - a_n, e - a_e
            if length2 < 1e-12:
                q_n, q_e = r_n, r_e
            else:
                t = np.clip((r_n * d_n + r_e * d_e) / length2, 0.0, 1.0)
                q_n, q_e = r_n - t * d_n, r_e - t * d_e
            np.minimum(best2, q_n * q_n + q_e * q_e, out=best2)
        else:
            np.minimum(circle, np.abs(np.hypot(n - shape.centre.north_m, e - shape.centre.east_m) - shape.radius_m),
                       out=circle)
    return np.minimum(np.sqrt(best2), circle)
