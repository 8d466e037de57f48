"""The numpy sweep over several processes: the lanes are dealt out in turn (lane i to worker
i mod W, so every worker gets a like mix of gains and winds and they finish together), each
share is flown by ``run_lanes`` in a bounded pool of W processes, and the shares' results are
put back in lane order. Lanes are independent, so every lane's figures and trajectory are the
ones a single process gives, bit for bit.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from carrot_mav.core.mission import Mission
from carrot_mav.files.config import Config
from carrot_mav.lab.sensors import SensorNoise
from carrot_mav.lab.sweep_flight import SweepResult, prepare_flight
from carrot_mav.lab.sweep_numpy import run_numpy


def run_pool(mission: Mission, config: Config, lanes: Sequence, *, record: bool, block_steps: int, workers: int,
             progress: Callable[[float], None] | None = None, noise: SensorNoise | None = None) -> SweepResult:
    """The numpy engine (carrot_mav.lab.sweep_numpy) on every share in its own process; one SweepResult."""
    workers = min(workers, len(lanes))
    shares = [list(lanes[w::workers]) for w in range(workers)]
    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = [pool.submit(_fly_share, mission, config, share, record, block_steps, noise) for share in shares]
        results = []
        for future in futures:
            results.append(future.result())
            if progress is not None:
                progress(min(len(results) / workers, 0.99))
    order = np.concatenate([np.arange(len(lanes))[w::workers] for w in range(workers)])
    back = np.argsort(order, kind="stable")
    metrics = {key: np.concatenate([r.metrics[key] for r in results])[back] for key in results[0].metrics}
    steps = max(r.steps for r in results)
    north = east = None
    if record:
        north = _padded([r.north_m for r in results], steps)[:, back]
        east = _padded([r.east_m for r in results], steps)[:, back]
    if progress is not None:
        progress(1.0)
    return SweepResult(metrics=metrics, lanes=list(lanes), steps=steps,
                       lane_steps=sum(r.lane_steps for r in results), north_m=north, east_m=east)


def _fly_share(mission: Mission, config: Config, lanes: list, record: bool, block_steps: int,
               noise: SensorNoise | None) -> SweepResult:
    flight = prepare_flight(mission, config, lanes, noise)
    return run_numpy(flight, config, lanes, record, block_steps, None)


def _padded(tracks: list, steps: int) -> np.ndarray:
    """The shares' trajectories side by side, NaN after a share's last step."""
    out = []
    for track in tracks:
        pad = np.full((steps - track.shape[0], track.shape[1]), np.nan)
        out.append(np.concatenate([track, pad]))
    return np.concatenate(out, axis=1)
