"""Guided control over loopback UDP, both personalities: yaw-rate setpoints (obeyed by
generic, ignored by arduplane as a real ArduPlane ignores them), SET_ATTITUDE_TARGET with
ArduPlane's mask reading and the turn efficiency, setpoint timeouts back to the guided
loiter, and the GUIDED_CHANGE_* commands. Setpoints are sent on each ATTITUDE message
(10 Hz simulated), as a companion steps on each new sample; rates are measured in
simulated time."""

import itertools
import math

import pytest

from tests.sitl_helpers import GUIDED, LOITER, M, running_sitl, turn_rate_deg_s, wrap_deg

G = 9.80665
YAW_RATE_MASK = 0x5FB  # z and yaw rate used (DESIGN.md)
ROLL_ONLY_MASK = 0xC6  # roll from the quaternion, pitch and throttle the autopilot's (AUTOPILOTS.md)


def _start(personality):
    ctx = running_sitl("--param", "GUID_TIMEOUT=3", personality=personality, speedup=40.0)
    gcs, _ = ctx.__enter__()
    assert gcs.set_rate(M.MAVLINK_MSG_ID_ATTITUDE, 10.0) == M.MAV_RESULT_ACCEPTED
    assert gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5.0) == M.MAV_RESULT_ACCEPTED
    return ctx, gcs


@pytest.fixture(scope="module")
def generic_vehicle():
    ctx, gcs = _start("generic")
    yield gcs
    ctx.__exit__(None, None, None)


@pytest.fixture(scope="module")
def arduplane_vehicle():
    ctx, gcs = _start("arduplane")
    yield gcs
    ctx.__exit__(None, None, None)


@pytest.fixture
def generic(generic_vehicle):
    generic_vehicle.flush()
    generic_vehicle.set_mode(GUIDED)
    yield generic_vehicle
    generic_vehicle.set_mode(LOITER)


@pytest.fixture
def arduplane(arduplane_vehicle):
    arduplane_vehicle.flush()
    arduplane_vehicle.set_mode(GUIDED)
    yield arduplane_vehicle
    arduplane_vehicle.set_mode(LOITER)


def yaw_rate(rate_rad_s, z=-100.0, frame=M.MAV_FRAME_LOCAL_NED):
    return M.MAVLink_set_position_target_local_ned_message(0, 1, 1, frame, YAW_RATE_MASK, 0, 0, z, 0, 0, 0,
                                                           0, 0, 0, 0, rate_rad_s)


def bank(roll_deg, mask=ROLL_ONLY_MASK, thrust=0.0):
    r = math.radians(roll_deg) / 2.0
    return M.MAVLink_set_attitude_target_message(0, 1, 1, mask, [math.cos(r), math.sin(r), 0.0, 0.0], 0, 0, 0,
                                                 thrust)


def steer(gcs, msg, sim_s):
    """Send ``msg`` on every ATTITUDE for ``sim_s`` simulated seconds; the ATTITUDE samples."""
    samples = []
    start = gcs.sim_time_s
    while gcs.sim_time_s < start + sim_s:
        att = gcs.wait("ATTITUDE", timeout_s=5.0)
        gcs.conn.mav.send(msg)
        samples.append(att)
    return samples


def test_given_generic_when_yaw_rate_setpoints_then_it_turns_at_the_commanded_rate_within_the_bank_limit(generic):
    for rate in (0.15, -0.2):
        steer(generic, yaw_rate(rate), 1.5)
        measured = turn_rate_deg_s(steer(generic, yaw_rate(rate), 5.0))
        assert measured == pytest.approx(math.degrees(rate), rel=0.05)
    steer(generic, yaw_rate(0.6), 2.0)
    samples = steer(generic, yaw_rate(0.6), 5.0)
    airspeed = generic.wait("VFR_HUD").airspeed
    limited = math.degrees(G * math.tan(math.radians(45.0)) / airspeed)
    assert turn_rate_deg_s(samples) == pytest.approx(limited, rel=0.05)
    assert max(abs(math.degrees(s.roll)) for s in samples) <= 45.01


def test_given_generic_when_z_is_set_then_it_climbs_to_that_height_above_home(generic):
    steer(generic, yaw_rate(0.0, z=-130.0), 40.0)
    assert generic.wait("GLOBAL_POSITION_INT").relative_alt / 1000.0 == pytest.approx(130.0, abs=2.0)
    steer(generic, yaw_rate(0.0, z=-100.0), 30.0)


def test_given_arduplane_when_yaw_rate_setpoints_then_ignored_and_it_keeps_loitering_clockwise(arduplane):
    steer(arduplane, yaw_rate(-0.2), 30.0)
    samples = steer(arduplane, yaw_rate(-0.2), 20.0)
    assert turn_rate_deg_s(samples) > 10.0  # the guided loiter, to the right
    assert not any("timeout" in t for t in arduplane.texts[-5:])


def test_given_arduplane_when_a_frame_7_setpoint_then_only_the_altitude_target_moves(arduplane):
    before = arduplane.wait("GLOBAL_POSITION_INT").relative_alt / 1000.0
    arduplane.conn.mav.send(yaw_rate(-0.2, z=-10.0, frame=M.MAV_FRAME_LOCAL_OFFSET_NED))
    text = arduplane.wait("STATUSTEXT", lambda m: m.text.startswith("Change alt to"))
    assert float(text.text.split()[-1]) == pytest.approx(before + 10.0, abs=1.0)
    arduplane.run_for(15.0)
    assert arduplane.wait("GLOBAL_POSITION_INT").relative_alt / 1000.0 == pytest.approx(before + 10.0, abs=1.5)


