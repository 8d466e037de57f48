"""The fake vehicle's ``px4`` personality without sockets: each measured PX4 fact
(AUTOPILOTS.md, "PX4 fixed-wing") checked on ``Autopilot.handle`` / ``Autopilot.step`` in
simulated time (50 Hz)."""

import math
import os

os.environ["MAVLINK20"] = "1"
import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.mission import MissionItem
from carrot_mav.core.modes import Px4AutoSubMode, Px4MainMode, px4_custom_mode, px4_modes
from sitl.autopilot import Autopilot
from sitl.localgeo import ne_to_latlon
from sitl.params import ParamStore
from sitl.personality import PX4
from sitl.px4 import Px4Vehicle
from sitl.px4_params import PX4_TABLE

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
_client = M.MAVLink(None, srcSystem=255, srcComponent=191)
_parser = M.MAVLink(None)
OFFBOARD = (Px4MainMode.OFFBOARD, 0)
LOITER = (Px4MainMode.AUTO, Px4AutoSubMode.LOITER)
RTL = (Px4MainMode.AUTO, Px4AutoSubMode.RTL)
MISSION = (Px4MainMode.AUTO, Px4AutoSubMode.MISSION)
POSITION_ONLY = 0xDF8  # x, y, z used; velocity, acceleration, yaw, yaw rate ignored
VELOCITY_ONLY = 0xDC7
YAW_RATE_ONLY = 0x5FB  # the yaw-rate profile's mask: z and yaw rate


def wire(msg):
    return _parser.decode(bytearray(msg.pack(_client)))


def make(**params):
    store = ParamStore({"NAV_ACC_RAD": PX4.wp_radius_m, **params}, table=PX4_TABLE)
    vehicle = Px4Vehicle(home=HOME, personality=PX4, tuning=store.tuning())
    ap = Autopilot(vehicle=vehicle, params=store, personality=PX4, sysid=1)
    ap.add_link(0)
    return ap


def run(ap, seconds, each=None):
    out = []
    for i in range(round(seconds / 0.02)):
        if each is not None:
            each(i)
        out.extend(ap.step())
    return out


def send(ap, msg):
    return [o.msg for o in ap.handle(wire(msg), 0)]


def set_mode(ap, main, sub=0):
    msg = M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, main, sub, 0, 0, 0, 0)
    return [m for m in send(ap, msg) if m.get_type() == "COMMAND_ACK"][0].result


def mode(ap):
    return px4_modes(ap.vehicle.custom_mode)


def local_position(north, east, alt=100.0, mask=POSITION_ONLY):
    return M.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, mask, north, east, -alt, 0, 0, 0, 0, 0, 0, 0, 0)


def stream(ap, make_msg, seconds, hz=10.0):
    """Send ``make_msg()`` at ``hz`` while ``seconds`` of simulated time pass."""
    every = round(50 / hz)
    run(ap, seconds, lambda i: send(ap, make_msg()) if i % every == 0 else None)


def take_offboard(ap, make_msg):
    stream(ap, make_msg, 1.5)
    assert set_mode(ap, *OFFBOARD) == M.MAV_RESULT_ACCEPTED
    assert mode(ap) == OFFBOARD


def ahead(ap, course_rad, dist=1000.0):
    s = ap.vehicle.state
    return local_position(s.north_m + dist * math.cos(course_rad), s.east_m + dist * math.sin(course_rad))


def test_heartbeat_says_px4_fixed_wing_in_auto_loiter_and_parameters_have_px4_defaults():
    ap = make()
    beat = ap.encoder.heartbeat()
    assert (beat.autopilot, beat.type) == (M.MAV_AUTOPILOT_PX4, M.MAV_TYPE_FIXED_WING)
    assert px4_modes(beat.custom_mode) == LOITER
    values = {m.param_id: m.param_value for m in send(ap, M.MAVLink_param_request_list_message(1, 1))}
    assert values["NAV_LOITER_RAD"] == 80.0 and values["FW_R_LIM"] == 50.0 and values["FW_AIRSPD_TRIM"] == 15.0
    assert values["MIS_TKO_LAND_REQ"] == 2.0 and values["COM_OF_LOSS_T"] == 1.0


@pytest.mark.parametrize("main,sub,reported", [
    (Px4MainMode.MANUAL, 0, (Px4MainMode.MANUAL, 0)), (Px4MainMode.POSCTL, 0, (Px4MainMode.POSCTL, 0)),
    (Px4MainMode.AUTO, Px4AutoSubMode.RTL, RTL), (Px4MainMode.AUTO, Px4AutoSubMode.TAKEOFF, LOITER)])
def test_do_set_mode_takes_main_and_sub_mode_and_the_heartbeat_packs_them_in_bits_16_to_31(main, sub, reported):
    ap = make()
    assert set_mode(ap, main, sub) == M.MAV_RESULT_ACCEPTED
    assert ap.encoder.heartbeat().custom_mode == px4_custom_mode(*reported)


