"""Mission read-back compared by meaning (issue 10, item 1).

ArduPlane stores commands without a location without their frame and reads them back in
frame 0 (AUTOPILOTS.md); the ``arduplane`` personality does the same. A read-back is a
mismatch only when an item means something else: another command or params, another
place, altitude or altitude reference.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import pytest

from carrot_mav.core.mission import MissionItem
from carrot_mav.mavlink.mission_compare import compare_missions, same_meaning
from tests.sitl_helpers import ROOT, running_sitl
from tests.udp_proxy import free_udp_port

MISSION = ROOT / "tests" / "data" / "lifecycle" / "jump_speed.waypoints"
HOME = MissionItem(seq=0, frame=0, command=16, lat_deg=-35.363261, lon_deg=149.16523, alt_m=584.0)
WP = MissionItem(seq=1, frame=3, command=16, lat_deg=-35.3601170, lon_deg=149.1652300, alt_m=100.0)
SPEED = MissionItem(seq=2, frame=3, command=178, param1=0.0, param2=18.0, param3=-1.0)
JUMP = MissionItem(seq=3, frame=2, command=177, param1=1.0, param2=1.0)


def test_given_commands_without_a_location_read_back_in_frame_0_then_they_match():
    sent = [HOME, WP, SPEED, JUMP]
    held = [HOME, WP, replace(SPEED, frame=0), replace(JUMP, frame=0)]
    assert compare_missions(sent, held, keeps_home=True) == []


def test_given_a_changed_param_of_a_command_without_a_location_then_it_differs():
    problems = compare_missions([HOME, SPEED], [HOME, replace(SPEED, frame=0, param2=20.0)], keeps_home=True)
    assert len(problems) == 1 and problems[0].startswith("item 2:")


def test_given_frames_6_and_3_then_they_mean_the_same_but_relative_and_amsl_do_not():
    assert same_meaning(replace(WP, frame=6), WP)
    assert same_meaning(replace(WP, frame=5), replace(WP, frame=0))
    assert not same_meaning(WP, replace(WP, frame=0))  # 100 m above home is not 100 m AMSL
    assert not same_meaning(WP, replace(WP, frame=10))  # nor 100 m above the terrain


def test_given_a_position_one_degE7_step_away_then_it_matches_but_two_steps_do_not():
    assert same_meaning(WP, replace(WP, lat_deg=WP.lat_deg + 1e-7))
    assert not same_meaning(WP, replace(WP, lat_deg=WP.lat_deg + 3e-7))


def test_given_a_param_sent_as_nan_then_any_value_read_back_matches():
    sent = replace(WP, param4=float("nan"))
    assert same_meaning(sent, replace(WP, param4=0.0))


def test_fly_upload_of_a_mission_with_do_jump_and_do_change_speed_verifies_against_arduplane(tmp_path):
    """Given the arduplane personality (frame-0 read-back of DO items) over UDP, when
    ``fly --upload`` sends a .waypoints mission with DO_CHANGE_SPEED and DO_JUMP in frame 3,
    then the upload verifies, the mission is flown to completion, and a download shows the
    DO items held in frame 0."""
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality="arduplane", speedup=40.0,
                      duration_s=1500.0) as (gcs, _):
        done = subprocess.run(
            [sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect", f"udpin:127.0.0.1:{port}",
             "--mission", str(MISSION), "--upload", "--take-control", "--exit-on-complete",
             "--max-flight-s", "90", "--json"],
            capture_output=True, text=True, timeout=150, cwd=ROOT, check=False)
        held = gcs.download()
    assert done.returncode == 0, done.stderr[-3000:]
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["completed"] is True
    assert [held[2].command, held[2].frame, held[5].command, held[5].frame] == [178, 0, 177, 0]
    assert held[1].frame == 3


@pytest.mark.parametrize("frame", [0, 3, 6])
def test_given_waypoint_frames_then_arduplane_keeps_what_they_mean(frame):
    from carrot_mav.core.geo import GeoPoint
    from sitl.mission_server import MissionServer
    from sitl.personality import ARDUPLANE

    server = MissionServer(personality=ARDUPLANE, home=GeoPoint(lat_deg=-35.363261, lon_deg=149.16523, alt_m=584.0))
    server._store([HOME, replace(WP, frame=frame), SPEED])
    stored = server.items
    assert stored[2].frame == 0
    assert same_meaning(replace(WP, frame=frame), stored[1])
