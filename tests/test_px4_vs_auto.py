"""PX4's bar, on the px4 stand-in: `fly --output auto` (the carrot chaser through the course
profile, PX4 OFFBOARD) flies the PX4 demo mission at least as closely as the px4
personality's own AUTO.MISSION (the NPFG stand-in, PX4's waypoint switching) — same
mission, same fake vehicle, judged the same way (distance to the planned path, from each
flight's own positions, after capture). MIS_TKO_LAND_REQ is 0: the mission has no landing."""

from __future__ import annotations

import json
import subprocess
import sys
import threading

import numpy as np

from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.legs import plan_legs
from carrot_mav.core.metrics import distance_to_path, planned_shapes
from carrot_mav.core.numbering import without_home
from carrot_mav.files.config import load_config
from carrot_mav.files.flightlog import read_flight_log
from carrot_mav.files.mission_files import load_mission
from tests.sitl_helpers import ROOT, M, running_sitl, stop_process
from tests.udp_proxy import free_udp_port

MISSION = ROOT / "carrot_mav" / "app" / "missions" / "demo-px4.plan"
SPEEDUP = 40.0
NO_LANDING_NEEDED = ("--param", "MIS_TKO_LAND_REQ=0")
HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)


def _path_rms(north: np.ndarray, east: np.ndarray, mission) -> float:
    legs = plan_legs(mission, HOME, load_config().sequencer_settings, PointNE(north_m=north[0], east_m=east[0]),
                     100.0).legs
    d = distance_to_path(north, east, planned_shapes(legs))
    captured = int(np.flatnonzero(d < 5.0)[0])
    return float(np.sqrt(np.mean(d[captured:] ** 2)))


def _auto_flight():
    mission = load_mission(MISSION)
    with running_sitl(*NO_LANDING_NEEDED, personality="px4", speedup=SPEEDUP, duration_s=1500.0) as (gcs, _):
        assert gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 20.0) == M.MAV_RESULT_ACCEPTED
        assert gcs.upload(list(without_home(mission.items))) == M.MAV_MISSION_ACCEPTED
        assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 4, 4) == M.MAV_RESULT_ACCEPTED  # AUTO.MISSION
        track = []
        deadline = gcs.sim_time_s + 900.0
        while "Mission complete" not in gcs.texts:
            assert gcs.sim_time_s < deadline, "AUTO.MISSION never completed"
            msg = gcs.wait(["GLOBAL_POSITION_INT", "STATUSTEXT"], timeout_s=10.0)
            if msg.get_type() == "GLOBAL_POSITION_INT":
                track.append((msg.lat * 1e-7, msg.lon * 1e-7))
    north, east = geodetic_to_ne(*np.asarray(track).T, HOME)
    return _path_rms(np.asarray(north), np.asarray(east), mission)


def _fly_flight(tmp_path) -> float:
    # Listening before the vehicle's clock starts, as the AUTO flight's ground station is
    # (see tests/test_bar_vs_auto.py: the take-over point otherwise decides the result).
    port = free_udp_port()
    with (tmp_path / "fly.json").open("w", encoding="utf-8") as stdout:
        fly = subprocess.Popen([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect",
                                f"udpin:127.0.0.1:{port}", "--mission", str(MISSION), "--upload", "--take-control",
                                "--exit-on-complete", "--max-flight-s", "90", "--out", str(tmp_path), "--json"],
                               stdout=stdout, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    listening = threading.Event()
    lines: list[str] = []

    def drain() -> None:
        for line in fly.stderr:
            lines.append(line)
            if f"127.0.0.1:{port} open" in line:
                listening.set()

    threading.Thread(target=drain, daemon=True).start()
    try:
        assert listening.wait(timeout=30.0), "".join(lines)
        with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", *NO_LANDING_NEEDED, personality="px4",
                          speedup=SPEEDUP, duration_s=1500.0):
            assert fly.wait(timeout=180) == 0, "".join(lines[-40:])
    finally:
        stop_process(fly)
    summary = json.loads((tmp_path / "fly.json").read_text().strip().splitlines()[-1])
    assert summary["completed"] and summary["profile"] == "course"
    log = read_flight_log(tmp_path / "flight.csv")
    return _path_rms(log["north_m"], log["east_m"], load_mission(MISSION))


def test_fly_through_offboard_flies_the_px4_demo_at_least_as_closely_as_px4s_own_mission_mode(tmp_path):
    auto = _auto_flight()
    fly = _fly_flight(tmp_path)
    print(f"path RMS after capture: fly (course) {fly:.2f} m, AUTO.MISSION (NPFG stand-in) {auto:.2f} m")
    assert fly <= auto
