"""PX4's bar, on the px4 stand-in: `fly --output auto` (the carrot chaser through the course
profile, PX4 OFFBOARD) flies the PX4 demo mission at least as closely as the px4
personality's own AUTO.MISSION (the NPFG stand-in, PX4's waypoint switching) — same
mission, same fake vehicle, judged the same way (distance to the planned path, from each
flight's own positions, after capture). MIS_TKO_LAND_REQ is 0: the mission has no landing."""

from __future__ import annotations

import numpy as np

from carrot_mav.core.geo import GeoPoint, geodetic_to_ne
from carrot_mav.core.modes import Px4AutoSubMode, Px4MainMode
from carrot_mav.core.numbering import without_home
from carrot_mav.files.mission_files import load_mission
from tests.sitl_helpers import M, running_sitl
from tests.vs_auto import AUTO_SPEEDUP, PX4_DEMO, PX4_NO_LANDING_NEEDED, FlyRun, auto_track, path_rms_after_capture

MISSION = PX4_DEMO
NO_LANDING_NEEDED = PX4_NO_LANDING_NEEDED
HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)


def _auto_flight():
    mission = load_mission(MISSION)
    with running_sitl(*NO_LANDING_NEEDED, personality="px4", speedup=AUTO_SPEEDUP, duration_s=1500.0) as (gcs, _):
        assert gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 20.0) == M.MAV_RESULT_ACCEPTED
        assert gcs.upload(list(without_home(mission.items))) == M.MAV_MISSION_ACCEPTED
        assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, Px4MainMode.AUTO,
                                Px4AutoSubMode.MISSION) == M.MAV_RESULT_ACCEPTED
        track = auto_track(gcs)
    north, east = geodetic_to_ne(*track.T, HOME)
    return path_rms_after_capture(np.asarray(north), np.asarray(east), mission, HOME)


def _fly_flight(run: FlyRun) -> float:
    assert run.returncode == 0, run.stderr[-4000:]
    assert run.summary["completed"] and run.summary["profile"] == "course"
    return path_rms_after_capture(run.log["north_m"], run.log["east_m"], load_mission(MISSION), HOME)


def test_fly_through_offboard_flies_the_px4_demo_at_least_as_closely_as_px4s_own_mission_mode(px4_demo_flight):
    """The `fly` flight is the session's ``px4_demo_flight`` (tests/conftest.py: fly_listening_first
    at speed-up 40), shared with tests/test_px4_e2e.py, which asserts other things about it."""
    auto = _auto_flight()
    fly = _fly_flight(px4_demo_flight)
    print(f"path RMS after capture: fly (course) {fly:.2f} m, AUTO.MISSION (NPFG stand-in) {auto:.2f} m")
    assert fly <= auto
