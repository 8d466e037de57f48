"""The bar of issue 4, on our stand-in for a real ArduPlane: `fly --output auto` (carrot
chaser through SET_ATTITUDE_TARGET and the turn-rate loop) flies a mission at least as
closely as the arduplane personality's own AUTO (L1 with ArduPlane's waypoint switching,
as ArduPlane flies AUTO) — same mission, same fake vehicle, same wind, judged the same way
(distance to the planned path, from each flight's own positions, after capture)."""

from __future__ import annotations

import json
import subprocess
import sys
import threading

import numpy as np
import pytest

from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.legs import plan_legs
from carrot_mav.core.metrics import distance_to_path, planned_shapes
from carrot_mav.files.config import load_config
from carrot_mav.files.flightlog import read_flight_log
from carrot_mav.files.mission_files import load_mission
from tests.sitl_helpers import AUTO, ROOT, M, running_sitl, stop_process
from tests.udp_proxy import free_udp_port

MISSION = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"
SPEEDUP = 40.0


def _path_rms(north: np.ndarray, east: np.ndarray, mission, origin) -> float:
    legs = plan_legs(mission, origin, load_config().sequencer_settings, PointNE(north_m=north[0], east_m=east[0]),
                     100.0).legs
    d = distance_to_path(north, east, planned_shapes(legs))
    captured = int(np.flatnonzero(d < 5.0)[0])
    return float(np.sqrt(np.mean(d[captured:] ** 2)))


def _auto_flight(wind: tuple[str, ...]):
    mission = load_mission(MISSION)
    with running_sitl(*wind, personality="arduplane", speedup=SPEEDUP, duration_s=1500.0) as (gcs, _):
        assert gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 20.0) == M.MAV_RESULT_ACCEPTED
        assert gcs.upload(list(mission.items)) == M.MAV_MISSION_ACCEPTED
        gcs.set_mode(AUTO)
        track = []
        deadline = gcs.sim_time_s + 900.0
        while "Mission complete" not in gcs.texts:
            assert gcs.sim_time_s < deadline, "AUTO never completed"
            msg = gcs.wait(["GLOBAL_POSITION_INT", "STATUSTEXT"], timeout_s=10.0)
            if msg.get_type() == "GLOBAL_POSITION_INT":
                track.append((msg.lat * 1e-7, msg.lon * 1e-7))
    return mission, np.asarray(track)


def _fly_flight(wind: tuple[str, ...], tmp_path):
    # The companion is up and listening before the vehicle's clock starts, as the AUTO flight's
    # ground station is. Started after the vehicle, it would take over wherever LOITER had
    # carried the vehicle during the companion's process start-up (~0.4 s of wall time: 5 s of
    # loiter entry at speedup 10, 12 s at 40), and that point decides the result, not the
    # guidance: AUTO entered at those points scores 6-31 m, and fly the same.
    port = free_udp_port()
    stdout_path = tmp_path / "fly.json"
    with stdout_path.open("w", encoding="utf-8") as stdout:
        fly = subprocess.Popen([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect",
                                f"udpin:127.0.0.1:{port}", "--mission", str(MISSION), "--upload",
                                "--take-control", "--exit-on-complete", "--max-flight-s", "90", "--out", str(tmp_path),
                                "--json"], stdout=stdout, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    stderr_lines: list[str] = []
    listening = threading.Event()

    def drain_stderr() -> None:  # also keeps the pipe from filling during the flight
        for line in fly.stderr:
            stderr_lines.append(line)
            if f"127.0.0.1:{port} open" in line:
                listening.set()

    reader = threading.Thread(target=drain_stderr, daemon=True)
    reader.start()
    try:
        assert listening.wait(timeout=30.0), "".join(stderr_lines)
        with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", *wind, personality="arduplane",
                          speedup=SPEEDUP, duration_s=1500.0):
            fly.wait(timeout=150)
    finally:
        stop_process(fly)
        reader.join(timeout=5.0)
    summary = json.loads(stdout_path.read_text(encoding="utf-8").strip().splitlines()[-1])
    assert fly.returncode == 0 and summary["profile"] == "attitude", "".join(stderr_lines)[-3000:]
    return read_flight_log(tmp_path / "flight.csv")


@pytest.mark.parametrize("wind", [(), ("--wind-speed-m-s", "8", "--wind-from-deg", "250")], ids=["calm", "8ms"])
def test_fly_auto_tracks_at_least_as_closely_as_the_autopilots_own_auto(wind, tmp_path):
    mission, auto_track = _auto_flight(wind)
    origin = mission.home
    home = GeoPoint(lat_deg=origin.lat_deg, lon_deg=origin.lon_deg, alt_m=origin.alt_m)
    n, e = geodetic_to_ne(auto_track[:, 0], auto_track[:, 1], home)
    auto_rms = _path_rms(np.asarray(n), np.asarray(e), mission, home)
    log = _fly_flight(wind, tmp_path)
    fly_rms = _path_rms(log["north_m"], log["east_m"], mission, home)
    print(f"path rms: fly --output auto {fly_rms:.2f} m, vehicle AUTO (L1) {auto_rms:.2f} m")
    assert fly_rms <= auto_rms
