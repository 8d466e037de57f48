"""The fake vehicle's mission-protocol state machine, driven without sockets.

Messages cross a fake link: packed by a client-side MAVLink encoder (system 255,
component 190) and decoded by a parser, so each is exactly what would be on the wire.
Time is passed in, so timeouts are tested without waiting.
"""

import math
import os

os.environ["MAVLINK20"] = "1"
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import MissionItem
from sitl.mission_server import MissionServer
from sitl.personality import ARDUPLANE, GENERIC
from tests.sitl_helpers import decode_item, encode_item

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
CLIENT = (255, 190)
TARGET = (1, 1)
_client = M.MAVLink(None, srcSystem=CLIENT[0], srcComponent=CLIENT[1])
_parser = M.MAVLink(None)


def wire(msg, source=None):
    """``msg`` as the server would receive it from ``source`` (default the client)."""
    mav = _client if source is None else M.MAVLink(None, srcSystem=source[0], srcComponent=source[1])
    return _parser.decode(bytearray(msg.pack(mav)))


def wp(seq, lat=-35.36, lon=149.16, alt=100.0, frame=3, command=16, **kw):
    return MissionItem(seq=seq, frame=frame, command=command, lat_deg=lat, lon_deg=lon, alt_m=alt, **kw)


def mission(n=4):
    return [wp(0, alt=0.0, frame=0)] + [wp(i, lat=-35.36 + 0.001 * i, lon=149.16 + 0.002 * i) for i in range(1, n)]


def types(replies):
    return [r.get_type() for r in replies]


def upload(server, items, *, use_int=True, now=0.0, source=None):
    """Run a whole upload; returns the final replies (ACK ...)."""
    replies = server.handle(wire(M.MAVLink_mission_count_message(*TARGET, len(items), 0), source), now)
    for _ in range(len(items) + 1):
        request = next((r for r in replies if r.get_type().startswith("MISSION_REQUEST")), None)
        if request is None:
            return replies
        replies = server.handle(wire(encode_item(items[request.seq], TARGET, use_int), source), now)
    return replies


def download(server, *, use_int=True, now=0.0):
    count = server.handle(wire(M.MAVLink_mission_request_list_message(*TARGET, 0)), now)[0]
    assert count.get_type() == "MISSION_COUNT"
    items, texts = [], []
    for seq in range(count.count):
        request = (M.MAVLink_mission_request_int_message if use_int else M.MAVLink_mission_request_message)
        replies = server.handle(wire(request(*TARGET, seq, 0)), now)
        items.append(decode_item(replies[0]))
        texts.extend(r.text for r in replies[1:] if r.get_type() == "STATUSTEXT")
    return items, texts


def same(a, b, tol=1e-7):
    return len(a) == len(b) and all(x.matches(y, position_tol_deg=tol, tol=1e-4) for x, y in zip(a, b))


def test_given_generic_when_a_mission_is_uploaded_with_int_items_then_requests_are_int_and_it_is_stored():
    server = MissionServer(personality=GENERIC, home=HOME)
    first = server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 4, 0)), 0.0)
    assert types(first) == ["MISSION_REQUEST_INT"] and first[0].seq == 0
    assert (first[0].target_system, first[0].target_component) == CLIENT
    replies = upload(server, mission())
    assert types(replies) == ["MISSION_ACK", "STATUSTEXT"]
    assert replies[0].type == M.MAV_MISSION_ACCEPTED and replies[1].text == "Flight plan received"
    assert same(list(server.items), mission())
    items, _ = download(server)
    assert same(items, mission())


def test_given_arduplane_when_uploading_then_legacy_requests_item0_is_home_and_frame_6_comes_back_3():
    server = MissionServer(personality=ARDUPLANE, home=HOME)
    first = server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 3, 0)), 0.0)
    assert types(first) == ["MISSION_REQUEST"]
    items = [wp(0, lat=10.0, lon=10.0, alt=5.0), wp(1, frame=6), wp(2, frame=3)]
    assert upload(server, items)[0].type == M.MAV_MISSION_ACCEPTED
    back, _ = download(server)
    assert back[0].frame == 0 and back[0].command == 16
    assert math.isclose(back[0].lat_deg, HOME.lat_deg, abs_tol=1e-7) and back[0].alt_m == HOME.alt_m
    assert [i.frame for i in back[1:]] == [3, 3]
    assert same(back[1:], items[1:])


def test_given_arduplane_when_read_with_legacy_requests_then_float_items_and_a_warning():
    server = MissionServer(personality=ARDUPLANE, home=HOME)
    upload(server, mission())
    items, texts = download(server, use_int=False)
    assert same(items[1:], mission()[1:], tol=1e-5)
    assert texts and all("MISSION_REQUEST_INT" in t for t in texts)


