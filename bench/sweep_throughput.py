"""Sweep engine throughput: lane-steps per second, and its speedup over the scalar
simulator measured in the same run on the same mission. One JSON line.

Run: python bench/sweep_throughput.py [LANES]   (default 4096 lanes)
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from carrot_mav.core.model import Wind
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.simulate import simulate
from carrot_mav.lab.sweep import lanes_from, run_lanes

MISSION = Path(__file__).resolve().parents[1] / "missions" / "bench" / "rectangle.yaml"


def main() -> None:
    lanes_n = int(sys.argv[1]) if len(sys.argv) > 1 else 4096
    mission, config = load_mission(MISSION), load_config()
    t0 = time.perf_counter()
    scalar_steps = 0
    for k in range(3):
        scalar_steps += len(simulate(mission, config, Wind.from_meteo(5.0, k)).trace["time_s"])
    scalar_rate = scalar_steps / (time.perf_counter() - t0)
    sets = [{"k1": float(k)} for k in np.linspace(0.4, 2.0, lanes_n // 4)]
    winds = [Wind.from_meteo(s, d) for s, d in ((0.0, 0.0), (5.0, 1.0), (8.0, 2.5), (10.0, 4.0))]
    lanes = lanes_from(config, sets, winds)
    t0 = time.perf_counter()
    result = run_lanes(mission, config, lanes)
    elapsed = time.perf_counter() - t0
    rate = result.lane_steps / elapsed
    print(json.dumps({"mission": MISSION.name, "lanes": len(lanes), "lane_steps": result.lane_steps,
                      "elapsed_s": elapsed, "lane_steps_per_s": rate, "scalar_steps_per_s": scalar_rate,
                      "speedup_over_scalar": rate / scalar_rate}))


if __name__ == "__main__":
    main()
