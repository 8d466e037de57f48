"""The fake vehicle over loopback UDP: identity, telemetry rates, commands, parameters,
link robustness and signing. Each test runs against a real ``python -m sitl`` process
(speed-up 20, bounded by --duration-s); rates are measured in simulated time."""

import hashlib
import itertools
import math
import random

import pytest

from tests.sitl_helpers import FBWA, GUIDED, LOITER, Gcs, M, running_sitl


@pytest.fixture(scope="module")
def generic_vehicle():
    with running_sitl(personality="generic") as (gcs, _proc):
        yield gcs


@pytest.fixture(scope="module")
def arduplane_vehicle():
    with running_sitl(personality="arduplane") as (gcs, _proc):
        yield gcs


@pytest.fixture
def generic(generic_vehicle):
    generic_vehicle.flush()  # what queued up while another vehicle was being tested
    return generic_vehicle


@pytest.fixture
def arduplane(arduplane_vehicle):
    arduplane_vehicle.flush()
    return arduplane_vehicle


def test_given_each_personality_then_heartbeat_says_armed_fixed_wing_in_loiter_at_1_hz(generic, arduplane):
    for gcs, autopilot in ((generic, M.MAV_AUTOPILOT_GENERIC), (arduplane, M.MAV_AUTOPILOT_ARDUPILOTMEGA)):
        hb = gcs.wait("HEARTBEAT")
        assert hb.get_msgbuf()[0] == 0xFD  # MAVLink 2
        assert (hb.get_srcSystem(), hb.get_srcComponent()) == (1, 1)
        assert hb.type == M.MAV_TYPE_FIXED_WING and hb.autopilot == autopilot
        assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
        assert hb.base_mode & M.MAV_MODE_FLAG_GUIDED_ENABLED
        assert hb.custom_mode == LOITER and hb.system_status == M.MAV_STATE_ACTIVE
        beats = gcs.collect("HEARTBEAT", 10.0)
        assert 9 <= len(beats) <= 11


def test_given_a_fresh_vehicle_then_it_flies_100_m_above_home_around_an_80_m_loiter(generic):
    home = generic.wait("HOME_POSITION")
    samples = generic.collect("GLOBAL_POSITION_INT", 8.0)
    assert samples
    for gpi in samples:
        assert abs(gpi.relative_alt / 1000.0 - 100.0) < 1.0
        assert abs(gpi.alt - home.altitude - gpi.relative_alt) < 2
        speed = math.hypot(gpi.vx, gpi.vy) / 100.0
        assert 20.0 < speed < 24.0
        assert abs(gpi.lat - home.latitude) < 2e-3 * 1e7 and abs(gpi.lon - home.longitude) < 2e-3 * 1e7


def test_given_20_hz_requested_then_20_hz_of_global_position_int_in_simulated_time(generic):
    assert generic.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 20.0) == M.MAV_RESULT_ACCEPTED
    generic.run_for(0.5)
    samples = generic.collect("GLOBAL_POSITION_INT", 10.0)
    times = [m.time_boot_ms for m in samples]
    rate = (len(times) - 1) / ((times[-1] - times[0]) / 1000.0)
    assert 18.0 <= rate <= 22.0, rate
    assert all(b > a for a, b in itertools.pairwise(times))
    interval = generic.command_long(M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT)
    assert interval == M.MAV_RESULT_ACCEPTED
    assert generic.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 1.0) == M.MAV_RESULT_ACCEPTED


def test_given_rates_above_the_cap_then_arduplane_denies_above_40_hz_and_generic_above_50(generic, arduplane):
    gpi = M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    assert arduplane.set_rate(gpi, 40.0) == M.MAV_RESULT_ACCEPTED
    assert arduplane.set_rate(gpi, 50.0) == M.MAV_RESULT_DENIED
    arduplane.wait("STATUSTEXT", lambda m: "refused" in m.text)
    assert generic.set_rate(gpi, 50.0) == M.MAV_RESULT_ACCEPTED
    assert generic.set_rate(gpi, 60.0) == M.MAV_RESULT_DENIED
    for gcs in (generic, arduplane):
        assert gcs.set_rate(gpi, 1.0) == M.MAV_RESULT_ACCEPTED


