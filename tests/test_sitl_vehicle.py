"""The fake vehicle's MAVLink face without sockets: messages are packed by a client
encoder, decoded as the vehicle would receive them and handed to ``Autopilot.handle``;
time advances with ``Autopilot.step`` (50 Hz simulated). Fast, deterministic checks of
the corners the UDP tests do not reach."""

import math
import os

os.environ["MAVLINK20"] = "1"
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.core.geo import GeoPoint, geodetic_to_ne
from carrot_mav.core.modes import ArduPlaneMode as Mode
from sitl.autopilot import Autopilot
from sitl.localgeo import ne_to_latlon
from sitl.params import ParamStore, Tuning
from sitl.personality import ARDUPLANE, GENERIC
from sitl.telemetry import base_mode
from sitl.vehicle import Vehicle

FBWA, GUIDED, LOITER, MANUAL, RTL = Mode.FBWA, Mode.GUIDED, Mode.LOITER, Mode.MANUAL, Mode.RTL

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
_client = M.MAVLink(None, srcSystem=255, srcComponent=190)
_parser = M.MAVLink(None)


def wire(msg):
    return _parser.decode(bytearray(msg.pack(_client)))


def make(personality=GENERIC, **params):
    store = ParamStore({"SIM_TURN_EFF": personality.turn_efficiency, **params})
    vehicle = Vehicle(home=HOME, personality=personality, tuning=Tuning.from_params(store))
    ap = Autopilot(vehicle=vehicle, params=store, personality=personality, sysid=1)
    ap.add_link(0)
    return ap


def run(ap, seconds):
    out = []
    for _ in range(round(seconds / 0.02)):
        out.extend(ap.step())
    return out


def send(ap, msg):
    return [o.msg for o in ap.handle(wire(msg), 0)]


def command(ap, cmd, *p, use_int=False, frame=3, x=0, y=0, z=0.0):
    params = [*p, *([0.0] * (7 - len(p)))]
    if use_int:
        msg = M.MAVLink_command_int_message(1, 1, frame, cmd, 0, 0, *params[:4], x, y, z)
    else:
        msg = M.MAVLink_command_long_message(1, 1, cmd, 0, *params)
    acks = [m for m in send(ap, msg) if m.get_type() == "COMMAND_ACK"]
    return acks[0].result


def test_given_each_mode_then_base_mode_flags_are_those_arduplane_sends():
    ap = make()
    v = ap.vehicle
    expected = {MANUAL: 0x01 | 0x40 | 0x80, FBWA: 0x01 | 0x40 | 0x10 | 0x80, LOITER: 0x01 | 0x40 | 0x10 | 0x08 | 0x80}
    for mode, flags in expected.items():
        assert v.set_mode(mode)
        assert base_mode(v) == flags
    v.arm(False)
    assert not base_mode(v) & M.MAV_MODE_FLAG_SAFETY_ARMED


def test_given_setpoints_outside_guided_or_with_bad_values_then_nothing_changes():
    ap = make()
    v = ap.vehicle
    send(ap, M.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, 0x5FB, 0, 0, -150, 0, 0, 0, 0, 0, 0, 0, 0.3))
    assert v.yaw_rate_setpoint is None and v.alt_target_m == 100.0  # LOITER: ignored
    assert v.set_mode(GUIDED)
    send(ap, M.MAVLink_set_attitude_target_message(0, 1, 1, 0xC6, [math.nan, 0, 0, 0], 0, 0, 0, 0))
    send(ap, M.MAVLink_set_attitude_target_message(0, 1, 1, 0xC6, [0, 0, 0, 0], 0, 0, 0, 0))
    send(ap, M.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, 0x5FB, 0, 0, math.inf, 0, 0, 0, 0, 0, 0,
                                                             0, math.nan))
    assert v.attitude_setpoint is None and v.yaw_rate_setpoint is None and v.alt_target_m == 100.0
    for cmd in (M.MAV_CMD_GUIDED_CHANGE_HEADING, M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_SET_MESSAGE_INTERVAL,
                M.MAV_CMD_DO_SET_MODE, M.MAV_CMD_DO_SET_MISSION_CURRENT, M.MAV_CMD_REQUEST_MESSAGE):
        assert command(ap, cmd, math.nan, math.nan, math.nan) in (M.MAV_RESULT_DENIED, M.MAV_RESULT_FAILED)
    run(ap, 1.0)
    assert all(math.isfinite(x) for x in (v.state.north_m, v.state.east_m, v.state.alt_m, v.state.heading_rad))