def test_given_an_empty_vehicle_then_generic_reports_no_items_and_arduplane_only_home():
    assert download(MissionServer(personality=GENERIC, home=HOME))[0] == []
    items, _ = download(MissionServer(personality=ARDUPLANE, home=HOME))
    assert len(items) == 1 and items[0].frame == 0


def test_given_a_legacy_float_upload_then_it_is_stored_like_an_int_one():
    server = MissionServer(personality=GENERIC, home=HOME)
    assert upload(server, mission(), use_int=False)[0].type == M.MAV_MISSION_ACCEPTED
    assert same(list(server.items), mission(), tol=1e-5)


def test_given_an_upload_that_goes_silent_then_re_requested_each_second_and_cancelled_after_8_s_keeping_the_old():
    server = MissionServer(personality=GENERIC, home=HOME)
    upload(server, mission(3))
    old = server.items
    server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 5, 0)), 10.0)
    server.handle(wire(encode_item(wp(0), TARGET, True)), 10.2)
    assert server.poll(10.9) == []
    again = server.poll(11.25)
    assert types(again) == ["MISSION_REQUEST_INT"] and again[0].seq == 1
    assert types(server.poll(12.3)) == ["MISSION_REQUEST_INT"]
    cancelled = server.poll(18.3)
    assert types(cancelled) == ["MISSION_ACK"] and cancelled[0].type == M.MAV_MISSION_OPERATION_CANCELLED
    assert server.items == old and not server.busy
    assert server.poll(30.0) == []


def test_given_the_client_missed_the_ack_when_it_sends_the_last_item_again_then_it_is_acked_again():
    server = MissionServer(personality=GENERIC, home=HOME)
    items = mission()
    upload(server, items)
    revision = server.revision
    again = server.handle(wire(encode_item(items[-1], TARGET, True)), 1.0)
    assert types(again) == ["MISSION_ACK"] and again[0].type == M.MAV_MISSION_ACCEPTED
    assert server.revision == revision
    assert server.handle(wire(encode_item(items[1], TARGET, True)), 1.0) == []


def test_given_items_out_of_sequence_then_the_expected_one_is_asked_for_and_the_upload_still_completes():
    server = MissionServer(personality=GENERIC, home=HOME)
    items = mission()
    server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 4, 0)), 0.0)
    server.handle(wire(encode_item(items[0], TARGET, True)), 0.1)
    duplicate = server.handle(wire(encode_item(items[0], TARGET, True)), 0.2)
    assert types(duplicate) == ["MISSION_REQUEST_INT"] and duplicate[0].seq == 1
    ahead = server.handle(wire(encode_item(items[3], TARGET, True)), 0.3)
    assert types(ahead) == ["MISSION_ACK", "MISSION_REQUEST_INT"]
    assert ahead[0].type == M.MAV_MISSION_INVALID_SEQUENCE and ahead[1].seq == 1
    for seq in (1, 2):
        server.handle(wire(encode_item(items[seq], TARGET, True)), 0.4)
    done = server.handle(wire(encode_item(items[3], TARGET, True)), 0.5)
    assert done[0].type == M.MAV_MISSION_ACCEPTED and same(list(server.items), items)


def _rejected(item, count=3):
    server = MissionServer(personality=GENERIC, home=HOME, capacity=10)
    upload(server, mission(2))
    old = server.items
    items = [wp(0), item] + [wp(i) for i in range(2, count)]
    replies = upload(server, items)
    assert server.items == old and not server.busy
    return replies[0].type


def test_given_invalid_items_then_the_right_mission_result_and_the_old_mission_is_kept():
    assert _rejected(wp(1, command=31999)) == M.MAV_MISSION_UNSUPPORTED
    assert _rejected(wp(1, frame=1)) == M.MAV_MISSION_UNSUPPORTED_FRAME
    assert _rejected(wp(1, lat=91.0)) == M.MAV_MISSION_INVALID_PARAM5_X
    assert _rejected(wp(1, lon=-180.5)) == M.MAV_MISSION_INVALID_PARAM6_Y
    server = MissionServer(personality=GENERIC, home=HOME, capacity=10)
    replies = server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 11, 0)), 0.0)
    assert replies[0].type == M.MAV_MISSION_NO_SPACE and not server.busy


