"""The bar of issue 4, on our stand-in for a real ArduPlane: `fly --output auto` (carrot
chaser through SET_ATTITUDE_TARGET and the turn-rate loop) flies a mission at least as
closely as the arduplane personality's own AUTO (L1 with ArduPlane's waypoint switching,
as ArduPlane flies AUTO) — same mission, same fake vehicle, same wind, judged the same way
(distance to the planned path, from each flight's own positions, after capture)."""

from __future__ import annotations

import numpy as np
import pytest

from carrot_mav.core.geo import GeoPoint, geodetic_to_ne
from carrot_mav.files.mission_files import load_mission
from tests.sitl_helpers import AUTO, ROOT, M, running_sitl
from tests.vs_auto import AUTO_SPEEDUP, auto_track, fly_listening_first, path_rms_after_capture

MISSION = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"
SPEEDUP = 40.0


def _auto_flight(wind: tuple[str, ...]):
    mission = load_mission(MISSION)
    with running_sitl(*wind, personality="arduplane", speedup=AUTO_SPEEDUP, duration_s=1500.0) as (gcs, _):
        assert gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 20.0) == M.MAV_RESULT_ACCEPTED
        assert gcs.upload(list(mission.items)) == M.MAV_MISSION_ACCEPTED
        gcs.set_mode(AUTO)
        track = auto_track(gcs)
    return mission, track


def _fly_flight(wind: tuple[str, ...], tmp_path):
    run = fly_listening_first(MISSION, tmp_path, *wind, personality="arduplane", speedup=SPEEDUP)
    assert run.returncode == 0 and run.summary["profile"] == "attitude", run.stderr[-3000:]
    return run.log


@pytest.mark.parametrize("wind", [(), ("--wind-speed-m-s", "8", "--wind-from-deg", "250")], ids=["calm", "8ms"])
def test_fly_auto_tracks_at_least_as_closely_as_the_autopilots_own_auto(wind, tmp_path):
    mission, auto_track = _auto_flight(wind)
    origin = mission.home
    home = GeoPoint(lat_deg=origin.lat_deg, lon_deg=origin.lon_deg, alt_m=origin.alt_m)
    n, e = geodetic_to_ne(auto_track[:, 0], auto_track[:, 1], home)
    auto_rms = path_rms_after_capture(np.asarray(n), np.asarray(e), mission, home)
    log = _fly_flight(wind, tmp_path)
    fly_rms = path_rms_after_capture(log["north_m"], log["east_m"], mission, home)
    print(f"path rms: fly --output auto {fly_rms:.2f} m, vehicle AUTO (L1) {auto_rms:.2f} m")
    assert fly_rms <= auto_rms