def test_given_request_message_then_autopilot_version_has_honest_capabilities(generic, arduplane):
    required = (M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | M.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT)
    local_ned = M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    for gcs, has_local_ned in ((generic, True), (arduplane, False)):
        assert gcs.command_long(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == M.MAV_RESULT_ACCEPTED
        version = gcs.wait("AUTOPILOT_VERSION")
        assert version.capabilities & required == required
        assert bool(version.capabilities & local_ned) == has_local_ned
        assert not version.capabilities & M.MAV_PROTOCOL_CAPABILITY_FTP
        assert gcs.command_long(M.MAV_CMD_REQUEST_MESSAGE, 9999) == M.MAV_RESULT_DENIED


def test_given_commands_then_acks_as_arduplane_gives_them(arduplane):
    gcs = arduplane
    assert gcs.command_long(M.MAV_CMD_NAV_TAKEOFF) == M.MAV_RESULT_UNSUPPORTED
    assert gcs.command_long(M.MAV_CMD_DO_REPOSITION, -1, 1, 0, 0, -35.36, 149.16, 100) == M.MAV_RESULT_UNSUPPORTED
    assert gcs.command_long(M.MAV_CMD_GUIDED_CHANGE_HEADING, 0, 90, 5) == M.MAV_RESULT_FAILED  # not in GUIDED
    assert gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 0) == M.MAV_RESULT_FAILED  # flying
    assert gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, 13) == M.MAV_RESULT_FAILED  # TAKEOFF is not flown here
    assert gcs.command_long(M.MAV_CMD_DO_CHANGE_SPEED, 0, 25, -1) == M.MAV_RESULT_ACCEPTED
    assert gcs.command_long(M.MAV_CMD_DO_CHANGE_SPEED, 0, 99, -1) == M.MAV_RESULT_DENIED
    gcs.wait("VFR_HUD", lambda m: abs(m.airspeed - 25.0) < 0.5, timeout_s=5.0)
    gcs.conn.mav.set_mode_send(1, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, FBWA)
    ack = gcs.wait("COMMAND_ACK", lambda m: m.command == M.MAVLINK_MSG_ID_SET_MODE)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    gcs.wait("HEARTBEAT", lambda m: m.custom_mode == FBWA)
    lat, lon = gcs.wait("GLOBAL_POSITION_INT").lat, gcs.wait("GLOBAL_POSITION_INT").lon
    target = (lat + 30000, lon)  # about 330 m north
    result = gcs.command_int(M.MAV_CMD_DO_REPOSITION, -1, M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, 0,
                             x=target[0], y=target[1], z=120.0)
    assert result == M.MAV_RESULT_ACCEPTED
    gcs.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED)
    gcs.run_for(45.0)
    around = [_metres(m.lat - target[0], m.lon - target[1], m.lat) for m in gcs.collect("GLOBAL_POSITION_INT", 15.0)]
    assert around and all(65.0 < d < 95.0 for d in around), around
    assert gcs.command_long(M.MAV_CMD_DO_CHANGE_SPEED, 0, 22, -1) == M.MAV_RESULT_ACCEPTED
    gcs.set_mode(LOITER)


def _metres(dlat_e7, dlon_e7, lat_e7):
    return math.hypot(dlat_e7 * 1.1132e-2, dlon_e7 * 1.1132e-2 * math.cos(math.radians(lat_e7 * 1e-7)))


def test_given_the_parameter_protocol_then_list_read_and_set_work_and_bad_values_are_refused(generic):
    gcs = generic
    gcs.conn.mav.param_request_list_send(1, 1)
    first = gcs.wait("PARAM_VALUE")
    names = {first.param_id}
    while len(names) < first.param_count:
        names.add(gcs.wait("PARAM_VALUE").param_id)
    assert {"SIM_WIND_SPD", "SIM_WIND_DIR", "AIRSPEED_CRUISE", "ROLL_LIMIT_DEG", "WP_LOITER_RAD",
            "GUID_TIMEOUT", "SYSID_THISMAV"} <= names
    gcs.conn.mav.param_request_read_send(1, 1, b"ROLL_LIMIT_DEG", -1)
    assert gcs.wait("PARAM_VALUE", lambda m: m.param_id == "ROLL_LIMIT_DEG").param_value == 45.0
    assert gcs.param_set("WP_LOITER_RAD", 100.0).param_value == 100.0
    assert gcs.param_set("ROLL_LIMIT_DEG", 500.0).param_value == 45.0  # out of range: unchanged
    assert gcs.param_set("WP_LOITER_RAD", 80.0).param_value == 80.0


