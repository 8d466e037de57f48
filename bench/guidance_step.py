"""Guidance step time: median (and p99) microseconds per call of each law, one JSON line.

Run: python bench/guidance_step.py
"""

import json
import math
import statistics
import time

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import NavState, follow_line, follow_orbit
from carrot_mav.core.l1 import L1Controller
from carrot_mav.core.shapes import Line, Orbit
from carrot_mav.files.config import load_config

N = 20000


def _time(fn) -> dict:
    samples = []
    for k in range(N):
        t0 = time.perf_counter_ns()
        fn(k)
        samples.append(time.perf_counter_ns() - t0)
    samples.sort()
    return {"median_us": statistics.median(samples) / 1000.0, "p99_us": samples[int(0.99 * N)] / 1000.0}


def main() -> None:
    gains = load_config().gains
    line = Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=1000.0, east_m=300.0))
    orbit = Orbit(centre=PointNE(north_m=0.0, east_m=0.0), radius_m=80.0, clockwise=False)
    navs = [NavState(position=PointNE(north_m=10.0 * math.cos(k), east_m=90.0 * math.sin(k)), course_rad=k % 6.0,
                     ground_speed_m_s=22.0, heading_rad=(k % 6.0) + 0.05, airspeed_m_s=21.0) for k in range(64)]
    l1 = L1Controller(load_config().l1_params)
    out = {
        "carrot_line": _time(lambda k: follow_line(navs[k % 64], line, gains)),
        "carrot_orbit": _time(lambda k: follow_orbit(navs[k % 64], orbit, gains)),
        "l1_line": _time(lambda k: l1.follow_line(navs[k % 64], line, k * 0.05)),
        "l1_orbit": _time(lambda k: l1.follow_orbit(navs[k % 64], orbit, k * 0.05)),
        "calls": N,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
