"""Sweep engine throughput, engine by engine in one run: lane-steps per second (wall clock, and
per CPU second) for numpy in one process, numpy in two processes, and (when numba is
installed) the compiled kernel on one and two threads; each engine's agreement with the scalar
simulator (max |path RMS difference| over the lanes the scalar loop also flies) and the
kernel's with numpy. One JSON line on stdout, a table on stderr. The numba kernel is compiled
(or loaded from its cache) before timing.

The law is fed ``--law-inputs`` (``simulation.law_inputs``): ``estimated`` (the default, as
simulate and the sweep: noisy measurements and the estimated wind) or ``truth``; the scalar
flights it is checked against are fed the same.

Run: python bench/sweep_throughput.py [LANES] [--law-inputs estimated|truth]   (default 4096 lanes;
rectangle, 4 winds)
"""

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from carrot_mav.core.model import Wind
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.simulate import simulate
from carrot_mav.lab.sweep import lanes_from, numba_available, run_lanes

MISSION = Path(__file__).resolve().parents[1] / "missions" / "bench" / "rectangle.yaml"
WINDS = [(0.0, 0.0), (5.0, 1.0), (8.0, 2.5), (10.0, 4.0)]  # (m/s, from rad)


def scalar_flights(mission, k1_values, sets_n: int, law_inputs: str):
    """The scalar simulator on the first and last gain set in every wind: {lane index: path RMS}
    and its steps per second."""
    out, steps, t0 = {}, 0, time.perf_counter()
    for s in (0, sets_n - 1):
        config = load_config(None, {"guidance": {"k1": float(k1_values[s])}, "adaptive": {"enabled": False},
                                    "simulation": {"law_inputs": law_inputs}})  # as the sweep flies
        for w, (speed, direction) in enumerate(WINDS):
            sim = simulate(mission, config, Wind.from_meteo(speed, direction))
            out[s * len(WINDS) + w] = sim.summary["path_rms_m"]
            steps += len(sim.trace["time_s"])
    return out, steps / (time.perf_counter() - t0)


def cpu_s() -> float:
    """CPU time of this process (every thread) and of its finished children (the pool's)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def timed(mission, config, lanes, engine: str, workers: int):
    """One run: wall time, lane-steps per second, and lane-steps per CPU second (what one core
    gives, whatever else the machine runs)."""
    t0, c0 = time.perf_counter(), cpu_s()
    result = run_lanes(mission, config, lanes, engine=engine, workers=workers)
    elapsed, cpu = time.perf_counter() - t0, cpu_s() - c0
    return result, {"engine": engine, "workers": workers, "elapsed_s": round(elapsed, 3),
                    "lane_steps_per_s": round(result.lane_steps / elapsed),
                    "lane_steps_per_cpu_s": round(result.lane_steps / cpu)}


def main() -> None:
    parser = argparse.ArgumentParser(description="sweep engine throughput")
    parser.add_argument("lanes", type=int, nargs="?", default=4096)
    parser.add_argument("--law-inputs", choices=("estimated", "truth"), default="estimated")
    args = parser.parse_args()
    lanes_n, law_inputs = args.lanes, args.law_inputs
    mission = load_mission(MISSION)
    config = load_config(None, {"adaptive": {"enabled": False}, "simulation": {"law_inputs": law_inputs}})
    k1_values = np.linspace(0.4, 2.0, max(lanes_n // len(WINDS), 2))
    lanes = lanes_from(config, [{"k1": float(k)} for k in k1_values], [Wind.from_meteo(s, d) for s, d in WINDS])
    scalar, scalar_rate = scalar_flights(mission, k1_values, len(k1_values), law_inputs)
    runs = [("numpy", 1), ("numpy", 2)]
    compile_s = None
    if numba_available():
        t0 = time.perf_counter()
        run_lanes(mission, config, lanes[:4], engine="numba")
        compile_s = round(time.perf_counter() - t0, 2)
        runs += [("numba", 1), ("numba", 2)]
    rows, reference = [], None
    for engine, workers in runs:
        result, row = timed(mission, config, lanes, engine, workers)
        rms = result.metrics["path_rms_m"]
        row["max_abs_rms_diff_vs_scalar_m"] = float(max(abs(rms[i] - v) for i, v in scalar.items()))
        if reference is None:
            reference = rms
        row["max_rel_rms_diff_vs_numpy_1"] = float(np.max(np.abs(rms - reference) / reference))
        row["speedup_over_scalar"] = round(row["lane_steps_per_s"] / scalar_rate, 1)
        rows.append(row)
    print(json.dumps({"mission": MISSION.name, "law_inputs": law_inputs, "lanes": len(lanes),
                      "lane_steps": result.lane_steps,
                      "scalar_steps_per_s": round(scalar_rate), "scalar_flights_compared": len(scalar),
                      "numba_compile_or_load_s": compile_s, "cpus": os.cpu_count(),
                      "load_average_1min": round(os.getloadavg()[0], 2), "runs": rows}))
    for row in rows:
        gap = row["max_abs_rms_diff_vs_scalar_m"]
        print(f"{row['engine']:>6} x{row['workers']}: {row['lane_steps_per_s'] / 1e6:6.2f} M lane-steps/s "
              f"({row['lane_steps_per_cpu_s'] / 1e6:.2f} M per CPU second, {row['speedup_over_scalar']:.0f} x scalar), "
              f"|RMS - scalar| <= {gap:.1e} m", file=sys.stderr)


if __name__ == "__main__":
    main()
