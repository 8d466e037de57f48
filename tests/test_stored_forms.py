"""A mission flown as the vehicle stores it: ArduPlane keeps a LOITER_TIME's radius only as a
direction and flies it, and every loiter it keeps with a radius of 1 m or less, at its
WP_LOITER_RAD (Plane::update_loiter); it reads autocontinue back as 1 always.

The arduplane personality's AUTO flies those stored forms; ``fly --vehicle-mission`` reads
the vehicle's WP_LOITER_RAD and flies them the same way (the config's loiter radius, with a
note, when the vehicle does not answer). Real UDP to ``python -m sitl``; orbit radii are
measured from the positions flown (GLOBAL_POSITION_INT, flight.csv).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.geo import GeoPoint, geodetic_to_ne, ne_to_geodetic
from carrot_mav.core.mission import Cmd, MissionItem
from carrot_mav.files.flightlog import read_flight_log
from carrot_mav.mavlink.kept_params import ardupilot_read_back, as_flown, flown_loiter_radius
from carrot_mav.mavlink.mission_compare import compare_missions
from tests.sitl_helpers import AUTO, GUIDED, ROOT, M, running_sitl
from tests.telemetry_relay import RewritingProxy
from tests.udp_proxy import free_udp_port

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)  # the fake vehicle's default
CENTRE_NE = (500.0, 0.0)
LOITER_TIME_YAML = """# a 120 m loiter of 60 s, then home
origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_LOITER_TIME, north_m: 500.0, east_m: 0.0, alt_m: 100.0, time_s: 60, radius_m: 120.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 0.0, alt_m: 100.0}
"""


def _item(seq: int, command: int, north: float, east: float, **params: float) -> MissionItem:
    lat, lon = ne_to_geodetic(north, east, HOME)
    return MissionItem(seq=seq, frame=3, command=command, lat_deg=float(lat), lon_deg=float(lon), alt_m=100.0,
                       **params)


HOME_ITEM = MissionItem(seq=0, frame=0, command=Cmd.NAV_WAYPOINT, lat_deg=HOME.lat_deg, lon_deg=HOME.lon_deg,
                        alt_m=HOME.alt_m)


# ---- the rule, as ArduPlane has it ------------------------------------------------------------

@pytest.mark.parametrize(("command", "radius_param", "sent", "wp_loiter_rad", "flown"), [
    (Cmd.NAV_LOITER_TIME, 3, 120.0, 90.0, 90.0),        # no radius kept: WP_LOITER_RAD
    (Cmd.NAV_LOITER_TIME, 3, -120.0, 90.0, -90.0),      # ... in the item's counter-clockwise direction
    (Cmd.NAV_LOITER_TIME, 3, 120.0, -90.0, -90.0),      # ... or in WP_LOITER_RAD's
    (Cmd.NAV_LOITER_UNLIM, 3, 150.0, 90.0, 150.0),      # a kept radius is flown as kept
    (Cmd.NAV_LOITER_UNLIM, 3, -1.0, 90.0, -90.0),       # 1 m or less: the default
    (Cmd.NAV_LOITER_UNLIM, 3, 1.9, -90.0, -90.0),       # kept as 1: WP_LOITER_RAD's direction
    (Cmd.NAV_LOITER_TO_ALT, 2, 0.0, 90.0, 90.0),
    (Cmd.NAV_LOITER_TURNS, 3, 300.0, 90.0, 300.0),      # packed in tens of metres
    (Cmd.NAV_LOITER_TURNS, 3, 305.0, 90.0, 300.0),
    (Cmd.NAV_LOITER_TURNS, 3, 0.0, 0.5, 60.0),          # WP_LOITER_RAD within 1 m of 0: 60 m
])
def test_given_a_stored_loiter_then_it_is_flown_at_arduplanes_radius(command, radius_param, sent, wp_loiter_rad,
                                                                      flown):
    item = _item(1, command, 500.0, 0.0, param1=2.0, **{f"param{radius_param}": sent})
    stored = ardupilot_read_back(item)
    assert flown_loiter_radius(stored, wp_loiter_rad) == flown
    assert as_flown(stored, wp_loiter_rad).params[radius_param - 1] == flown
    waypoint = _item(2, Cmd.NAV_WAYPOINT, 0.0, 0.0, param2=30.0)
    assert flown_loiter_radius(waypoint, 90.0) is None and as_flown(waypoint, 90.0) == waypoint


# ---- the fake vehicle's AUTO ----------------------------------------------------------------

def _orbit_radii(points: list[tuple[float, float]]) -> np.ndarray:
    return np.array([math.hypot(n - CENTRE_NE[0], e - CENTRE_NE[1]) for n, e in points])


def _turning(points: list[tuple[float, float]]) -> float:
    """Mean signed turn of the position about the centre per sample (> 0 = clockwise)."""
    angles = np.unwrap([math.atan2(e - CENTRE_NE[1], n - CENTRE_NE[0]) for n, e in points])
    return float(np.mean(np.diff(angles)))


@pytest.mark.parametrize(("sent_radius", "clockwise"), [(120.0, True), (-120.0, False)])
def test_given_a_loiter_time_of_120_m_when_arduplanes_auto_flies_it_then_it_orbits_at_wp_loiter_rad(
        sent_radius, clockwise):
    """Uploaded with a 120 m radius, ArduPlane keeps only the direction: AUTO orbits at its
    WP_LOITER_RAD (90 m here), in the item's direction."""
    mission = [HOME_ITEM, _item(1, Cmd.NAV_LOITER_TIME, *CENTRE_NE, param1=300.0, param3=sent_radius)]
    with running_sitl("--param", "WP_LOITER_RAD=90", personality="arduplane", speedup=60.0) as (gcs, _):
        assert gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5.0) == M.MAV_RESULT_ACCEPTED
        assert gcs.upload(mission) == M.MAV_MISSION_ACCEPTED
        held = gcs.download()
        gcs.set_mode(AUTO)
        track = gcs.collect("GLOBAL_POSITION_INT", sim_s=150.0, timeout_s=30.0)
    assert held[1].param3 == (1.0 if clockwise else -1.0)  # the radius not kept, only its direction
    points = [tuple(map(float, geodetic_to_ne(m.lat * 1e-7, m.lon * 1e-7, HOME))) for m in track
              if m.time_boot_ms / 1000.0 > track[0].time_boot_ms / 1000.0 + 70.0]  # on the circle by then
    radii = _orbit_radii(points)
    assert len(radii) > 200
    assert float(np.median(radii)) == pytest.approx(90.0, abs=12.0), (radii.min(), radii.max())
    assert radii.max() < 110.0  # not the 120 m that was sent
    assert (_turning(points) > 0.0) is clockwise