@pytest.mark.parametrize("personality,efficiency", [("generic", 1.0), ("arduplane", 0.74)])
def test_given_a_30_degree_attitude_target_then_it_turns_at_efficiency_g_tan30_over_v(
        personality, efficiency, generic, arduplane):
    gcs = generic if personality == "generic" else arduplane
    steer(gcs, bank(30.0), 2.0)
    samples = steer(gcs, bank(30.0), 6.0)
    airspeed = gcs.wait("VFR_HUD").airspeed
    expected = math.degrees(efficiency * G * math.tan(math.radians(30.0)) / airspeed)
    assert turn_rate_deg_s(samples) == pytest.approx(expected, rel=0.10)
    assert math.degrees(samples[-1].roll) == pytest.approx(30.0, abs=0.5)


def test_given_the_throttle_ignore_bit_clear_and_thrust_0_then_the_motor_is_cut_and_height_is_lost(arduplane):
    before = arduplane.wait("GLOBAL_POSITION_INT").relative_alt / 1000.0
    steer(arduplane, bank(0.0, mask=0x86, thrust=0.0), 10.0)
    hud = arduplane.wait("VFR_HUD")
    assert hud.throttle == 0
    after = arduplane.wait("GLOBAL_POSITION_INT").relative_alt / 1000.0
    assert before - after > 20.0


@pytest.mark.parametrize("personality", ["generic", "arduplane"])
def test_given_setpoints_stop_then_after_the_timeout_it_loiters_around_the_guided_point(personality, generic,
                                                                                         arduplane):
    gcs = generic if personality == "generic" else arduplane
    assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, GUIDED) == M.MAV_RESULT_ACCEPTED  # a fresh guided point
    entry = gcs.wait("GLOBAL_POSITION_INT")  # the first position after the ACK: within 0.2 s of it
    setpoint = bank(-25.0) if personality == "arduplane" else yaw_rate(-0.15)
    steer(gcs, setpoint, 6.0)  # flies away from the entry point, turning left
    stopped = gcs.sim_time_s
    note = gcs.wait("STATUSTEXT", lambda m: "timeout" in m.text, timeout_s=5.0)
    assert "loitering" in note.text and gcs.sim_time_s - stopped <= 4.0
    gcs.run_for(50.0)
    track = gcs.collect("GLOBAL_POSITION_INT", 15.0)
    metres = 1.1132e-2
    dist = [math.hypot((m.lat - entry.lat) * metres, (m.lon - entry.lon) * metres * math.cos(math.radians(
        m.lat * 1e-7))) for m in track]
    assert all(70.0 < d < 90.0 for d in dist), dist
    headings = [m.hdg / 100.0 for m in track]
    assert sum(wrap_deg(b - a) for a, b in itertools.pairwise(headings)) > 150.0  # clockwise


def test_given_guided_change_heading_then_it_holds_the_course_until_cancelled(arduplane):
    gcs = arduplane
    entry = gcs.wait("GLOBAL_POSITION_INT")
    assert gcs.command_long(M.MAV_CMD_GUIDED_CHANGE_HEADING, 0, 360, 5) == M.MAV_RESULT_DENIED
    assert gcs.command_int(M.MAV_CMD_GUIDED_CHANGE_HEADING, 0, 90, 3) == M.MAV_RESULT_ACCEPTED
    gcs.run_for(40.0)
    for gpi in gcs.collect("GLOBAL_POSITION_INT", 5.0):
        assert wrap_deg(math.degrees(math.atan2(gpi.vy, gpi.vx)) - 90.0) == pytest.approx(0.0, abs=2.0)
    assert gcs.command_long(M.MAV_CMD_GUIDED_CHANGE_HEADING, 2) == M.MAV_RESULT_ACCEPTED
    gcs.run_for(25.0)
    gpi = gcs.wait("GLOBAL_POSITION_INT")  # heading back to the guided point (where GUIDED began)
    to_entry = math.degrees(math.atan2((entry.lon - gpi.lon) * math.cos(math.radians(gpi.lat * 1e-7)),
                                       entry.lat - gpi.lat))
    assert wrap_deg(math.degrees(math.atan2(gpi.vy, gpi.vx)) - to_entry) == pytest.approx(0.0, abs=15.0)


def test_given_guided_speed_and_altitude_changes_then_they_are_flown(generic):
    gcs = generic
    assert gcs.command_long(M.MAV_CMD_GUIDED_CHANGE_SPEED, 1, 20) == M.MAV_RESULT_DENIED  # ground speed
    assert gcs.command_long(M.MAV_CMD_GUIDED_CHANGE_SPEED, 0, 26) == M.MAV_RESULT_ACCEPTED
    assert gcs.command_int(M.MAV_CMD_GUIDED_CHANGE_ALTITUDE, 0, 0, 0, 0, z=140.0) == M.MAV_RESULT_ACCEPTED
    gcs.run_for(20.0)
    assert gcs.wait("VFR_HUD").airspeed == pytest.approx(26.0, abs=0.3)
    gcs.run_for(15.0)
    assert gcs.wait("GLOBAL_POSITION_INT").relative_alt / 1000.0 == pytest.approx(140.0, abs=2.0)
    assert gcs.command_int(M.MAV_CMD_GUIDED_CHANGE_ALTITUDE, 0, 0, 0, 0, z=100.0) == M.MAV_RESULT_ACCEPTED
    gcs.set_mode(LOITER)
    assert gcs.command_long(M.MAV_CMD_GUIDED_CHANGE_SPEED, 0, 22) == M.MAV_RESULT_FAILED  # not in GUIDED
    gcs.run_for(25.0)
    assert gcs.wait("VFR_HUD").airspeed == pytest.approx(22.0, abs=0.3)