def test_given_a_legacy_item_with_infinite_params_then_each_is_named():
    server = MissionServer(personality=GENERIC, home=HOME)
    server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 2, 0)), 0.0)
    bad = M.MAVLink_mission_item_message(*TARGET, 0, 3, 16, 0, 1, 0, math.inf, 0, 0, -35.0, 149.0, 100.0, 0)
    assert server.handle(wire(bad), 0.1)[0].type == M.MAV_MISSION_INVALID_PARAM2
    server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 2, 0)), 0.0)
    bad = M.MAVLink_mission_item_message(*TARGET, 0, 3, 16, 0, 1, 0, 0, 0, 0, -35.0, 149.0, math.inf, 0)
    assert server.handle(wire(bad), 0.1)[0].type == M.MAV_MISSION_INVALID_PARAM7


def test_given_the_client_cancels_or_another_client_interferes_then_the_upload_is_protected():
    server = MissionServer(personality=GENERIC, home=HOME)
    upload(server, mission(3))
    old = server.items
    server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 4, 0)), 0.0)
    other = (254, 1)
    assert server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 2, 0), other), 0.1)[0].type == \
        M.MAV_MISSION_DENIED
    assert server.handle(wire(M.MAVLink_mission_request_list_message(*TARGET, 0)), 0.1)[0].type == \
        M.MAV_MISSION_DENIED
    server.handle(wire(M.MAVLink_mission_ack_message(*TARGET, M.MAV_MISSION_OPERATION_CANCELLED, 0)), 0.2)
    assert not server.busy and server.items == old


def test_given_fence_and_rally_then_empty_lists_whose_uploads_are_pulled_with_their_own_type():
    server = MissionServer(personality=ARDUPLANE, home=HOME)
    for kind in (M.MAV_MISSION_TYPE_FENCE, M.MAV_MISSION_TYPE_RALLY):
        count = server.handle(wire(M.MAVLink_mission_request_list_message(*TARGET, kind)), 0.0)[0]
        assert count.get_type() == "MISSION_COUNT" and count.count == 0 and count.mission_type == kind
        request = server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 2, kind)), 0.0)[0]
        assert request.get_type() == "MISSION_REQUEST" and request.seq == 0 and request.mission_type == kind
        ack = server.handle(wire(M.MAVLink_mission_count_message(*TARGET, 0, kind)), 0.0)[0]
        assert ack.type == M.MAV_MISSION_ACCEPTED
        ack = server.handle(wire(M.MAVLink_mission_clear_all_message(*TARGET, kind)), 0.0)[0]
        assert ack.type == M.MAV_MISSION_ACCEPTED
    assert not server.busy


def test_given_a_stored_mission_when_cleared_or_count_0_then_empty_and_set_current_is_checked():
    for clear in (M.MAVLink_mission_clear_all_message(*TARGET, 0), M.MAVLink_mission_count_message(*TARGET, 0, 0)):
        server = MissionServer(personality=GENERIC, home=HOME)
        upload(server, mission())
        assert server.current_seq == 1
        assert server.handle(wire(M.MAVLink_mission_set_current_message(*TARGET, 3)), 0.0) == []
        assert server.current_seq == 3
        warned = server.handle(wire(M.MAVLink_mission_set_current_message(*TARGET, 9)), 0.0)
        assert types(warned) == ["STATUSTEXT"] and server.current_seq == 3
        assert server.handle(wire(clear), 0.0)[0].type == M.MAV_MISSION_ACCEPTED
        assert server.items == () and server.current_seq == 0


def test_given_a_request_beyond_the_end_then_invalid_sequence():
    server = MissionServer(personality=GENERIC, home=HOME)
    upload(server, mission())
    reply = server.handle(wire(M.MAVLink_mission_request_int_message(*TARGET, 4, 0)), 0.0)
    assert reply[0].get_type() == "MISSION_ACK" and reply[0].type == M.MAV_MISSION_INVALID_SEQUENCE


_lat = st.floats(min_value=-90.0, max_value=90.0)
_lon = st.floats(min_value=-180.0, max_value=180.0)
_param = st.floats(min_value=-1e6, max_value=1e6, width=32) | st.just(math.nan)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(_lat, _lon, st.floats(-500, 5000, width=32), _param, st.sampled_from([0, 3, 6, 10])),
                min_size=1, max_size=8))
def test_property_any_valid_int_mission_round_trips_within_1e_7_deg(rows):
    server = MissionServer(personality=GENERIC, home=HOME)
    items = [MissionItem(seq=i, frame=f, command=16, param1=p, lat_deg=lat, lon_deg=lon, alt_m=alt)
             for i, (lat, lon, alt, p, f) in enumerate(rows)]
    assert upload(server, items)[0].type == M.MAV_MISSION_ACCEPTED
    back, _ = download(server)
    assert same(back, items, tol=0.6e-7)
