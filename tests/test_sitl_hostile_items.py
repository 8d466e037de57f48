"""The fake vehicle never dies of its input (issue 11, items 8-10), each case written as the
attack: NaN in a mission item, huge finite values in items, commands and setpoints,
telemetry that cannot be built or packed, MISSION_CLEAR_ALL while AUTO flies the mission.

Most cases run in memory: messages are packed by a client, decoded as the vehicle would
receive them and handed to ``Autopilot.handle``; time advances with ``Autopilot.step``, and
every message the vehicle produces is packed to prove it could go on the wire. The last
case attacks a real ``python -m sitl`` process over UDP."""

import math
import os
import random
from dataclasses import replace

os.environ["MAVLINK20"] = "1"
import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.core.geo import GeoPoint, ne_to_geodetic
from carrot_mav.core.mission import Cmd, MissionItem
from carrot_mav.core.modes import ArduPlaneMode as Mode
from sitl.autopilot import Autopilot
from sitl.params import ParamStore, Tuning
from sitl.personality import ARDUPLANE, GENERIC
from sitl.server import SitlServer
from sitl.vehicle import ALT_TARGET_MAX_M, ALT_TARGET_MIN_M, Vehicle
from tests.sitl_helpers import Gcs, encode_item, running_sitl

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
PERSONALITIES = pytest.mark.parametrize("personality", [GENERIC, ARDUPLANE], ids=["generic", "arduplane"])
_client = M.MAVLink(None, srcSystem=255, srcComponent=190)
_parser = M.MAVLink(None)
_vehicle_side = M.MAVLink(None, srcSystem=1, srcComponent=1)


def make(personality=GENERIC):
    store = ParamStore({"SIM_TURN_EFF": personality.turn_efficiency})
    vehicle = Vehicle(home=HOME, personality=personality, tuning=Tuning.from_params(store))
    ap = Autopilot(vehicle=vehicle, params=store, personality=personality, sysid=1)
    ap.add_link(0)
    return ap


def send(ap, msg):
    return [o.msg for o in ap.handle(_parser.decode(bytearray(msg.pack(_client))), 0)]


def run(ap, seconds):
    """Step ``seconds`` of simulated time; every message produced, each proved packable."""
    out = []
    for _ in range(round(seconds / 0.02)):
        out.extend(o.msg for o in ap.step())
    for msg in out:
        msg.pack(_vehicle_side)  # raises if a field does not fit its wire type
    return out


def kinds(messages, kind):
    return [m for m in messages if m.get_type() == kind]


def texts(messages):
    return [m.text for m in kinds(messages, "STATUSTEXT")]


def item(seq, command=Cmd.NAV_WAYPOINT, north=0.0, east=0.0, alt=100.0, params=(0.0, 0.0, 0.0, 0.0), frame=None):
    """A mission item at (north, east) of home [m]; frame 3, or 2 for commands without a position."""
    lat, lon = ne_to_geodetic(north, east, HOME)
    positioned = command < 100
    frame = (3 if positioned else 2) if frame is None else frame
    return MissionItem(seq=seq, frame=frame, command=command, param1=params[0], param2=params[1], param3=params[2],
                       param4=params[3], lat_deg=float(lat) if positioned else 0.0,
                       lon_deg=float(lon) if positioned else 0.0, alt_m=alt if positioned else 0.0)


def square(*extra, first=()):
    """Home, ``first``, a 400 m square's three corners, ``extra``, then DO_JUMP back to 1 once."""
    corners = [item(0, north=400.0), item(0, north=400.0, east=400.0), item(0, east=400.0)]
    body = [*first, *corners, *extra, item(0, Cmd.DO_JUMP, params=(1.0, 1.0, 0.0, 0.0))]
    return [item(0), *(replace(it, seq=seq) for seq, it in enumerate(body, start=1))]


def upload(ap, items, *, use_int=True):
    """Upload ``items``; the result of the MISSION_ACK that ends it."""
    replies = send(ap, M.MAVLink_mission_count_message(1, 1, len(items), 0))
    for it in items:
        replies = send(ap, encode_item(it, (1, 1), use_int))
        acks = kinds(replies, "MISSION_ACK")
        if acks:
            return acks[0].type
    raise AssertionError("upload did not end")


