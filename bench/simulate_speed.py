"""Offline simulate speed: simulated seconds per wall-clock second (x real time) for each
law on a few suite missions. One JSON line.

Run: python bench/simulate_speed.py
"""

import json
import time
from pathlib import Path

from carrot_mav.core.model import Wind
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import law_config
from carrot_mav.lab.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ["missions/bench/rectangle.yaml", "missions/bench/lawnmower.yaml", "missions/bench/orbit_outside.yaml"]


def main() -> None:
    out = {}
    for law in ("carrot", "l1"):
        simulated = wall = 0.0
        steps = 0
        for name in MISSIONS:
            mission = load_mission(ROOT / name)
            config = law_config(mission, law)
            t0 = time.perf_counter()
            result = simulate(mission, config, Wind.from_meteo(5.0, 1.0))
            wall += time.perf_counter() - t0
            simulated += result.summary["flight_time_s"]
            steps += len(result.trace["time_s"])
        out[law] = {"x_real_time": simulated / wall, "steps_per_s": steps / wall, "simulated_s": simulated,
                    "dt_s": config.simulation.dt_s}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