def test_given_global_int_and_pitch_forcing_then_altitude_follows_as_arduplane_reads_them():
    ap = make(ARDUPLANE)
    v = ap.vehicle
    v.set_mode(GUIDED)
    send(ap, M.MAVLink_set_position_target_global_int_message(0, 1, 1, 6, 0xFF8, 0, 0, 130.0, 0, 0, 0, 0, 0, 0, 0, 0))
    assert v.alt_target_m == 130.0
    send(ap, M.MAVLink_set_position_target_global_int_message(0, 1, 1, 5, 0xFF8, 0, 0, 584.0 + 90.0, 0, 0, 0, 0, 0,
                                                              0, 0, 0))
    assert v.alt_target_m == 90.0
    pitch = math.radians(10.0)
    q = [math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0]
    before = v.state.alt_m
    for _ in range(100):  # 0x80 clear: pitch is forced from the quaternion too
        send(ap, M.MAVLink_set_attitude_target_message(0, 1, 1, 0x47, q, 0, 0, 0, 0))
        run(ap, 0.02)
    assert v.state.alt_m - before > 2.0  # climbing at ~V sin(10 deg), not descending to 90 m


def test_given_a_forced_disarm_in_the_air_then_the_motor_stops_and_it_comes_down():
    ap = make()
    assert command(ap, M.MAV_CMD_COMPONENT_ARM_DISARM, 0) == M.MAV_RESULT_FAILED
    assert command(ap, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196) == M.MAV_RESULT_ACCEPTED
    run(ap, 10.0)
    assert ap.vehicle.state.alt_m < 80.0 and ap.vehicle.throttle == 0.0


def test_given_rtl_then_it_loiters_round_home_at_the_rtl_altitude_and_ccw_when_the_radius_is_negative():
    ap = make(WP_LOITER_RAD=-80.0, RTL_ALTITUDE=120.0)
    v = ap.vehicle
    v.set_mode(FBWA)
    run(ap, 30.0)
    v.set_mode(RTL)
    run(ap, 90.0)
    dist, turns = [], 0.0
    for _ in range(20):
        run(ap, 0.5)
        dist.append(math.hypot(v.state.north_m, v.state.east_m))
        turns += v.state.turn_rate_rad_s
    assert all(abs(d - 80.0) < 3.0 for d in dist)
    assert turns < 0.0 and abs(v.state.alt_m - 120.0) < 1.0


def test_given_request_data_stream_then_groups_change_rate_and_stop():
    ap = make()
    send(ap, M.MAVLink_request_data_stream_message(1, 1, M.MAV_DATA_STREAM_POSITION, 10, 1))
    counts = {}
    for o in run(ap, 2.0):
        counts[o.msg.get_type()] = counts.get(o.msg.get_type(), 0) + 1
    assert 19 <= counts["GLOBAL_POSITION_INT"] <= 21 and counts["ATTITUDE"] <= 3
    send(ap, M.MAVLink_request_data_stream_message(1, 1, M.MAV_DATA_STREAM_ALL, 0, 0))
    types = {o.msg.get_type() for o in run(ap, 3.0)}
    assert "GLOBAL_POSITION_INT" not in types and "HEARTBEAT" in types


def test_given_messages_for_another_system_then_they_are_ignored():
    ap = make()
    msg = M.MAVLink_command_long_message(2, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, GUIDED, 0, 0, 0, 0, 0)
    assert send(ap, msg) == [] and ap.vehicle.mode == LOITER
    msg = M.MAVLink_command_long_message(1, 0, M.MAV_CMD_DO_SET_MODE, 0, 1, GUIDED, 0, 0, 0, 0, 0)
    assert send(ap, msg) and ap.vehicle.mode == GUIDED