def stored_commands(ap):
    return [it.command for it in ap.mission.items[1:]]


# ---- 8: NaN in a mission item ------------------------------------------------------------
NAN_ITEMS = {
    "waypoint altitude": (item(9, alt=math.nan, north=200.0), M.MAV_MISSION_INVALID_PARAM7),
    "waypoint acceptance radius": (item(9, north=200.0, params=(0.0, math.nan, 0.0, 0.0)),
                                   M.MAV_MISSION_INVALID_PARAM2),
    "do_jump target": (item(9, Cmd.DO_JUMP, params=(math.nan, 1.0, 0.0, 0.0)), M.MAV_MISSION_INVALID_PARAM1),
    "do_jump repeats": (item(9, Cmd.DO_JUMP, params=(1.0, math.nan, 0.0, 0.0)), M.MAV_MISSION_INVALID_PARAM2),
    "loiter radius": (item(9, Cmd.NAV_LOITER_TURNS, north=200.0, params=(2.0, 0.0, math.nan, 0.0)),
                      M.MAV_MISSION_INVALID_PARAM3),
    "loiter turns": (item(9, Cmd.NAV_LOITER_TURNS, north=200.0, params=(math.nan, 0.0, 80.0, 0.0)),
                     M.MAV_MISSION_INVALID_PARAM1),
    "loiter-to-alt altitude": (item(9, Cmd.NAV_LOITER_TO_ALT, north=200.0, alt=math.nan),
                               M.MAV_MISSION_INVALID_PARAM7),
    "speed": (item(9, Cmd.DO_CHANGE_SPEED, params=(0.0, math.nan, -1.0, 0.0)), M.MAV_MISSION_INVALID_PARAM2),
    "waypoint latitude": (replace(item(9, north=200.0), lat_deg=math.nan), M.MAV_MISSION_INVALID_PARAM5_X),
    "waypoint longitude": (replace(item(9, north=200.0), lon_deg=math.nan), M.MAV_MISSION_INVALID_PARAM6_Y),
}


@PERSONALITIES
@pytest.mark.parametrize("case", sorted(NAN_ITEMS))
def test_given_nan_in_an_item_param_that_matters_when_uploaded_then_it_is_refused_by_name_and_the_old_mission_flies(
        personality, case):
    ap = make(personality)
    assert upload(ap, square()) == M.MAV_MISSION_ACCEPTED
    old = stored_commands(ap)
    bad, result = NAN_ITEMS[case]
    use_int = case not in ("waypoint latitude", "waypoint longitude")  # an int32 cannot carry NaN
    assert upload(ap, square(bad), use_int=use_int) == result
    assert stored_commands(ap) == old
    assert ap.vehicle.set_mode(Mode.AUTO)
    out = run(ap, 60.0)
    assert len(kinds(out, "MISSION_ITEM_REACHED")) >= 1 and ap.vehicle.mode == Mode.AUTO


@PERSONALITIES
def test_given_nan_yaw_in_a_waypoint_then_it_is_accepted_as_arduplane_accepts_it_and_auto_flies_it(personality):
    ap = make(personality)
    yaw_unset = item(9, north=200.0, params=(0.0, 0.0, 0.0, math.nan))
    assert upload(ap, square(yaw_unset)) == M.MAV_MISSION_ACCEPTED
    assert ap.vehicle.set_mode(Mode.AUTO)
    out = run(ap, 150.0)
    assert 4 in [m.seq for m in kinds(out, "MISSION_ITEM_REACHED")]


# ---- 9: huge finite values ---------------------------------------------------------------
@PERSONALITIES
@pytest.mark.parametrize("speed", [3e38, 1e30])
def test_given_a_mission_speed_of_huge_size_when_auto_then_the_airspeed_target_is_clamped_and_telemetry_flows(
        personality, speed):
    ap = make(personality)
    ap.schedule(0).set_interval(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0.1, 0.0)
    assert upload(ap, square(item(9, Cmd.DO_CHANGE_SPEED, params=(0.0, speed, -1.0, 0.0)))) == M.MAV_MISSION_ACCEPTED
    assert ap.vehicle.set_mode(Mode.AUTO)
    out = run(ap, 200.0)
    assert ap.vehicle.airspeed_target_m_s == ap.vehicle.tuning.airspeed_max_m_s
    positions = kinds(out, "GLOBAL_POSITION_INT")
    assert len(positions) >= 0.95 * 200.0 / 0.1 and positions[-1].time_boot_ms >= 199_000
    assert ap.stats.unsent == 0


