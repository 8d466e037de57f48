"""Decoders (wire units -> SI) and encoders (SI -> the output profiles' messages), no sockets.

Each encoder's message is packed to MAVLink 2 bytes and parsed back, so what is
asserted is what an autopilot would read.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.mavlink import encode, telemetry

TARGET = encode.Target(system=1, component=1)


def wire(msg):
    """``msg`` as the autopilot parses it."""
    buf = msg.pack(mavlink2.MAVLink(None, srcSystem=255, srcComponent=191))
    return mavlink2.MAVLink(None).decode(bytearray(buf))


def euler_from_quaternion(q):
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


# -- decoders -----------------------------------------------------------------------------


def test_global_position_int_decodes_to_si_units():
    msg = wire(mavlink2.MAVLink_global_position_int_message(
        123456, -353632621, 1491652374, 684000, 100250, 1500, -2000, 50, 9000
    ))
    pos = telemetry.decode(msg)
    assert pos.lat_deg == pytest.approx(-35.3632621, abs=1e-9)
    assert pos.lon_deg == pytest.approx(149.1652374, abs=1e-9)
    assert (pos.alt_amsl_m, pos.rel_alt_m) == (684.0, 100.25)
    assert (pos.vn_m_s, pos.ve_m_s, pos.vd_m_s) == (15.0, -20.0, 0.5)
    assert pos.heading_rad == pytest.approx(math.pi / 2)
    assert pos.time_boot_s == pytest.approx(123.456)
    assert pos.ground_speed_m_s == pytest.approx(25.0)
    assert pos.course_rad == pytest.approx(math.atan2(-20.0, 15.0))


def test_unknown_heading_is_none_and_bad_latitude_is_refused():
    unknown = mavlink2.MAVLink_global_position_int_message(0, 0, 0, 0, 0, 0, 0, 0, 65535)
    assert telemetry.decode(wire(unknown)).heading_rad is None
    bad = mavlink2.MAVLink_global_position_int_message(0, 950000000, 0, 0, 0, 0, 0, 0, 0)
    with pytest.raises(ValueError):
        telemetry.decode(wire(bad))


def test_attitude_decodes_and_nan_is_refused():
    att = telemetry.decode(wire(mavlink2.MAVLink_attitude_message(2000, 0.1, -0.2, 3.0, 0.01, 0.02, 0.3)))
    assert att.roll_rad == pytest.approx(0.1) and att.yaw_rad == pytest.approx(3.0)
    assert att.yawspeed_rad_s == pytest.approx(0.3) and att.time_boot_s == 2.0
    with pytest.raises(ValueError):
        telemetry.decode(wire(mavlink2.MAVLink_attitude_message(0, math.nan, 0, 0, 0, 0, 0)))


def test_heartbeat_home_ack_and_statustext():
    beat = telemetry.decode(wire(mavlink2.MAVLink_heartbeat_message(1, 3, 129, 15, 4, 3)))
    assert (beat.mav_type, beat.autopilot, beat.custom_mode, beat.armed) == (1, 3, 15, True)
    assert beat.mode_name == "GUIDED" and beat.is_autopilot_candidate
    gcs = telemetry.decode(wire(mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)))
    assert not gcs.is_autopilot_candidate
    home = telemetry.decode(wire(mavlink2.MAVLink_home_position_message(
        -353632621, 1491652374, 584000, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)))
    assert (home.lat_deg, home.alt_m) == (pytest.approx(-35.3632621), 584.0)
    ack = telemetry.decode(wire(mavlink2.MAVLink_command_ack_message(511, 2)))
    assert (ack.command, ack.accepted, ack.result_name) == (511, False, "DENIED")
    text = telemetry.decode(wire(mavlink2.MAVLink_statustext_message(6, b"Flight plan received")))
    assert text.text == "Flight plan received"


def test_vehicle_info_names_the_autopilot():
    assert telemetry.AutopilotKind.from_mav_autopilot(3) is telemetry.AutopilotKind.ARDUPILOT
    assert telemetry.AutopilotKind.from_mav_autopilot(12) is telemetry.AutopilotKind.PX4
    assert telemetry.AutopilotKind.from_mav_autopilot(0) is telemetry.AutopilotKind.GENERIC
    info = telemetry.VehicleInfo(system_id=1, component_id=1, autopilot=telemetry.AutopilotKind.ARDUPILOT, mav_type=1)
    assert info.is_fixed_wing and info.keeps_own_home


# -- encoders: the output profiles --------------------------------------------------------


def test_yaw_rate_profile_is_local_ned_frame_1_mask_0x5fb_with_z_down():
    msg = wire(encode.yaw_rate_setpoint(TARGET, time_boot_ms=10, yaw_rate_rad_s=-0.2, alt_above_origin_m=120.0))
    assert msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED"
    assert msg.coordinate_frame == 1 and msg.type_mask == 0x5FB
    assert msg.z == -120.0 and msg.yaw_rate == pytest.approx(-0.2)
    assert (msg.target_system, msg.target_component) == (1, 1)


@given(roll=st.floats(-1.2, 1.2), yaw=st.floats(-math.pi + 1e-6, math.pi - 1e-6))
def test_attitude_profile_carries_roll_and_current_yaw_only(roll, yaw):
    msg = wire(encode.attitude_setpoint(TARGET, time_boot_ms=10, roll_rad=roll, yaw_rad=yaw))
    assert msg.type_mask == 0xC6
    assert msg.type_mask & 0x40 and msg.type_mask & 0x80  # throttle ignored, ArduPlane reads roll
    assert msg.thrust > 0.0  # never a zero the autopilot might apply
    r, p, y = euler_from_quaternion(msg.q)
    assert r == pytest.approx(roll, abs=1e-5) and p == pytest.approx(0.0, abs=1e-5)
    assert math.remainder(y - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-5)


def test_altitude_only_global_target_and_change_commands():
    alt = wire(encode.altitude_setpoint(TARGET, time_boot_ms=0, alt_m=150.0))
    assert alt.coordinate_frame == 6 and alt.type_mask == 0xDFB and alt.alt == 150.0
    change = wire(encode.change_altitude_command(TARGET, 130.0))
    assert (change.command, change.frame, change.z) == (43001, 6, 130.0)
    speed = wire(encode.change_speed_command(TARGET, 24.0))
    assert (speed.command, speed.param1, speed.param2) == (43000, 0, 24.0)
    with pytest.raises(ValueError):
        encode.change_speed_command(TARGET, 0.0)


@pytest.mark.parametrize("course_rad, expected_deg", [
    (0.0, 0.0), (math.pi / 2, 90.0), (-math.pi / 2, 270.0), (2 * math.pi, 0.0),
    (-1e-12, 0.0), (math.radians(359.999999), 0.0), (7 * math.pi, 180.0),
])
def test_heading_profile_degrees_stay_in_0_360(course_rad, expected_deg):
    msg = wire(encode.change_heading_command(TARGET, course_rad, 3.0))
    assert msg.command == 43002 and msg.param1 == 0
    assert 0.0 <= msg.param2 < 360.0
    assert msg.param2 == pytest.approx(expected_deg, abs=1e-3)
    assert msg.param3 == 3.0


def test_heading_acceleration_is_floored_at_0_05():
    assert wire(encode.change_heading_command(TARGET, 1.0, 0.0)).param3 == pytest.approx(0.05)


def test_set_mode_interval_and_stream_requests():
    mode = wire(encode.set_mode_command(TARGET, 15))
    assert (mode.command, mode.param1, mode.param2) == (176, 1, 15)
    interval = wire(encode.message_interval_command(TARGET, 33, 20.0))
    assert (interval.command, interval.param1, interval.param2) == (511, 33, 50000)
    stream = wire(encode.request_data_stream(TARGET, 6, 10.0))
    assert (stream.req_stream_id, stream.req_message_rate, stream.start_stop) == (6, 10, 1)


def test_companion_heartbeat_is_an_onboard_controller():
    beat = wire(encode.heartbeat())
    assert beat.type == mavlink2.MAV_TYPE_ONBOARD_CONTROLLER and beat.autopilot == mavlink2.MAV_AUTOPILOT_INVALID


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_never_reaches_the_wire(bad):
    with pytest.raises(ValueError):
        encode.yaw_rate_setpoint(TARGET, time_boot_ms=0, yaw_rate_rad_s=bad, alt_above_origin_m=100)
    with pytest.raises(ValueError):
        encode.attitude_setpoint(TARGET, time_boot_ms=0, roll_rad=bad, yaw_rad=0.0)
    with pytest.raises(ValueError):
        encode.change_heading_command(TARGET, bad, 1.0)
    with pytest.raises(ValueError):
        encode.change_altitude_command(TARGET, bad)