# ---- the companion flying the vehicle's mission -------------------------------------------------

def _upload(port: int, path: Path) -> None:
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "upload", str(path), "--connect",
                           f"udpin:127.0.0.1:{port}", "--json"], capture_output=True, text=True, timeout=60,
                          cwd=ROOT, check=False)
    assert done.returncode == 0 and json.loads(done.stdout)["verified"] is True, done.stderr[-2000:]


def _fly_vehicle_mission(port: int, out: Path) -> tuple[int, dict, str]:
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect", f"udpin:127.0.0.1:{port}",
                           "--vehicle-mission", "--take-control", "--exit-on-complete", "--max-flight-s", "120",
                           "--out", str(out), "--json"], capture_output=True, text=True, timeout=180, cwd=ROOT,
                          check=False)
    return done.returncode, json.loads(done.stdout.strip().splitlines()[-1]), done.stderr


def _loiter_radii(out: Path) -> np.ndarray:
    """Distances from the loiter's centre of the positions flown in the last 40 s of its orbit
    (its 60 s are counted once on the circle, so by then it has been there a while)."""
    log = read_flight_log(out / "flight.csv")
    on_orbit = (log["leg_kind"] == "orbit") & (log["item_seq"] == 1)
    rows = on_orbit & (log["time_s"] > log["time_s"][on_orbit][-1] - 40.0)
    centre_lat, centre_lon = ne_to_geodetic(*CENTRE_NE, HOME)
    centre = GeoPoint(lat_deg=float(centre_lat), lon_deg=float(centre_lon), alt_m=HOME.alt_m)
    return np.array([math.hypot(*map(float, geodetic_to_ne(lat, lon, centre)))
                     for lat, lon in zip(log["lat_deg"][rows], log["lon_deg"][rows])])