@PERSONALITIES
@pytest.mark.parametrize("speed", [3e38, 1e30])
def test_given_do_change_speed_commands_of_huge_size_then_they_are_denied_and_the_speed_is_unchanged(
        personality, speed):
    ap = make(personality)
    before = ap.vehicle.airspeed_target_m_s
    for kind in (0.0, 1.0):
        msg = M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_CHANGE_SPEED, 0, kind, speed, -1.0, 0, 0, 0, 0)
        assert kinds(send(ap, msg), "COMMAND_ACK")[0].result == M.MAV_RESULT_DENIED
    run(ap, 5.0)
    assert ap.vehicle.airspeed_target_m_s == before


def test_given_two_frame_7_offsets_of_minus_3e38_on_arduplane_then_the_alt_target_is_clamped_and_every_message_packs():
    ap = make(ARDUPLANE)
    ap.schedule(0).set_interval(M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT, 0.1, 0.0)
    assert ap.vehicle.set_mode(Mode.GUIDED)
    notes = []
    for _ in range(2):
        msg = M.MAVLink_set_position_target_local_ned_message(0, 1, 1, M.MAV_FRAME_LOCAL_OFFSET_NED, 0xFFB,
                                                              0, 0, -3e38, 0, 0, 0, 0, 0, 0, 0, 0)
        notes += texts(send(ap, msg))
    assert ap.vehicle.alt_target_m == ALT_TARGET_MAX_M
    assert notes[-1] == f"Change alt to {ALT_TARGET_MAX_M:.1f}"
    out = run(ap, 30.0)
    navs = kinds(out, "NAV_CONTROLLER_OUTPUT")
    assert len(navs) >= 290 and all(math.isfinite(n.alt_error) for n in navs)
    assert ap.vehicle.state.alt_m > 150.0 and ap.stats.unsent == 0  # climbing toward the clamped target


@PERSONALITIES
def test_given_guided_altitudes_of_huge_size_then_every_target_is_clamped_to_the_airframe(personality):
    ap = make(personality)
    v = ap.vehicle
    assert v.set_mode(Mode.GUIDED)
    lat, lon = (round(c * 1e7) for c in ne_to_geodetic(100.0, 100.0, HOME))
    attacks = [
        (M.MAVLink_command_long_message(1, 1, M.MAV_CMD_GUIDED_CHANGE_ALTITUDE, 0, 0, 0, 0, 0, 0, 0, 3e38),
         ALT_TARGET_MAX_M),
        (M.MAVLink_set_position_target_global_int_message(0, 1, 1, 6, 0xFF8, 0, 0, -3e38, 0, 0, 0, 0, 0, 0, 0, 0),
         ALT_TARGET_MIN_M),
        (M.MAVLink_command_int_message(1, 1, 6, M.MAV_CMD_DO_REPOSITION, 0, 0, -1, 0, 0, math.nan, lat, lon, 3e38),
         ALT_TARGET_MAX_M),
    ]
    for msg, expected in attacks:
        send(ap, msg)
        assert v.alt_target_m == expected, msg.get_type()
        run(ap, 2.0)
    assert all(math.isfinite(x) for x in (v.state.alt_m, v.state.climb_rate_m_s)) and ap.stats.unsent == 0


