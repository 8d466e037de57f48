"""The numpy engine of the sweep (the reference): every step for every lane at once, on the
lane arrays of carrot_mav.lab.sweep_lanes; lanes that have settled are frozen while the rest
fly on. The path metric is computed in blocks of steps.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from carrot_mav.core.metrics import CAPTURE_M
from carrot_mav.core.shapes import Line
from carrot_mav.files.config import Config
from carrot_mav.lab.sweep_flight import Flight, SweepResult, start_state
from carrot_mav.lab.sweep_lanes import Lane, LaneState
from carrot_mav.lab.sweep_sensors import read_lanes
from carrot_mav.lab.sweep_sequencing import sequence_lanes
from carrot_mav.lab.sweep_step import guide_lanes, step_lanes


def run_numpy(flight: Flight, config: Config, lanes: Sequence[Lane], record: bool, block_steps: int,
               progress: Callable[[float], None] | None) -> SweepResult:
    """The reference loop: every step for every lane at once, on numpy arrays."""
    st = start_state(flight, config, lanes)
    dt, steps, shapes = flight.dt, flight.steps, flight.shapes
    blocks = _Blocks(record)
    lane_steps = 0
    for k in range(steps + 1):
        t = k * dt
        act = st.active
        read_lanes(st, k, t)
        sequence_lanes(st, t)
        newly = act & st.complete & np.isnan(st.complete_at)
        st.complete_at[newly] = t
        g_u, g_rate, g_e = guide_lanes(st)
        _record_step(st, act, t, g_u, g_e, dt)
        lane_steps += int(np.count_nonzero(act))
        if blocks.add(st, act) >= block_steps:
            blocks.flush(st, shapes)
            if progress is not None:
                progress(min(k / flight.expected_steps, 0.99))
        if k == steps:
            break
        if not flight.fixed_duration:
            st.active = act & ~(~np.isnan(st.complete_at) & (t - st.complete_at >= flight.settle_s))
        if not st.active.any():
            break
        step_lanes(st, g_rate)
    blocks.flush(st, shapes)
    if progress is not None:
        progress(1.0)
    return SweepResult(metrics=st.summary(), lanes=list(lanes), steps=k + 1, lane_steps=lane_steps,
                       north_m=np.array(blocks.rec_n) if record else None,
                       east_m=np.array(blocks.rec_e) if record else None)


class _Blocks:
    """The active lanes' positions (NaN elsewhere) and capture flags, step by step, until the
    path metric takes them in a block; with ``record``, the whole track too."""

    def __init__(self, record: bool) -> None:
        self.n: list[np.ndarray] = []
        self.e: list[np.ndarray] = []
        self.cap: list[np.ndarray] = []
        self.rec_n: list[np.ndarray] | None = [] if record else None
        self.rec_e: list[np.ndarray] | None = [] if record else None

    def add(self, st: LaneState, act: np.ndarray) -> int:
        """Buffer this step; returns the steps now buffered."""
        self.n.append(np.where(act, st.north, np.nan))
        self.e.append(np.where(act, st.east, np.nan))
        self.cap.append(st.captured.copy())
        if self.rec_n is not None and self.rec_e is not None:
            self.rec_n.append(self.n[-1])
            self.rec_e.append(self.e[-1])
        return len(self.n)

    def flush(self, st: LaneState, shapes) -> None:
        """The buffered steps into the per-lane path sums (nothing when empty)."""
        if self.n:
            metrics_block(st, self.n, self.e, self.cap, shapes)
        self.n, self.e, self.cap = [], [], []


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


DISTANCE_ROWS = 16
"""Steps of a block the path distance is computed on at once: its temporaries stay in the cache."""


def _distance_to_path(n: np.ndarray, e: np.ndarray, shapes) -> np.ndarray:
    """metrics.distance_to_path, on squared distances for the segments (one square root), a few
    rows (steps) at a time; element by element, so the rows' grouping changes no bit."""
    out = np.empty(n.shape)
    for lo in range(0, n.shape[0], DISTANCE_ROWS):
        rows = slice(lo, lo + DISTANCE_ROWS)
        out[rows] = _distance_rows(n[rows], e[rows], shapes)
    return out


def _distance_rows(n: np.ndarray, e: np.ndarray, shapes) -> np.ndarray:
    """The distance of every point of ``n``, ``e`` to the nearest shape, with in-place steps."""
    best2 = np.full(n.shape, np.inf)
    circle = np.full(n.shape, np.inf)
    tmp = np.empty(n.shape)
    for shape in shapes:
        if isinstance(shape, Line):
            a_n, a_e = shape.start.north_m, shape.start.east_m
            d_n, d_e = shape.end.north_m - a_n, shape.end.east_m - a_e
            length2 = d_n * d_n + d_e * d_e
            q_n, q_e = n - a_n, e - a_e  # from the start; then from the nearest point of the segment
            if length2 >= 1e-12:
                t = np.multiply(q_n, d_n)
                t += np.multiply(q_e, d_e, out=tmp)
                t /= length2
                np.minimum(np.maximum(t, 0.0, out=t), 1.0, out=t)
                q_n -= np.multiply(t, d_n, out=tmp)
                q_e -= np.multiply(t, d_e, out=tmp)
            q_n *= q_n
            q_n += np.multiply(q_e, q_e, out=tmp)
            np.minimum(best2, q_n, out=best2)
        else:
            np.minimum(circle, np.abs(np.hypot(n - shape.centre.north_m, e - shape.centre.east_m) - shape.radius_m),
                       out=circle)
    return np.minimum(np.sqrt(best2), circle)