def test_given_a_wind_set_through_param_set_then_the_track_bends_downwind(generic):
    gcs = generic
    gcs.set_mode(FBWA)  # wings level: holds its heading
    gcs.run_for(3.0)
    calm = gcs.wait("GLOBAL_POSITION_INT")
    heading = math.radians(calm.hdg / 100.0)
    course = math.atan2(calm.vy, calm.vx)
    assert abs(math.remainder(course - heading, 2 * math.pi)) < math.radians(1.0)
    gcs.param_set("SIM_WIND_DIR", math.degrees(heading) - 90.0)  # from the left
    gcs.param_set("SIM_WIND_SPD", 10.0)
    gcs.run_for(1.0)
    windy = gcs.collect("GLOBAL_POSITION_INT", 5.0)
    drift = [math.remainder(math.atan2(m.vy, m.vx) - math.radians(m.hdg / 100.0), 2 * math.pi) for m in windy]
    expected = math.atan2(10.0, 22.0)
    assert all(abs(d - expected) < math.radians(3.0) for d in drift), [math.degrees(d) for d in drift]
    gcs.param_set("SIM_WIND_SPD", 0.0)
    gcs.set_mode(LOITER)


def _frame(msg, source=(255, 190)):
    mav = M.MAVLink(None, srcSystem=source[0], srcComponent=source[1])
    return bytes(msg.pack(mav))


def test_given_garbage_corrupt_and_truncated_frames_then_the_vehicle_counts_them_and_keeps_answering():
    rng = random.Random(7)
    with running_sitl(personality="generic") as (gcs, proc):
        ping = M.MAVLink_command_long_message(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                                              M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        good = _frame(ping)
        bad = []
        for i in range(40):
            bad.append(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))))
            corrupt = bytearray(good)
            corrupt[12 + i % 20] ^= 0x5A
            bad.append(bytes(corrupt))
            bad.append(good[: rng.randrange(3, len(good) - 1)])
        for datagram in bad:
            gcs.conn.write(datagram)
        gcs.conn.write(b"\x00\x01junk" + good)  # garbage then a good frame in one datagram
        gcs.wait("AUTOPILOT_VERSION", timeout_s=5.0)
        status = gcs.wait("SYS_STATUS", lambda m: m.errors_comm >= len(bad), timeout_s=10.0)
        assert status.errors_comm <= len(bad) + 1
        gcs.wait("STATUSTEXT", lambda m: "malformed" in m.text, timeout_s=10.0)
        assert proc.proc.poll() is None


def test_given_a_signing_key_then_only_correctly_signed_commands_are_obeyed(tmp_path):
    key_file = tmp_path / "passphrase.txt"
    key_file.write_text("correct horse battery staple\n")
    key = hashlib.sha256(b"correct horse battery staple").digest()
    with running_sitl("--signing-key-file", str(key_file), personality="arduplane") as (gcs, _proc):
        hb = gcs.wait("HEARTBEAT")
        assert hb.get_msgbuf()[2] & M.MAVLINK_IFLAG_SIGNED  # signed by the vehicle
        gcs.conn.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, FBWA, 0, 0, 0, 0, 0)
        with pytest.raises(AssertionError):
            gcs.wait("COMMAND_ACK", timeout_s=1.0)
        gcs.conn.setup_signing(hashlib.sha256(b"wrong").digest(), sign_outgoing=True,
                               allow_unsigned_callback=lambda mav, msg_id: True)
        gcs.conn.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, FBWA, 0, 0, 0, 0, 0)
        assert gcs.wait("SYS_STATUS", lambda m: m.errors_count1 >= 2, timeout_s=5.0)
        gcs.conn.setup_signing(key, sign_outgoing=True)
        assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, 1, FBWA) == M.MAV_RESULT_ACCEPTED
        gcs.wait("HEARTBEAT", lambda m: m.custom_mode == FBWA)


def test_given_two_endpoints_then_both_get_telemetry_and_each_its_own_rates():
    second = Gcs()
    try:
        with running_sitl("--endpoint", f"udpout:127.0.0.1:{second.port}") as (gcs, _proc):
            second.wait("HEARTBEAT", timeout_s=5.0)
            assert second.set_rate(M.MAVLINK_MSG_ID_ATTITUDE, 10.0) == M.MAV_RESULT_ACCEPTED
            fast = second.collect("ATTITUDE", 5.0)
            slow = gcs.collect("ATTITUDE", 5.0)
            assert len(fast) >= 40 and len(slow) <= 7
    finally:
        second.close()
