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
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.mission import MissionItem
from carrot_mav.mavlink.kept_params import ardupilot_read_back
from carrot_mav.mavlink.mission_compare import compare_missions, same_meaning
from tests.sitl_helpers import ROOT, running_sitl
from tests.telemetry_relay import RewritingProxy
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


# ---- params by meaning: only what ArduPlane keeps (AP_Mission's packing) ----------------

JUNK = ROOT / "tests" / "data" / "readback" / "junk_params.waypoints"


def _upload(port: int, *extra: str) -> tuple[int, dict, str]:
    done = subprocess.run(
        [sys.executable, "-m", "carrot_mav.app.cli", "upload", str(JUNK), "--connect", f"udpin:127.0.0.1:{port}",
         "--json", *extra], capture_output=True, text=True, timeout=90, cwd=ROOT, check=False)
    return done.returncode, json.loads(done.stdout.strip().splitlines()[-1]), done.stderr


def test_given_junk_in_unused_params_when_uploaded_to_arduplane_then_it_verifies_and_reads_back_zeros():
    """Given a .waypoints mission with junk in the params ArduPlane does not keep (a
    waypoint's hold time and yaw, DO items' spare params and x/y/z, a LOITER_TIME radius),
    when ``upload`` sends it to the arduplane personality over UDP, then it verifies (exit 0)
    and a download shows zeros where ArduPlane keeps nothing, the kept params as sent."""
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality="arduplane", speedup=20.0,
                      duration_s=600.0) as (gcs, _):
        code, summary, err = _upload(port)
        held = gcs.download()
    assert code == 0, (summary, err[-2000:])
    assert summary["verified"] is True and summary["mismatches"] == []
    assert held[1].params == (0.0, 0.0, 0.0, 0.0)  # hold time 5 and yaw 30 not kept on a plane
    speed, servo, trigger, loiter, jump = held[2], held[3], held[5], held[6], held[7]
    assert (speed.params, speed.lat_deg, speed.lon_deg, speed.alt_m) == ((0.0, 18.0, -1.0, 0.0), 0.0, 0.0, 0.0)
    assert (servo.params, servo.alt_m) == ((9.0, 1900.0, 0.0, 0.0), 0.0)
    assert trigger.params == (25.0, 0.0, 0.0, 0.0)
    assert loiter.params == (30.0, 0.0, 1.0, 0.0)  # the radius is not kept, only its direction
    assert (jump.params, jump.lat_deg) == ((1.0, 1.0, 0.0, 0.0), 0.0)


def _servo_pwm_changed(msg):
    if msg.get_type() != "MISSION_ITEM_INT" or msg.seq != 3:
        return msg
    return mavlink2.MAVLink_mission_item_int_message(  # the vehicle holds another PWM than the one sent
        msg.target_system, msg.target_component, msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue,
        msg.param1, 1100.0, msg.param3, msg.param4, msg.x, msg.y, msg.z, msg.mission_type)


def test_given_a_used_param_that_differs_on_arduplane_then_upload_fails_naming_the_item():
    """Given the arduplane personality behind a relay that reads item 3's DO_SET_SERVO PWM
    back as 1100 (sent 1900), when ``upload`` verifies, then it exits 1 and names item 3."""
    with RewritingProxy(_servo_pwm_changed, max_s=90.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", personality="arduplane", speedup=20.0,
            duration_s=600.0):
        code, summary, err = _upload(proxy.companion_port)
    assert code == 1, (summary, err[-2000:])
    assert summary["accepted"] is True and summary["verified"] is False
    assert any(problem.startswith("item 3: sent DO_SET_SERVO") for problem in summary["mismatches"])
    assert not any(problem.startswith(("item 1:", "item 2:", "item 5:", "item 6:", "item 7:"))
                   for problem in summary["mismatches"])


def test_given_arduplanes_packing_then_kept_forms_match_and_real_differences_do_not():
    turns = MissionItem(seq=1, frame=3, command=18, param1=2.0, param3=-300.0, param4=0.5,
                        lat_deg=WP.lat_deg, lon_deg=WP.lon_deg, alt_m=100.257)
    held = ardupilot_read_back(turns)
    assert (held.params, held.alt_m) == ((2.0, 0.0, -300.0, 1.0), 100.25)
    assert same_meaning(turns, held)
    assert not same_meaning(turns, replace(held, param1=3.0))  # another number of turns
    assert not same_meaning(turns, replace(held, param3=300.0))  # the other direction
    assert not same_meaning(turns, replace(held, alt_m=100.3))
    servo = MissionItem(seq=2, frame=2, command=183, param1=9.0, param2=1900.0, param3=3.0, lat_deg=1.0)
    assert same_meaning(servo, ardupilot_read_back(servo))
    assert not same_meaning(servo, replace(ardupilot_read_back(servo), param1=8.0))
    unknown = MissionItem(seq=3, frame=2, command=31000, param3=3.0)  # not in ArduPlane's table: all seven
    assert not same_meaning(unknown, replace(unknown, param3=0.0))