def test_given_huge_finite_values_in_the_params_of_every_flown_command_then_auto_flies_on_and_every_message_packs():
    rng = random.Random(9)
    commands = [Cmd.NAV_WAYPOINT, Cmd.NAV_LOITER_UNLIM, Cmd.NAV_LOITER_TURNS, Cmd.NAV_LOITER_TIME,
                Cmd.NAV_LOITER_TO_ALT, Cmd.NAV_SPLINE_WAYPOINT, Cmd.NAV_RETURN_TO_LAUNCH, Cmd.NAV_LAND,
                Cmd.NAV_TAKEOFF, Cmd.NAV_CONTINUE_AND_CHANGE_ALT, Cmd.DO_JUMP, Cmd.DO_CHANGE_SPEED]
    for command in commands:
        for personality in (GENERIC, ARDUPLANE):
            params = [1.0, 1.0, 0.0, 0.0]
            params[rng.randrange(4)] = rng.choice([3.4e38, -3.4e38, 1e30, -1e30])
            ap = make(personality)
            assert upload(ap, square(item(9, command, north=300.0, params=tuple(params)))) == M.MAV_MISSION_ACCEPTED
            assert ap.vehicle.set_mode(Mode.AUTO)
            run(ap, 40.0)
            s = ap.vehicle.state
            assert all(math.isfinite(x) for x in (s.north_m, s.east_m, s.alt_m, s.heading_rad, s.airspeed_m_s))
            assert ap.stats.unsent == 0, (command, params)


@PERSONALITIES
def test_given_a_mission_altitude_beyond_83_km_then_the_item_is_refused_as_param7(personality):
    ap = make(personality)
    for alt in (3e38, -1e30, 83_000.0):
        assert upload(ap, square(item(9, north=200.0, alt=alt))) == M.MAV_MISSION_INVALID_PARAM7
    assert upload(ap, square(item(9, north=200.0, alt=82_999.0))) == M.MAV_MISSION_ACCEPTED


def test_given_a_telemetry_message_that_cannot_be_built_then_it_is_counted_and_the_other_streams_keep_flowing():
    ap = make()
    ap.schedule(0).set_interval(M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT, 0.1, 0.0)

    def broken():
        raise OverflowError("injected")

    ap.encoder.nav_controller_output = broken
    out = run(ap, 10.0)
    assert kinds(out, "NAV_CONTROLLER_OUTPUT") == [] and ap.stats.unsent >= 99
    assert len(kinds(out, "GLOBAL_POSITION_INT")) >= 10 and len(kinds(out, "HEARTBEAT")) >= 10


def test_given_a_message_that_cannot_be_packed_then_the_server_counts_it_and_telemetry_keeps_flowing_over_udp():
    ap = make()
    gcs = Gcs()
    server = SitlServer(ap, [f"udpout:127.0.0.1:{gcs.port}"], speedup=1.0)
    try:
        too_big = M.MAVLink_nav_controller_output_message(1e39, 0, 0, 0, 0, 0, 0, 0)  # beyond float32
        ap.encoder.nav_controller_output = lambda: too_big
        ap.schedule(0).set_interval(M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT, 0.1, 0.0)
        ap.schedule(0).set_interval(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0.1, 0.0)
        for _ in range(250):
            server._send(ap.step())
        received = []
        while (msg := gcs.recv(0.3)) is not None:
            received.append(msg)
        assert ap.stats.unsent >= 49 and not kinds(received, "NAV_CONTROLLER_OUTPUT")
        assert max(m.time_boot_ms for m in kinds(received, "GLOBAL_POSITION_INT")) >= 4_900
    finally:
        server.close()
        gcs.close()


# ---- 10: MISSION_CLEAR_ALL while AUTO flies ------------------------------------------------
def _flying_auto(personality):
    ap = make(personality)
    assert upload(ap, square()) == M.MAV_MISSION_ACCEPTED
    assert ap.vehicle.set_mode(Mode.AUTO)
    out = run(ap, 25.0)
    assert kinds(out, "MISSION_ITEM_REACHED")  # it is flying the mission
    return ap


