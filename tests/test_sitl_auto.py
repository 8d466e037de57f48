"""AUTO over loopback UDP: the vehicle flies an uploaded mission to its end with the
core's sequencer and carrot law, reporting MISSION_ITEM_REACHED and MISSION_CURRENT."""

import math

import pytest

from carrot_mav.core.geo import GeoPoint, geodetic_to_ne, ne_to_geodetic
from carrot_mav.core.mission import Cmd, MissionItem
from tests.sitl_helpers import AUTO, LOITER, RTL, M, running_sitl

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)


def _wp(seq, north, east, alt=120.0, command=Cmd.NAV_WAYPOINT, **kw):
    lat, lon = ne_to_geodetic(north, east, HOME)
    return MissionItem(seq=seq, frame=3, command=command, lat_deg=float(lat), lon_deg=float(lon), alt_m=alt, **kw)


MISSION = [
    MissionItem(seq=0, frame=0, command=Cmd.NAV_WAYPOINT, lat_deg=HOME.lat_deg, lon_deg=HOME.lon_deg,
                alt_m=HOME.alt_m),
    _wp(1, 500.0, 0.0),
    _wp(2, 500.0, 500.0),
    MissionItem(seq=3, frame=2, command=Cmd.DO_CHANGE_SPEED, param1=0, param2=25.0, param3=-1),
    _wp(4, 0.0, 500.0),
    MissionItem(seq=5, frame=2, command=Cmd.DO_JUMP, param1=2, param2=1),
    _wp(6, 0.0, 0.0, command=Cmd.NAV_LOITER_TURNS, param1=1, param3=80.0),
]
POINTS = {item.seq: item for item in MISSION if item.command in (Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_TURNS)}


@pytest.mark.parametrize("personality", ["generic", "arduplane"])
def test_given_an_uploaded_mission_when_auto_then_it_is_flown_to_its_end(personality):
    with running_sitl(personality=personality, speedup=60.0) as (gcs, _):
        assert gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5.0) == M.MAV_RESULT_ACCEPTED
        assert gcs.upload(MISSION) == M.MAV_MISSION_ACCEPTED
        gcs.set_mode(AUTO)
        reached, currents, track, airspeed = [], [], [], None
        deadline_sim = gcs.sim_time_s + 400.0
        while "Mission complete" not in gcs.texts[-3:]:
            assert gcs.sim_time_s < deadline_sim, f"not complete; reached {reached}"
            msg = gcs.wait(["MISSION_ITEM_REACHED", "MISSION_CURRENT", "GLOBAL_POSITION_INT", "STATUSTEXT",
                            "VFR_HUD"], timeout_s=10.0)
            if msg.get_type() == "VFR_HUD":
                airspeed = msg.airspeed
            elif msg.get_type() == "MISSION_ITEM_REACHED":
                reached.append(msg.seq)
            elif msg.get_type() == "MISSION_CURRENT" and (not currents or currents[-1] != msg.seq):
                currents.append(msg.seq)
            elif msg.get_type() == "GLOBAL_POSITION_INT":
                track.append(msg)
        assert reached == [1, 2, 4, 2, 4, 6]
        assert currents[:4] == [1, 2, 4, 2]
        for seq in (1, 2, 4):
            item = POINTS[seq]
            north, east = geodetic_to_ne(item.lat_deg, item.lon_deg, HOME)
            closest = min(math.hypot(float(north) - n, float(east) - e) for n, e in _local(track))
            assert closest < 35.0, (seq, closest)
        assert track[-1].relative_alt / 1000.0 == pytest.approx(120.0, abs=2.0)
        assert airspeed == pytest.approx(25.0, abs=0.5)  # DO_CHANGE_SPEED, up to the mission's end
        status = gcs.wait("MISSION_CURRENT")
        assert status.mission_state == M.MISSION_STATE_COMPLETE and status.total == len(MISSION) - 1
        if personality == "arduplane":  # then, as ArduPlane, RTL
            gcs.wait("HEARTBEAT", lambda m: m.custom_mode == RTL, timeout_s=5.0)


def _local(track):
    for gpi in track:
        north, east = geodetic_to_ne(gpi.lat * 1e-7, gpi.lon * 1e-7, HOME)
        yield float(north), float(east)


def test_given_auto_needs_a_mission_and_set_current_chooses_where_it_starts():
    with running_sitl(speedup=40.0) as (gcs, _):
        assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, AUTO) == M.MAV_RESULT_FAILED
        assert gcs.upload(MISSION) == M.MAV_MISSION_ACCEPTED
        assert gcs.command_long(M.MAV_CMD_DO_SET_MISSION_CURRENT, 9) == M.MAV_RESULT_DENIED
        assert gcs.command_long(M.MAV_CMD_DO_SET_MISSION_CURRENT, 4) == M.MAV_RESULT_ACCEPTED
        assert gcs.wait("MISSION_CURRENT").seq == 4
        gcs.set_mode(AUTO)
        first = gcs.wait("MISSION_ITEM_REACHED", timeout_s=10.0)
        assert first.seq == 4
        gcs.set_mode(LOITER)
        assert gcs.wait("MISSION_CURRENT").mission_state == M.MISSION_STATE_PAUSED
