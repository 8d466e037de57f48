"""The bar of issue 4, on our stand-in for a real ArduPlane: `fly --output auto` (carrot
chaser through SET_ATTITUDE_TARGET and the turn-rate loop) flies a mission at least as
closely as the arduplane personality's own AUTO (L1 with ArduPlane's waypoint switching,
as ArduPlane flies AUTO) — same mission, same fake vehicle, same wind, judged the same way
(distance to the planned path, from each flight's own positions, after capture)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from carrot_mav.files.config import load_config
from carrot_mav.files.flightlog import read_flight_log
from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.metrics import distance_to_path, planned_shapes
from carrot_mav.files.mission_files import load_mission
from carrot_mav.core.legs import plan_legs
from tests.sitl_helpers import AUTO, ROOT, M, running_sitl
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
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", *wind, personality="arduplane", speedup=SPEEDUP,
                      duration_s=1500.0):
        done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect",
                               f"udpin:127.0.0.1:{port}", "--mission", str(MISSION), "--upload", "--take-control",
                               "--exit-on-complete", "--max-flight-s", "90", "--out", str(tmp_path), "--json"],
                              capture_output=True, text=True, timeout=150, cwd=ROOT, check=False)
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert done.returncode == 0 and summary["profile"] == "attitude"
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