def test_given_a_vehicle_mission_with_a_loiter_time_then_fly_orbits_at_the_vehicles_wp_loiter_rad(tmp_path):
    """A LOITER_TIME uploaded with 120 m reads back as radius 1 (a direction); ``fly
    --vehicle-mission`` reads WP_LOITER_RAD (90 m) from the vehicle and orbits at 90 m, as the
    vehicle's AUTO would: not a 1 m orbit, not the 120 m it no longer holds."""
    mission = tmp_path / "loiter_time.yaml"
    mission.write_text(LOITER_TIME_YAML)
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", "--param", "WP_LOITER_RAD=90",
                      personality="arduplane", speedup=20.0, duration_s=1500.0):
        _upload(port, mission)
        code, summary, err = _fly_vehicle_mission(port, tmp_path)
    assert code == 0 and summary["completed"] is True, err[-3000:]
    radii = _loiter_radii(tmp_path)
    assert len(radii) > 100
    assert float(np.median(radii)) == pytest.approx(90.0, abs=12.0), (radii.min(), radii.max())
    assert any("flown at 90 m" in note and "WP_LOITER_RAD 90 m" in note for note in summary["notes"])


def _no_param_values(msg):
    return None if msg.get_type() == "PARAM_VALUE" else msg


def test_given_a_vehicle_that_does_not_answer_wp_loiter_rad_then_fly_uses_the_configs_radius_and_says_so(
        tmp_path):
    """The relay drops every PARAM_VALUE: the read is given up within its bound and the
    loiter flown at the config's default loiter radius (80 m; the vehicle's is 150 m), with a note."""
    mission = tmp_path / "loiter_time.yaml"
    mission.write_text(LOITER_TIME_YAML)
    with RewritingProxy(_no_param_values, max_s=150.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", "--param", "WP_LOITER_RAD=150",
            personality="arduplane", speedup=20.0, duration_s=1500.0):
        _upload(proxy.companion_port, mission)
        code, summary, err = _fly_vehicle_mission(proxy.companion_port, tmp_path)
    assert code == 0 and summary["completed"] is True, err[-3000:]
    assert "parameter WP_LOITER_RAD: no answer" in err
    radii = _loiter_radii(tmp_path)
    assert float(np.median(radii)) == pytest.approx(80.0, abs=12.0), (radii.min(), radii.max())
    assert any("did not give its WP_LOITER_RAD" in note and "80 m" in note for note in summary["notes"])


# ---- autocontinue ---------------------------------------------------------------------------

@pytest.mark.parametrize(("personality", "keeps"), [("arduplane", False), ("generic", True)])
def test_given_items_sent_without_autocontinue_then_arduplane_reads_them_back_with_it_and_the_compare_agrees(
        personality, keeps):
    """ArduPlane does not store autocontinue and reads every item back with 1: the read-back
    compare for an ArduPilot vehicle (it keeps its home at item 0) does not flag it; the
    generic vehicle keeps it as sent."""
    mission = [HOME_ITEM, _item(1, Cmd.NAV_WAYPOINT, 300.0, 0.0, autocontinue=False),
               MissionItem(seq=2, frame=2, command=Cmd.DO_CHANGE_SPEED, param1=0.0, param2=20.0, param3=-1.0,
                           autocontinue=False)]
    with running_sitl(personality=personality, speedup=20.0) as (gcs, _):
        assert gcs.upload(mission) == M.MAV_MISSION_ACCEPTED
        held = gcs.download()
    assert [item.autocontinue for item in held[1:]] == [not keeps, not keeps]
    assert compare_missions(mission, held, keeps_home=personality == "arduplane") == []
    if not keeps:  # the same read-back, judged as a vehicle that keeps the flag: both items differ
        flagged = compare_missions(mission, held, keeps_home=False)
        assert [problem.split(":")[0] for problem in flagged] == ["item 1", "item 2"]