def test_given_a_parameter_set_then_the_vehicle_uses_it_at_once():
    ap = make()
    replies = send(ap, M.MAVLink_param_set_message(1, 1, b"ROLL_LIMIT_DEG", 20.0, M.MAV_PARAM_TYPE_REAL32))
    assert replies[0].param_value == 20.0 and math.isclose(ap.vehicle.tuning.bank_limit_rad, math.radians(20))
    assert send(ap, M.MAVLink_param_set_message(1, 1, b"NO_SUCH", 1.0, M.MAV_PARAM_TYPE_REAL32)) == []
    ap.vehicle.set_mode(GUIDED)
    for _ in range(150):
        send(ap, M.MAVLink_set_attitude_target_message(0, 1, 1, 0xC6, [math.cos(0.4), math.sin(0.4), 0, 0], 0, 0, 0,
                                                       0))
        run(ap, 0.02)
    assert abs(math.degrees(ap.vehicle.state.bank_rad)) <= 20.0 + 1e-6


@settings(max_examples=60, deadline=None)
@given(st.floats(-80.0, 80.0), st.floats(-180.0, 180.0), st.floats(-20000.0, 20000.0),
       st.floats(-20000.0, 20000.0))
def test_property_fast_local_to_geodetic_inverts_geodetic_to_ne(lat0, lon0, north, east):
    origin = GeoPoint(lat_deg=lat0, lon_deg=lon0, alt_m=100.0)
    lat, lon = ne_to_latlon(north, east, origin, origin.alt_m)
    n, e = geodetic_to_ne(lat, lon, origin)
    assert abs(float(n) - north) < 1e-3 and abs(float(e) - east) < 1e-3


def test_given_gps_noise_then_positions_scatter_by_sigma_and_the_seed_repeats_them():
    def positions(seed):
        store = ParamStore({"SIM_GPS_NOISE": 5.0})
        vehicle = Vehicle(home=HOME, personality=GENERIC, tuning=Tuning.from_params(store))
        ap = Autopilot(vehicle=vehicle, params=store, personality=GENERIC, sysid=1, seed=seed)
        out = []
        for _ in range(200):
            vehicle.step()
            gpi = ap.encoder.global_position_int()
            n, e = geodetic_to_ne(gpi.lat * 1e-7, gpi.lon * 1e-7, HOME)
            out.append((float(n) - vehicle.state.north_m, float(e) - vehicle.state.east_m))
        return out

    first = positions(3)
    assert first == positions(3) and first != positions(4)
    sigma = math.sqrt(sum(n * n + e * e for n, e in first) / (2 * len(first)))
    assert 3.5 < sigma < 6.5


def _square():
    from carrot_mav.core.geo import ne_to_geodetic
    from carrot_mav.core.mission import MissionItem

    items = [MissionItem(seq=0, frame=0, command=16, lat_deg=HOME.lat_deg, lon_deg=HOME.lon_deg, alt_m=584.0)]
    for seq, (n, e) in enumerate([(400.0, 0.0), (400.0, 400.0), (0.0, 400.0)], start=1):
        lat, lon = ne_to_geodetic(n, e, HOME)
        items.append(MissionItem(seq=seq, frame=3, command=16, lat_deg=float(lat), lon_deg=float(lon), alt_m=100.0))
    return items


def test_given_auto_when_the_current_item_is_set_or_the_mission_replaced_then_it_flies_on_from_where_it_is():
    AUTO = Mode.AUTO

    ap = make()
    ap.mission._store(_square())
    ap._sync_mission()
    v = ap.vehicle
    assert v.set_mode(AUTO)
    run(ap, 5.0)
    assert v.runner.current_seq == 1
    assert command(ap, M.MAV_CMD_DO_SET_MISSION_CURRENT, 3) == M.MAV_RESULT_ACCEPTED
    run(ap, 0.1)
    assert v.runner.current_seq == 3
    target = v.runner.leg.line.end
    assert math.hypot(target.north_m, target.east_m - 400.0) < 1.0
    start = v.runner.leg.line.start
    assert math.hypot(start.north_m - v.state.north_m, start.east_m - v.state.east_m) < 5.0
    ap.mission._store(_square()[:3])
    ap._sync_mission()
    run(ap, 0.1)
    assert v.runner.current_seq == 1 and v.mode == AUTO
