"""The sweep on the compiled kernel (``run_lanes(engine="numba")``; numba from the optional
``fast`` extra: ``pip install -e '.[fast]'``). The lanes start as the numpy engine starts them
(carrot_mav.lab.sweep.start_state), their state and settings are packed into float matrices
for carrot_mav.lab.sweep_kernel_loop, and the finished state is read back into the same
summary. This module imports without numba; flying asks for it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from carrot_mav.core.angles import wrap_pi_array
from carrot_mav.core.shapes import Line
from carrot_mav.files.config import Config

_KERNEL_ONLY = ("gs", "course", "vn", "ve", "ch", "sh", "lane_steps", "m_gs", "m_vn", "m_ve", "m_heading", "m_ch",
                "m_sh", "m_airspeed", "est_n", "est_e", "hold_n", "hold_e", "hold_air", "tan_bank")
"""State columns not read back into the numpy engine's lane arrays (``hold_at`` is)."""
BATCH_LANES = 4096
"""Lanes per kernel call (per thread): the progress callback runs between calls."""


def run_numba(flight, config: Config, lanes: Sequence, *, record: bool = False, workers: int = 1,
              progress: Callable[[float], None] | None = None):
    """Fly every lane of ``flight`` (carrot_mav.lab.sweep.prepare_flight) in the kernel, on up
    to ``workers`` threads; a SweepResult as the numpy engine gives."""
    try:
        import numba
    except ImportError:
        raise RuntimeError("the numba sweep engine needs numba: pip install 'carrot-mav[fast]'") from None
    _drop_stale_kernel_cache()
    from carrot_mav.lab import sweep_kernel as K
    from carrot_mav.lab.sweep_flight import SweepResult, start_state
    from carrot_mav.lab.sweep_kernel_loop import fly_lanes

    # numba.config sets its NUMBA_* settings at import time, out of the type checker's sight (and
    # without numba installed there is nothing to ignore)
    threads = max(1, min(workers, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined,unused-ignore]
    numba.set_num_threads(threads)
    st = start_state(flight, config, lanes)
    _kernel_columns(st)
    st.cos_icpt, st.sin_icpt = np.cos(st.g["intercept_limit_rad"]), np.sin(st.g["intercept_limit_rad"])
    state, settings, legs = _pack(st, K.STATE), _pack(st, K.LANE), _legs(st.table, K.LEG, K.LEG_DERIVED)
    wind = st.wind_table.T.copy() if st.wind_turns else np.full((st.n, st.table.n), np.nan)
    lines, circles = _shapes(flight.shapes)
    sensors = flight.sensors
    est = sensors is not None
    cfg = np.array([flight.dt, flight.steps, flight.settle_s, float(flight.fixed_duration), st.alt_tol, st.lead_s, 0.0,
                    float(est), float(est and st.wind_turns)])
    z, nz = (sensors.white, sensors.params()) if est else (np.zeros((1, 4)), np.zeros(10))
    view = np.array(K.MEASURED_VIEW if est else K.TRUTH_VIEW, dtype=np.int64)
    rec = np.full((2, flight.steps + 1, st.n) if record else (2, 1, 1), np.nan)
    batch = BATCH_LANES * threads
    for lo in range(0, st.n, batch):
        hi = min(lo + batch, st.n)
        cfg[6] = lo if record else 0  # the batch's first column in ``rec``
        fly_lanes(state[lo:hi], settings[lo:hi], legs, wind[lo:hi], lines, circles, rec, cfg, threads, z, nz, view)
        if progress is not None:
            progress(min(hi / st.n, 0.99))
    _unpack(st, state, K)
    steps = int(state[:, K.LANE_STEPS].max()) if st.n else 0
    if progress is not None:
        progress(1.0)
    return SweepResult(metrics=st.summary(), lanes=list(lanes), steps=steps,
                       lane_steps=int(state[:, K.LANE_STEPS].sum()),
                       north_m=rec[0, :steps].copy() if record else None,
                       east_m=rec[1, :steps].copy() if record else None)


def _drop_stale_kernel_cache(here: Path | None = None) -> None:
    """Delete the kernel's numba cache files (next to the sources, in ``__pycache__``) older than
    any ``sweep_kernel*.py``: numba checks a cached function against its own file only, and the
    lane loop inlines the helpers of the other kernel modules, so an edit there alone would
    leave the old loop in use. (A cache elsewhere, NUMBA_CACHE_DIR, is not checked.) ``here``:
    the sources' folder (default this module's)."""
    here = Path(__file__).resolve().parent if here is None else here
    newest = max(path.stat().st_mtime for path in here.glob("sweep_kernel*.py"))
    for path in (here / "__pycache__").glob("sweep_kernel*.nb[ic]"):
        try:
            if path.stat().st_mtime < newest:
                path.unlink()
        except OSError:  # another process got there first, or a read-only install
            pass


def _kernel_columns(st) -> None:
    """The lane arrays only the kernel keeps: the heading's cosine and sine, the tans of the bank
    and of its limit, the measurements and filters of the law inputs (filled at the first step)."""
    st.ch, st.sh = np.cos(st.heading), np.sin(st.heading)
    for name in _KERNEL_ONLY[7:-1]:
        setattr(st, name, np.zeros(st.n))
    st.tan_bank, st.m_tan_limit = np.tan(st.bank), np.tan(st.m_bank_limit)


def _pack(st, names: Sequence[str]) -> np.ndarray:
    """Lane arrays of ``st`` (gains from ``st.g``) as the columns of one (lanes x names) matrix."""
    out = np.zeros((st.n, len(names)))
    for j, name in enumerate(names):
        if name == "lane_steps":
            continue
        value = st.g[name] if name in st.g else getattr(st, name)
        out[:, j] = value
    return out


def _legs(table, names: Sequence[str], derived: int) -> np.ndarray:
    """The leg table as one (legs x names) matrix; its last ``derived`` columns (sweep_kernel.LEG):
    the next leg's cos and sin, the turn onto it (wrapped) and its sine."""
    own = [np.asarray(getattr(table, name), dtype=float) for name in names[:len(names) - derived]]
    nxt = np.asarray(table.next_theta, dtype=float)
    turn = wrap_pi_array(nxt - np.asarray(table.theta, dtype=float))
    with np.errstate(invalid="ignore"):  # NaN where there is no next leg
        extra = [np.cos(nxt), np.sin(nxt), turn, np.sin(turn)]
    return np.column_stack(own + extra)


def _shapes(shapes) -> tuple[np.ndarray, np.ndarray]:
    """The planned shapes for the path metric: lines (start, direction, 1 / squared length, 0
    for a point) and
    circles (centre, radius)."""
    lines, circles = [], []
    for shape in shapes:
        if isinstance(shape, Line):
            a_n, a_e = shape.start.north_m, shape.start.east_m
            d_n, d_e = shape.end.north_m - a_n, shape.end.east_m - a_e
            length2 = d_n * d_n + d_e * d_e
            lines.append((a_n, a_e, d_n, d_e, 1.0 / length2 if length2 >= 1e-12 else 0.0))
        else:
            circles.append((shape.centre.north_m, shape.centre.east_m, shape.radius_m))
    return np.array(lines, dtype=float).reshape(-1, 5), np.array(circles, dtype=float).reshape(-1, 3)


def _unpack(st, state: np.ndarray, K) -> None:
    """The kernel's final state back into the numpy engine's lane arrays (for ``st.summary``)."""
    ints = {"leg", "pend", "missed", "x_count", "p_count"}
    bools = {"complete", "captured"}
    for j, name in enumerate(K.STATE):
        if name in _KERNEL_ONLY:
            continue
        col = state[:, j]
        setattr(st, name, col.astype(int) if name in ints else col.astype(bool) if name in bools else col.copy())