def test_offboard_without_a_stream_is_temporarily_rejected_and_a_1_hz_stream_is_not_enough():
    ap = make()
    assert set_mode(ap, *OFFBOARD) == M.MAV_RESULT_TEMPORARILY_REJECTED
    stream(ap, lambda: local_position(500.0, 0.0), 3.0, hz=1.0)
    assert set_mode(ap, *OFFBOARD) == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert mode(ap) == LOITER


def test_yaw_rate_only_setpoints_are_acked_but_the_mode_stays():
    ap = make()
    msg = M.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, YAW_RATE_ONLY, 0, 0, -100, 0, 0, 0, 0, 0, 0,
                                                          0, 0.2)
    stream(ap, lambda: msg, 1.5)
    assert set_mode(ap, *OFFBOARD) == M.MAV_RESULT_ACCEPTED
    run(ap, 1.0)
    assert mode(ap) == LOITER


def test_velocity_only_enters_offboard_and_flies_wings_level_straight_on():
    ap = make()
    v = ap.vehicle
    msg = M.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, VELOCITY_ONLY, 0, 0, 0, 0, 15.0, 0, 0, 0, 0,
                                                          0, 0)
    take_offboard(ap, lambda: msg)
    stream(ap, lambda: msg, 2.0)
    course = v.state.course_rad()
    stream(ap, lambda: msg, 10.0)
    assert mode(ap) == OFFBOARD
    assert abs(v.state.bank_rad) < 1e-3 and abs(v.state.course_rad() - course) < 1e-3


def test_a_fixed_position_is_flown_to_then_circled_tightly_over_at_the_bank_limit():
    ap = make()
    v = ap.vehicle
    take_offboard(ap, lambda: local_position(300.0, 300.0))
    stream(ap, lambda: local_position(300.0, 300.0), 60.0)
    dist, banks = [], []
    for _ in range(40):
        stream(ap, lambda: local_position(300.0, 300.0), 0.5)
        dist.append(math.hypot(v.state.north_m - 300.0, v.state.east_m - 300.0))
        banks.append(abs(math.degrees(v.state.bank_rad)))
    assert max(dist) < 30.0 and min(banks) > 45.0 and max(banks) <= 50.0 + 1e-6


def test_a_position_moved_along_a_course_steers_that_course_within_5_deg_in_about_6_s():
    ap = make()
    v = ap.vehicle
    take_offboard(ap, lambda: ahead(ap, v.state.course_rad()))
    desired = v.state.course_rad() + math.radians(135.0)
    t, within, errors, peak = 0.0, None, [], 0.0
    while t < 30.0:
        stream(ap, lambda: ahead(ap, desired), 0.1)
        t += 0.1
        error = abs(math.degrees(math.remainder(desired - v.state.course_rad(), 2 * math.pi)))
        peak = max(peak, abs(math.degrees(v.state.bank_rad)))
        if within is None and error < 5.0:
            within = t
        if t > 15.0:
            errors.append(error)
    assert 5.0 <= within <= 6.5 and 45.0 <= peak <= 50.0 + 1e-6
    assert sum(errors) / len(errors) < 0.2
    assert abs(v.state.alt_m - 100.0) < 2.4


def test_attitude_setpoints_hold_roll_with_the_thrust_given_and_throttle_ignore_means_zero_thrust():
    ap = make()
    v = ap.vehicle
    roll = math.radians(20.0)
    q = [math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0]
    held = M.MAVLink_set_attitude_target_message(0, 1, 1, 7, q, 0, 0, 0, 0.6)
    take_offboard(ap, lambda: held)
    stream(ap, lambda: held, 5.0)
    assert abs(v.state.bank_rad - roll) < 1e-3 and v.throttle == pytest.approx(0.6)
    idle = M.MAVLink_set_attitude_target_message(0, 1, 1, 71, q, 0, 0, 0, 0.6)
    alt, speed = v.state.alt_m, v.state.airspeed_m_s
    stream(ap, lambda: idle, 15.0)
    assert v.throttle == 0.0 and alt - v.state.alt_m > 30.0 and v.state.airspeed_m_s < speed - 1.0


def test_losing_the_stream_in_offboard_means_auto_rtl_1_6_s_after_the_last_setpoint():
    ap = make()
    take_offboard(ap, lambda: ahead(ap, 0.0))
    last = ap.vehicle.offboard.latest.time_s
    while mode(ap) == OFFBOARD:
        assert ap.vehicle.time_s - last < 3.0
        run(ap, 0.02)
    assert mode(ap) == RTL
    assert ap.vehicle.time_s - last == pytest.approx(1.6, abs=0.05)


def _items(landing=False):
    """A box south of home, PX4-numbered: item 0 = the first waypoint (no home item)."""
    corners = [(-400.0, 0.0), (-400.0, 400.0), (-800.0, 400.0), (-800.0, 0.0)]
    items = []
    for seq, (n, e) in enumerate(corners):
        lat, lon = ne_to_latlon(n, e, HOME, HOME.alt_m)
        items.append(MissionItem(seq=seq, frame=6, command=16, lat_deg=lat, lon_deg=lon, alt_m=100.0))
    items.append(MissionItem(seq=4, frame=2, command=177, param1=0.0, param2=1.0))
    if landing:
        lat, lon = ne_to_latlon(-200.0, 0.0, HOME, HOME.alt_m)
        items.append(MissionItem(seq=5, frame=6, command=21, lat_deg=lat, lon_deg=lon, alt_m=0.0))
    return items