def test_given_generic_in_auto_when_mission_clear_all_then_accepted_the_mission_stops_and_it_loiters_where_it_was():
    ap = _flying_auto(GENERIC)
    v = ap.vehicle
    here = v.position
    replies = send(ap, M.MAVLink_mission_clear_all_message(1, 1, 0))
    assert kinds(replies, "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED
    out = run(ap, 150.0)
    assert v.mode == Mode.LOITER and "Mission cleared: loitering" in texts(out)
    assert not kinds(out, "MISSION_ITEM_REACHED") and not any(t.startswith("Reached") for t in texts(out))
    current = kinds(out, "MISSION_CURRENT")[-1]
    assert current.mission_state == M.MISSION_STATE_NO_MISSION
    dist = math.hypot(v.state.north_m - here.north_m, v.state.east_m - here.east_m)
    assert dist < v.tuning.loiter_radius_m + 60.0


def test_given_arduplane_in_auto_when_mission_clear_all_then_refused_as_ardupilot_does_and_it_flies_the_kept_mission():
    ap = _flying_auto(ARDUPLANE)
    before = stored_commands(ap)
    replies = send(ap, M.MAVLink_mission_clear_all_message(1, 1, 0))
    assert kinds(replies, "MISSION_ACK")[0].type == M.MAV_MISSION_ERROR
    assert stored_commands(ap) == before and ap.vehicle.mode == Mode.AUTO
    out = run(ap, 60.0)
    assert kinds(out, "MISSION_ITEM_REACHED")  # the mission it still reports, it still flies
    assert kinds(out, "MISSION_CURRENT")[-1].mission_state == M.MISSION_STATE_ACTIVE
    assert ap.vehicle.set_mode(Mode.LOITER)  # out of AUTO the mission may be cleared
    replies = send(ap, M.MAVLink_mission_clear_all_message(1, 1, 0))
    assert kinds(replies, "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED and stored_commands(ap) == []


@PERSONALITIES
def test_given_auto_when_an_empty_mission_is_uploaded_then_the_mission_stops_and_it_loiters_without_reaching_anything(
        personality):
    ap = _flying_auto(personality)
    assert kinds(send(ap, M.MAVLink_mission_count_message(1, 1, 0, 0)), "MISSION_ACK")[0].type == 0
    out = run(ap, 120.0)
    assert ap.vehicle.mode == Mode.LOITER and "Mission cleared: loitering" in texts(out)
    assert not kinds(out, "MISSION_ITEM_REACHED")


@PERSONALITIES
def test_given_an_item_the_core_cannot_fly_when_auto_reaches_it_then_the_vehicle_loiters_and_says_so(
        personality, monkeypatch):
    ap = _flying_auto(personality)

    def fault(*args, **kwargs):
        raise ValueError("injected")

    monkeypatch.setattr(ap.vehicle.runner, "update", fault)
    out = run(ap, 30.0)
    assert ap.vehicle.mode == Mode.LOITER
    assert any(t.startswith("Mission item") and t.endswith("not flyable (ValueError): loitering") for t in texts(out))


# ---- the attacks against a real process over UDP -------------------------------------------
def test_given_a_running_arduplane_process_when_attacked_with_nan_huge_values_and_a_clear_in_auto_then_it_lives():
    with running_sitl(personality="arduplane", speedup=20.0, duration_s=900.0) as (gcs, proc):
        gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10.0)
        gcs.set_rate(M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT, 10.0)
        assert gcs.upload(square(item(9, alt=math.nan, north=200.0))) == M.MAV_MISSION_INVALID_PARAM7
        speed = item(1, Cmd.DO_CHANGE_SPEED, params=(0.0, 3e38, -1.0, 0.0))
        assert gcs.upload(square(first=[speed])) == M.MAV_MISSION_ACCEPTED
        gcs.set_mode(Mode.GUIDED)
        for _ in range(2):
            gcs.conn.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_OFFSET_NED, 0xFFB,
                                                            0, 0, -3e38, 0, 0, 0, 0, 0, 0, 0, 0)
        gcs.wait("STATUSTEXT", lambda m: m.text == f"Change alt to {ALT_TARGET_MAX_M:.1f}")
        gcs.set_mode(Mode.AUTO)
        gcs.conn.mav.mission_clear_all_send(1, 1, 0)
        assert gcs.wait("MISSION_ACK").type == M.MAV_MISSION_ERROR
        got = gcs.collect(["GLOBAL_POSITION_INT", "NAV_CONTROLLER_OUTPUT", "VFR_HUD"], 60.0, timeout_s=30.0)
        assert len(kinds(got, "GLOBAL_POSITION_INT")) >= 500 and len(kinds(got, "NAV_CONTROLLER_OUTPUT")) >= 500
        assert kinds(got, "VFR_HUD")[-1].airspeed == pytest.approx(32.0, abs=1.0)  # AIRSPEED_MAX
        assert proc.proc.poll() is None
        assert "cannot pack" not in proc.log() and "Traceback" not in proc.log()
