"""Vectorised closed loop: one mission, many lanes (gain sets x wind cases x airframes) at once.

Each lane is the scalar simulator (carrot_mav.lab.simulate, law ``carrot``) with its own
guidance gains, anticipation switches, wind and (optionally) airframe: the same sequencer
rules, the same carrot law (every option of ``CarrotGains``), the same point-mass model
(carrot_mav.core.model.step) and the same summary metrics, as arrays of shape (lanes,).
The law is fed what ``simulation.law_inputs`` says, as in simulate: by default the measured
and estimated values a companion would have, with the same sensor draws as simulate's flight
(carrot_mav.lab.sweep_sensors), else the truth. A lane whose law would begin the strong-wind
hold, which the engine does not fly, is refused. tests/test_sweep.py checks that the
trajectories agree with the scalar loop within 1e-6 m in both modes.

Two engines: ``numpy`` (the reference, carrot_mav.lab.sweep_numpy; over several processes with
carrot_mav.lab.sweep_pool) and ``numba`` (a compiled per-lane kernel, carrot_mav.lab.sweep_numba,
from the optional ``fast`` extra; tests/test_sweep_numba.py checks it against the numpy engine).
The lanes are in carrot_mav.lab.sweep_lanes, what they share in carrot_mav.lab.sweep_flight.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from carrot_mav.core.errors import ConfigError
from carrot_mav.core.mission import Mission
from carrot_mav.files.config import Config
from carrot_mav.lab.sensors import SensorNoise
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
              engine: str = "numpy", workers: int = 1, noise: SensorNoise | None = None) -> SweepResult:
    """Fly every lane; ``config`` gives the model, the time step, the sequencer radii and the law's
    inputs (``simulation.law_inputs``, ``sensor_seed``; a lane's own airframe, where set, wins).
    ``engine``: one of ``ENGINES``; ``workers``: processes for the numpy loop (lanes dealt out in
    turn, a bounded pool), threads for numba. The lanes' results do not depend on ``workers``.
    ``noise``: the sensors' noise model (default ``SensorNoise()``, as simulate). ConfigError when
    a lane's law would have begun its strong-wind hold."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if engine == "auto":
        engine = "numba" if numba_available() else "numpy"
    flight = prepare_flight(mission, config, lanes, noise)
    if engine == "numba":
        from carrot_mav.lab.sweep_numba import run_numba

        result = run_numba(flight, config, lanes, record=record, workers=workers, progress=progress)
    elif workers > 1 and len(lanes) > 1:
        from carrot_mav.lab.sweep_pool import run_pool

        result = run_pool(mission, config, lanes, record=record, block_steps=block_steps, workers=workers,
                          progress=progress, noise=noise)
    else:
        result = run_numpy(flight, config, lanes, record, block_steps, progress)
    _refuse_held(result)
    return result


def _refuse_held(result: SweepResult) -> None:
    """The engine does not fly the strong-wind hold (carrot_mav.core.strong_wind): a lane whose
    law would have begun it (its estimated wind reached its measured airspeed) is refused."""
    held = np.flatnonzero(np.isfinite(result.metrics["wind_hold_at_s"]))
    if held.size:
        i = int(held[0])
        raise ConfigError(f"winds: lane {i} ({result.lanes[i].wind.speed_m_s:g} m/s): the wind estimate reached the "
                          f"measured airspeed at {result.metrics['wind_hold_at_s'][i]:g} s, where the carrot law holds "
                          f"against the wind ({held.size} lane(s)); the sweep engine does not: simulate it")


def numba_available() -> bool:
    """True when the optional compiled kernel can run (numba imports)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True
