"""Companion figures over loopback UDP against the fake vehicle; prints one JSON object.

- telemetry-in -> setpoint-out latency (p50, p99): a relay between the vehicle and the
  companion timestamps each GLOBAL_POSITION_INT it passes down and the setpoint that comes
  back up (so the figure includes two loopback hops and the companion's whole step);
- closed-loop speed over UDP at a 20 Hz control rate: simulated flight seconds per wall
  second of following, at several vehicle speed-ups;
- the companion's peak RSS.

Run by hand: python bench/companion_udp.py   (about a minute)
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.sitl_helpers import running_sitl
from tests.udp_proxy import UdpProxy, free_udp_port

MISSION = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"
FLY = [sys.executable, "-m", "carrot_mav.app.cli", "fly", "--mission", str(MISSION), "--take-control", "--json"]


def latency(seconds: float = 20.0) -> dict:
    with UdpProxy(max_s=seconds + 30.0, record_downlink=True) as proxy, \
            running_sitl("--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=1.0,
                         duration_s=seconds + 30.0):
        fly = subprocess.Popen([*FLY, "--connect", f"udpin:127.0.0.1:{proxy.companion_port}",
                                "--max-flight-s", str(seconds)], stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True, cwd=ROOT)
        fly.communicate(timeout=seconds + 40.0)
        down = [t for t, name, _ in proxy.downlink_log if name == "GLOBAL_POSITION_INT"]
        up = np.array([t for t, name, _ in proxy.uplink_log if name == "SET_POSITION_TARGET_LOCAL_NED"])
    delays = []
    for t_in, t_next in zip(down, down[1:] + [float("inf")]):
        k = np.searchsorted(up, t_in)
        if k < len(up) and up[k] < t_next:
            delays.append((up[k] - t_in) * 1000.0)
    d = np.asarray(delays)
    return {"latency_samples": int(d.size), "latency_p50_ms": round(float(np.percentile(d, 50)), 3),
            "latency_p99_ms": round(float(np.percentile(d, 99)), 3),
            "latency_max_ms": round(float(d.max()), 3)}


def closed_loop(speedup: float) -> dict:
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", speedup=speedup, duration_s=3000.0):
        started = time.monotonic()
        done = subprocess.run([*FLY, "--connect", f"udpin:127.0.0.1:{port}", "--upload", "--exit-on-complete",
                               "--max-flight-s", "120"], capture_output=True, text=True, timeout=200, cwd=ROOT,
                              check=False)
        total_wall = time.monotonic() - started
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    sim, wall = summary["flight_time_s"], summary["wall_time_s"]
    return {"vehicle_speedup": speedup, "completed": summary["completed"], "flight_time_s": round(sim, 2),
            "following_wall_s": round(wall, 3), "x_real_time": round(sim / wall, 1) if wall else None,
            "process_wall_s": round(total_wall, 2), "companion_peak_rss_mb": summary["peak_rss_mb"],
            "setpoints_sent": summary["setpoints_sent"]}


def main() -> None:
    report = {"latency": latency(), "closed_loop": [closed_loop(x) for x in (20.0, 50.0, 100.0, 200.0)]}
    report["companion_peak_rss_mb"] = max(run["companion_peak_rss_mb"] for run in report["closed_loop"])
    print(json.dumps(report))


if __name__ == "__main__":
    main()
