"""Shared by the tests that fly one mission twice on the fake vehicle, once with its own AUTO
and once with `carrot-mav fly`, and compare how closely each kept to the planned path
(tests/test_bar_vs_auto.py for ArduPlane, tests/test_px4_vs_auto.py for PX4)."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.leg_plan import plan_legs
from carrot_mav.core.metrics import distance_to_path, planned_shapes
from carrot_mav.files.config import load_config
from carrot_mav.files.flightlog import read_flight_log
from tests.sitl_helpers import ROOT, running_sitl, stop_process
from tests.udp_proxy import free_udp_port

AUTO_LIMIT_S = 900.0
"""Simulated seconds the vehicle's AUTO may take to say "Mission complete" (PX4: "Mission finished, ...")."""
MISSION_END_TEXTS = ("Mission complete", "Mission finished, loitering")
AUTO_SPEEDUP = 200.0
"""Speed-up for the AUTO flight: nothing in its loop runs on the wall clock (the vehicle flies
its own mission; the ground station only listens), so its track is the same at any speed-up
the vehicle keeps up with, and where it cannot, simulated time slips rather than jumps
(sitl/server.py). Measured: the same path RMS and number of positions at 40, 100 and 200
(PX4 demo 4.614 m, loop_jump calm 6.106 m). The `fly` flight keeps its own speed-up: the
companion runs on the wall clock, so its speed-up changes what it flies."""


def path_rms_after_capture(north: np.ndarray, east: np.ndarray, mission, origin: GeoPoint) -> float:
    """RMS distance to the planned path from the first point within 5 m of it (DESIGN.md)."""
    legs = plan_legs(mission, origin, load_config().sequencer_settings, PointNE(north_m=north[0], east_m=east[0]),
                     100.0).legs
    d = distance_to_path(north, east, planned_shapes(legs))
    captured = int(np.flatnonzero(d < 5.0)[0])
    return float(np.sqrt(np.mean(d[captured:] ** 2)))


def auto_track(gcs) -> np.ndarray:
    """(lat, lon) [deg] of every GLOBAL_POSITION_INT until the vehicle says its mission is
    complete (``MISSION_END_TEXTS``; AUTO already asked for), bounded by AUTO_LIMIT_S of simulated time."""
    track = []
    deadline = gcs.sim_time_s + AUTO_LIMIT_S
    while not any(text in gcs.texts for text in MISSION_END_TEXTS):
        assert gcs.sim_time_s < deadline, "the vehicle's AUTO never completed"
        msg = gcs.wait(["GLOBAL_POSITION_INT", "STATUSTEXT"], timeout_s=10.0)
        if msg.get_type() == "GLOBAL_POSITION_INT":
            track.append((msg.lat * 1e-7, msg.lon * 1e-7))
    return np.asarray(track)


@dataclass
class FlyRun:
    """What one `carrot-mav fly` run left: its exit code, its --json summary, its stderr, its log
    and the fake vehicle's own log."""

    returncode: int
    summary: dict
    stderr: str
    log: dict
    vehicle_log: str


def fly_listening_first(mission: Path, tmp_path: Path, *vehicle_args: str, personality: str, speedup: float,
                        wait_s: float = 150.0) -> FlyRun:
    """Fly ``mission`` with `carrot-mav fly --upload --take-control` against a fake vehicle
    started only once the companion listens, as the AUTO flight's ground station is ready before
    the vehicle's clock starts: started after the vehicle, the companion would take over wherever
    LOITER had carried it during the companion's start-up (~0.4 s of wall time: 5 s of loiter at
    speed-up 10, 12 s at 40), and that point, not the guidance, would decide the result."""
    port = free_udp_port()
    stdout_path = tmp_path / "fly.json"
    with stdout_path.open("w", encoding="utf-8") as stdout:
        fly = subprocess.Popen([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect",
                                f"udpin:127.0.0.1:{port}", "--mission", str(mission), "--upload",
                                "--take-control", "--exit-on-complete", "--max-flight-s", "90", "--out", str(tmp_path),
                                "--json"], stdout=stdout, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    lines: list[str] = []
    listening = threading.Event()

    def drain_stderr() -> None:  # also keeps the pipe from filling during the flight
        for line in fly.stderr:
            lines.append(line)
            if f"127.0.0.1:{port} open" in line:
                listening.set()

    reader = threading.Thread(target=drain_stderr, daemon=True)
    reader.start()
    try:
        assert listening.wait(timeout=30.0), "".join(lines)
        with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", *vehicle_args, personality=personality,
                          speedup=speedup, duration_s=1500.0) as (_, sitl):
            fly.wait(timeout=wait_s)
            vehicle_log = sitl.log()
    finally:
        stop_process(fly)
        reader.join(timeout=5.0)
    summary = json.loads(stdout_path.read_text(encoding="utf-8").strip().splitlines()[-1])
    return FlyRun(returncode=fly.returncode, summary=summary, stderr="".join(lines),
                  log=read_flight_log(tmp_path / "flight.csv"), vehicle_log=vehicle_log)


PX4_DEMO = ROOT / "carrot_mav" / "app" / "missions" / "demo-px4.plan"
PX4_NO_LANDING_NEEDED = ("--param", "MIS_TKO_LAND_REQ=0")
"""The PX4 demo mission has no landing: PX4's default MIS_TKO_LAND_REQ 2 refuses it."""
PX4_DEMO_SPEEDUP = 40.0


def fly_px4_demo(out_dir: Path) -> FlyRun:
    """`carrot-mav fly` (``fly_listening_first``) through the PX4 demo on the px4 personality: the
    one flight that tests/conftest.py's ``px4_demo_flight`` shares between the tests asserting
    different things about it (tests/test_px4_e2e.py, tests/test_px4_vs_auto.py)."""
    return fly_listening_first(PX4_DEMO, out_dir, *PX4_NO_LANDING_NEEDED, personality="px4",
                               speedup=PX4_DEMO_SPEEDUP, wait_s=180.0)
