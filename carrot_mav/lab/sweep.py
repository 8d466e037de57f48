"""Vectorised closed loop: one mission, many lanes (gain sets x wind cases x airframes) at once.

Each lane is the scalar simulator (carrot_mav.lab.simulate, law ``carrot``) with its own
guidance gains, anticipation switches, wind and (optionally) airframe: the same sequencer
rules, the same carrot law (every option of ``CarrotGains``), the same point-mass model
(carrot_mav.core.model.step) and the same summary metrics, as arrays of shape (lanes,).
tests/test_sweep.py checks that the trajectories agree with the scalar loop within 1e-6 m.

Two engines: ``numpy`` (the reference, carrot_mav.lab.sweep_numpy; over several processes with
carrot_mav.lab.sweep_pool) and ``numba`` (a compiled per-lane kernel, carrot_mav.lab.sweep_numba,
from the optional ``fast`` extra; tests/test_sweep_numba.py checks it against the numpy engine).
The lanes are in carrot_mav.lab.sweep_lanes, what they share in carrot_mav.lab.sweep_flight.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from carrot_mav.core.mission import Mission
from carrot_mav.files.config import Config
from carrot_mav.lab.sweep_flight import Flight, SweepResult, prepare_flight, start_state
from carrot_mav.lab.sweep_lanes import Lane, lanes_from
from carrot_mav.lab.sweep_numpy import metrics_block, run_numpy

__all__ = ["ENGINES", "Flight", "Lane", "SweepResult", "lanes_from", "metrics_block", "numba_available",
           "prepare_flight", "run_lanes", "start_state"]


ENGINES = ("numpy", "numba", "auto")
"""``run_lanes(engine=...)``: the numpy loop (the reference), the compiled kernel
(carrot_mav.lab.sweep_numba, needs the optional ``fast`` extra) or numba when it imports."""


def run_lanes(mission: Mission, config: Config, lanes: Sequence[Lane], *, record: bool = False,
              block_steps: int = 200, progress: Callable[[float], None] | None = None,
              engine: str = "numpy", workers: int = 1) -> SweepResult:
    """Fly every lane; ``config`` gives the model, the time step and the sequencer radii (a lane's
    own airframe, where set, wins). ``engine``: one of ``ENGINES``; ``workers``: processes for the
    numpy loop (lanes dealt out in turn, a bounded pool), threads for numba. The lanes' results
    do not depend on ``workers``."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if engine == "auto":
        engine = "numba" if numba_available() else "numpy"
    flight = prepare_flight(mission, config, lanes)
    if engine == "numba":
        from carrot_mav.lab.sweep_numba import run_numba

        return run_numba(flight, config, lanes, record=record, workers=workers, progress=progress)
    if workers > 1 and len(lanes) > 1:
        from carrot_mav.lab.sweep_pool import run_pool

        return run_pool(mission, config, lanes, record=record, block_steps=block_steps, workers=workers,
                        progress=progress)
    return run_numpy(flight, config, lanes, record, block_steps, progress)


def numba_available() -> bool:
    """True when the optional compiled kernel can run (numba imports)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True