# ---- fence and rally points after a vehicle restart --------------------------------------------

FENCED_YAML = """# three corners and home, inside a fence, with a rally point: about 80 s of flight
origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: 500.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 500.0, east_m: 500.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 500.0, alt_m: 100.0}
  - {command: NAV_RETURN_TO_LAUNCH}
fence:
  polygons:
    - {inclusion: true, vertices: [[-35.3700, 149.1580], [-35.3540, 149.1580], [-35.3540, 149.1760],
                                   [-35.3700, 149.1760]]}
  circles:
    - {inclusion: false, lat_deg: -35.3598, lon_deg: 149.1687, radius_m: 45.5}
rally_points:
  - {lat_deg: -35.3654, lon_deg: 149.1623, alt_m: 50}
"""


def _download_list(gcs, mission_type: int) -> list[MissionItem]:
    """A fence (1) or rally (2) list read with a raw pymavlink ground station, bounded."""
    gcs.conn.mav.mission_request_list_send(*gcs.target, mission_type)
    count = gcs.wait("MISSION_COUNT", lambda m: m.mission_type == mission_type, timeout_s=3.0).count
    items = []
    for seq in range(count):
        gcs.conn.mav.mission_request_int_send(*gcs.target, seq, mission_type)
        msg = gcs.wait("MISSION_ITEM_INT", lambda m, s=seq: m.seq == s and m.mission_type == mission_type,
                       timeout_s=3.0)
        items.append(MissionItem(seq=msg.seq, frame=msg.frame, command=msg.command, param1=msg.param1,
                                 lat_deg=msg.x * 1e-7, lon_deg=msg.y * 1e-7, alt_m=msg.z, autocontinue=False))
    gcs.conn.mav.mission_ack_send(*gcs.target, M.MAV_MISSION_ACCEPTED, mission_type)
    return items


def test_given_fly_upload_sent_a_fence_and_rally_points_when_the_vehicle_restarts_then_they_go_up_again(tmp_path):
    """The first vehicle is killed mid-flight and a new one (empty mission, fence and rally
    list) starts on the same port: the companion uploads the mission again, then the fence and
    the rally point it had sent, each verified; the new vehicle holds them."""
    from carrot_mav.files.mission_files import load_mission
    from carrot_mav.mavlink.fence_items import compare_fence, compare_rally, fence_items, rally_items

    path = tmp_path / "fenced.yaml"
    path.write_text(FENCED_YAML)
    mission = load_mission(path)
    port = free_udp_port()
    endpoint = ("--endpoint", f"udpout:127.0.0.1:{port}")
    fly = None
    try:
        with running_sitl(*endpoint, speedup=20.0, duration_s=1200.0) as (gcs, first):
            fly = subprocess.Popen([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect",
                                    f"udpin:127.0.0.1:{port}", "--mission", str(path), "--upload", "--take-control",
                                    "--exit-on-complete", "--max-flight-s", "60", "--json"],
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                                   stdin=subprocess.DEVNULL)
            gcs.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED, timeout_s=30.0)
            assert len(_download_list(gcs, 1)) == 5  # the first vehicle got the fence
            gcs.run_for(5.0)
            first.proc.kill()
            first.proc.wait(timeout=5)
        with running_sitl(*endpoint, speedup=20.0, duration_s=1200.0) as (gcs, _):
            gcs.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED, timeout_s=20.0)
            fence, rally = _download_list(gcs, 1), _download_list(gcs, 2)
            out, err = fly.communicate(timeout=60)
    finally:
        if fly is not None and fly.poll() is None:
            fly.kill()
            fly.communicate(timeout=10)
    assert compare_fence(fence_items(mission.fence), fence) == []
    assert compare_rally(rally_items(mission.rally_points), rally) == []
    summary = json.loads(out.strip().splitlines()[-1])
    assert fly.returncode == 0 and summary["completed"] is True, err[-3000:]
    assert summary["link"]["reboots"] == 1 and summary["mission_resyncs"] == 1
    assert "fence uploaded again and verified (5 items)" in err
    assert "rally uploaded again and verified (1 items)" in err