def upload(ap, items):
    """Upload over the protocol: the requests seen and the replies to the last item."""
    requests, replies = [], send(ap, M.MAVLink_mission_count_message(1, 1, len(items), 0))
    for item in items:
        requests += [(m.get_type(), m.seq) for m in replies if m.get_type().startswith("MISSION_REQUEST")]
        x, y = (round(item.lat_deg * 1e7), round(item.lon_deg * 1e7)) if item.frame != 2 else (0, 0)
        replies = send(ap, M.MAVLink_mission_item_int_message(1, 1, item.seq, item.frame, item.command, 0, 1,
                                                              *item.params, x, y, item.alt_m, 0))
        if any(m.get_type() == "MISSION_ACK" for m in replies):
            break
    return requests, replies


def test_upload_asks_with_mission_request_int_from_item_0_and_a_mission_without_a_landing_is_refused():
    ap = make()
    requests, replies = upload(ap, _items())
    assert requests == [("MISSION_REQUEST_INT", seq) for seq in range(5)]
    ack = [m for m in replies if m.get_type() == "MISSION_ACK"][0]
    assert ack.type == M.MAV_MISSION_ACCEPTED  # the transfer worked; the navigator refuses it after
    chunks = [m for m in replies if m.get_type() == "STATUSTEXT"]  # 52 characters: two MAVLink 2 chunks
    assert [(m.id != 0, m.chunk_seq, m.severity) for m in chunks] == [(True, 0, 2), (True, 1, 2)]
    assert "".join(m.text for m in chunks) == "Mission rejected: Landing waypoint/pattern required."
    assert set_mode(ap, *MISSION) == M.MAV_RESULT_TEMPORARILY_REJECTED
    assert ap.encoder.mission_current().mission_state == M.MISSION_STATE_UNKNOWN
    assert len(ap.mission.items) == 5 and ap.mission.items[0].frame == 6


@pytest.mark.parametrize("frame,command", [(3, 178), (6, 20), (3, 18), (2, 22)])
def test_items_without_a_position_must_be_in_mission_frame_and_loiter_turns_is_refused(frame, command):
    ap = make(MIS_TKO_LAND_REQ=0)
    items = _items()
    items[1] = MissionItem(seq=1, frame=frame, command=command, param1=1.0, lat_deg=items[1].lat_deg,
                           lon_deg=items[1].lon_deg, alt_m=100.0)
    _, replies = upload(ap, items)
    ack = [m for m in replies if m.get_type() == "MISSION_ACK"][0]
    assert ack.type == M.MAV_MISSION_UNSUPPORTED and not ap.mission.items


def test_auto_mission_flies_item_0_first_tracks_its_legs_tightly_and_reports_wire_seqs():
    ap = make()
    _, replies = upload(ap, _items(landing=True))
    assert not [m for m in replies if m.get_type() == "STATUSTEXT" and "rejected" in m.text]
    assert set_mode(ap, *MISSION) == M.MAV_RESULT_ACCEPTED
    assert ap.encoder.mission_current().seq == 0
    reached, xtrack = [], []
    for _ in range(600):
        out = run(ap, 0.5)
        reached += [o.msg.seq for o in out if o.msg.get_type() == "MISSION_ITEM_REACHED"]
        if ap.vehicle.runner.current_seq == 3:  # the leg from item 1 to item 2 (east to south): steady by now
            n, e = geodetic_to_ne(*ne_to_latlon(ap.vehicle.state.north_m, ap.vehicle.state.east_m, HOME, 584.0),
                                  HOME)
            if -750.0 < n < -550.0:
                xtrack.append(abs(float(e) - 400.0))
        if 3 in reached:
            break
    assert reached[:3] == [0, 1, 2]
    assert xtrack and max(xtrack) < 1.0


def test_after_its_last_item_auto_mission_says_finished_and_loiters_at_the_last_point_in_auto_loiter():
    """PX4's navigator loiters at the last position setpoint ("Mission finished, loitering")
    and its commander changes a finished AUTO.MISSION to AUTO.LOITER."""
    ap = make(MIS_TKO_LAND_REQ=0)
    upload(ap, _items()[:4])
    assert set_mode(ap, *MISSION) == M.MAV_RESULT_ACCEPTED
    texts = []
    for _ in range(400):
        texts += [o.msg.text for o in run(ap, 0.5) if o.msg.get_type() == "STATUSTEXT"]
        if mode(ap) != MISSION:
            break
    assert mode(ap) == LOITER and "Mission finished, loitering" in texts
    last = PointNE(north_m=-800.0, east_m=0.0)
    centre = ap.vehicle.centre
    assert math.hypot(centre.north_m - last.north_m, centre.east_m - last.east_m) < PX4.wp_radius_m + 5.0
    run(ap, 60.0)
    s = ap.vehicle.state
    assert math.hypot(s.north_m - centre.north_m, s.east_m - centre.east_m) == pytest.approx(80.0, abs=15.0)
