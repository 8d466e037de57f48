"""Altitude references carried to the autopilot (issue 10, item 4): relative, AMSL and
terrain items keep their reference; the yaw-rate profile, which cannot carry terrain, is
refused; the fake vehicle follows a terrain grid for terrain-relative targets."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from carrot_mav.app.profiles import ProfileSender, UnsupportedAltitude, check_altitude_references, wire_altitude
from carrot_mav.core.follower import Sample, StepOutput
from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import Guidance
from carrot_mav.core.leg_plan import plan_legs
from carrot_mav.core.mission import Cmd
from tests.mission_builders import HOME, mission
from tests.sitl_helpers import GUIDED, ROOT, M, running_sitl
from tests.test_sequencer import SETTINGS
from tests.udp_proxy import free_udp_port

DATA = ROOT / "tests" / "data" / "lifecycle"
START = PointNE(north_m=0.0, east_m=0.0)


def _three_references():
    return mission((Cmd.NAV_WAYPOINT, 500, 0, {"frame": 3, "alt_m": 100.0}),
                   (Cmd.NAV_WAYPOINT, 500, 500, {"frame": 0, "alt_m": 700.0}),
                   (Cmd.NAV_LOITER_TURNS, 0, 500, {"frame": 11, "alt_m": 60.0, "p1": 1}))


def test_each_leg_keeps_its_items_altitude_reference():
    legs = plan_legs(_three_references(), HOME, SETTINGS, START, 100.0).legs
    refs = [(leg.item_seq, leg.altitude.reference, leg.altitude.value_m, leg.alt_m) for leg in legs]
    assert refs[0] == (1, "home", 100.0, 100.0)
    assert refs[1] == (2, "amsl", 700.0, pytest.approx(116.0))  # 700 m AMSL is 116 m above home at 584 m
    assert all(r[1:3] == ("terrain", 60.0) for r in refs[2:])  # the loiter's line, its orbit, the final orbit
    assert [wire_altitude(leg.alt_m, leg.altitude) for leg in legs[:3]] == [(100.0, 6), (700.0, 5), (60.0, 11)]


class _Link:
    def __init__(self) -> None:
        self.altitudes: list[tuple[float, int]] = []

    def send_bank(self, roll_rad, yaw_rad) -> None:
        pass

    def send_altitude(self, alt_m, *, frame=6) -> None:
        self.altitudes.append((alt_m, frame))

    def change_speed(self, speed) -> None:
        pass


def test_the_attitude_profile_sends_each_altitude_in_its_own_frame():
    link = _Link()
    sender = ProfileSender("attitude", link, bank_limit_rad=0.8, accel_limit_m_s2=9.8, turn_rate_gain=0.5,
                           trim_limit=0.5)
    guidance = Guidance(lateral_accel_m_s2=0.0, yaw_rate_rad_s=0.0, desired_course_rad=0.0, xtrack_m=0.0,
                        along_track_m=0.0, vtp=START)
    for t, leg in enumerate(plan_legs(_three_references(), HOME, SETTINGS, START, 100.0).legs[:3]):
        sample = Sample(time_s=float(t), position=START, alt_m=100.0, course_rad=0.0, ground_speed_m_s=22.0,
                        heading_rad=0.0, airspeed_m_s=22.0)
        sender.send(sample, StepOutput(leg=leg, guidance=guidance, alt_m=leg.alt_m, speed_m_s=None, complete=False))
    assert link.altitudes == [(100.0, 6), (700.0, 5), (60.0, 11)]


def test_the_yaw_rate_profile_refuses_terrain_items_and_says_why():
    with pytest.raises(UnsupportedAltitude, match="item 3 NAV_LOITER_TURNS is 60 m above terrain.*yaw-rate"):
        check_altitude_references("yaw-rate", _three_references())
    check_altitude_references("attitude", _three_references())
    check_altitude_references("yaw-rate", mission((Cmd.NAV_WAYPOINT, 500, 0, {"frame": 0, "alt_m": 700.0})))


def test_a_terrain_grid_is_interpolated_and_held_at_its_edges(tmp_path):
    from sitl.terrain import Terrain, load_terrain

    grid = load_terrain(DATA / "hill.terrain", 584.0)
    assert grid.height_amsl_m(0.0, 0.0) == 584.0 and grid.height_amsl_m(1500.0, 123.0) == pytest.approx(704.0)
    assert grid.height_amsl_m(1250.0, 0.0) == pytest.approx(684.0) and grid.height_amsl_m(9e3, -9e3) == 744.0
    assert Terrain(flat_alt_m=584.0).height_amsl_m(1e4, 1e4) == 584.0
    bad = tmp_path / "bad.terrain"
    bad.write_text("spacing_m 100\n1 2 x\n")
    with pytest.raises(ValueError, match="bad.terrain:2"):
        load_terrain(bad, 0.0)


def test_a_guided_target_above_terrain_follows_the_ground():
    from carrot_mav.core.geo import GeoPoint
    from sitl.params import ParamStore, Tuning
    from sitl.personality import ARDUPLANE
    from sitl.setpoints import set_alt_in_frame
    from sitl.terrain import load_terrain
    from sitl.vehicle import Vehicle

    home = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
    vehicle = Vehicle(home=home, personality=ARDUPLANE, tuning=Tuning.from_params(ParamStore()),
                      terrain=load_terrain(DATA / "hill.terrain", 584.0))
    vehicle.set_mode(GUIDED)
    vehicle.set_heading_hold(None)
    set_alt_in_frame(vehicle, 60.0, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)
    assert vehicle.alt_target_m == pytest.approx(60.0)
    vehicle.state = vehicle.state.__class__(north_m=1000.0, east_m=0.0, alt_m=100.0, heading_rad=0.0,
                                            airspeed_m_s=22.0)
    vehicle.step()
    assert vehicle.alt_target_m == pytest.approx(60.0 + 80.0, abs=1.0)  # 664 m AMSL under it: 80 m above home
    set_alt_in_frame(vehicle, 90.0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    vehicle.step()
    assert vehicle.alt_target_m == 90.0  # a relative target no longer follows the ground


def _fly(port: int, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect", f"udpin:127.0.0.1:{port}", "--mission",
         str(DATA / "terrain_hill.waypoints"), "--upload", "--take-control", "--exit-on-complete", "--max-flight-s",
         "90", "--json", *extra], capture_output=True, text=True, timeout=150, cwd=ROOT, check=False)


def test_over_udp_the_yaw_rate_profile_refuses_a_terrain_mission_with_exit_2_before_uploading():
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality="generic", speedup=20.0) as (gcs, _):
        done = _fly(port)
        held = gcs.download()
    assert done.returncode == 2, done.stderr[-2000:]
    assert "above terrain" in done.stderr and "yaw-rate" in done.stderr and "Traceback" not in done.stderr
    assert len(held) <= 1  # nothing was uploaded


def test_over_udp_arduplane_flies_the_terrain_items_above_the_hill(tmp_path: Path):
    """Given the arduplane personality with a terrain grid rising 120 m by 1.5 km north, when
    the companion flies legs 60 m above terrain, then over the hill the aircraft is about
    60 m above the ground there, not 60 m above home."""
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", "--terrain", str(DATA / "hill.terrain"),
                      personality="arduplane", speedup=40.0, duration_s=1500.0) as (gcs, _):
        gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5.0)
        fly = subprocess.Popen(
            [sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect", f"udpin:127.0.0.1:{port}",
             "--mission", str(DATA / "terrain_hill.waypoints"), "--upload", "--take-control", "--exit-on-complete",
             "--max-flight-s", "90", "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
        track = gcs.collect(["GLOBAL_POSITION_INT"], sim_s=120.0, timeout_s=120.0)
        out, err = fly.communicate(timeout=120)
    assert fly.returncode == 0, err[-3000:]
    assert json.loads(out.strip().splitlines()[-1])["completed"] is True
    over_hill = [m.relative_alt / 1000.0 for m in track
                 if 1400.0 < _north(m) < 1600.0 and 100.0 < _east(m) < 500.0]  # leg to item 3, ground 704 m
    assert over_hill and all(abs(alt - (704.0 - 584.0 + 60.0)) < 8.0 for alt in over_hill), over_hill


def _north(msg) -> float:
    return (msg.lat * 1e-7 - HOME.lat_deg) * math.pi / 180.0 * 6_356_752.0


def _east(msg) -> float:
    return (msg.lon * 1e-7 - HOME.lon_deg) * math.pi / 180.0 * 6_378_137.0 * math.cos(math.radians(HOME.lat_deg))
