"""The mission protocol client state machine, fed with scripted vehicle messages.

No sockets, no clock: time is an argument, so every timeout is exercised exactly.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.errors import LinkTimeout, MissionError, ProtocolError
from carrot_mav.core.mission import MissionItem
from carrot_mav.mavlink.mission_client import MissionClient, Phase
from carrot_mav.mavlink.mission_wire import MissionTiming, item_to_message, message_to_item, wire_form

ME = (255, 191)


def mission(n: int = 3) -> list[MissionItem]:
    items = [MissionItem(seq=0, frame=0, command=16, lat_deg=-35.3632621, lon_deg=149.1652374, alt_m=584.0)]
    for seq in range(1, n):
        items.append(
            MissionItem(seq=seq, frame=3, command=16, param2=30.0, lat_deg=-35.36 + seq * 1e-3,
                        lon_deg=149.16 + seq * 2e-3, alt_m=100.0 + seq)
        )
    return items


def request(seq: int, legacy: bool = False, mission_type: int = 0):
    cls = mavlink2.MAVLink_mission_request_message if legacy else mavlink2.MAVLink_mission_request_int_message
    return cls(*ME, seq, mission_type)


def ack(result: int = mavlink2.MAV_MISSION_ACCEPTED):
    return mavlink2.MAVLink_mission_ack_message(*ME, result, 0)


def count(n: int):
    return mavlink2.MAVLink_mission_count_message(*ME, n, 0)


def client(**timing) -> MissionClient:
    return MissionClient(target_system=1, target_component=1, timing=MissionTiming(**timing))


def types(msgs) -> list[str]:
    return [m.get_type() for m in msgs]


# -- upload -------------------------------------------------------------------------------


@pytest.mark.parametrize("legacy", [False, True], ids=["request_int", "legacy_request"])
def test_upload_answers_each_request_with_item_int_and_finishes_on_accepted(legacy):
    """Given a 3-item mission, when the vehicle pulls each item (INT or ArduPlane's legacy
    MISSION_REQUEST) and ACKs, then every answer is the requested MISSION_ITEM_INT."""
    items = mission(3)
    c = client()
    first = c.start_upload(items, 0.0)
    assert types(first) == ["MISSION_COUNT"] and first[0].count == 3
    for seq in range(3):
        out = c.handle(request(seq, legacy), 0.1 * seq)
        assert types(out) == ["MISSION_ITEM_INT"]
        assert out[0].seq == seq and out[0].x == round(items[seq].lat_deg * 1e7)
    assert c.handle(ack(), 0.5) == []
    assert c.ok and c.done and c.error is None


def test_upload_rejected_by_vehicle_fails_with_the_result_name():
    c = client()
    c.start_upload(mission(3), 0.0)
    c.handle(request(0), 0.1)
    assert c.handle(ack(mavlink2.MAV_MISSION_NO_SPACE), 0.2) == []
    assert c.phase is Phase.FAILED
    assert isinstance(c.error, ProtocolError) and "MAV_MISSION_NO_SPACE" in str(c.error)


def test_upload_ignores_invalid_sequence_ack_for_a_duplicated_item():
    """ArduPilot NACKs a duplicated item with INVALID_SEQUENCE but keeps its upload going."""
    c = client()
    c.start_upload(mission(3), 0.0)
    c.handle(request(0), 0.1)
    c.handle(ack(mavlink2.MAV_MISSION_INVALID_SEQUENCE), 0.2)
    assert c.phase is Phase.UPLOADING
    c.handle(request(1), 0.3)
    c.handle(request(2), 0.4)
    c.handle(ack(), 0.5)
    assert c.ok


def test_upload_resends_count_then_gives_up_after_five_retries_and_cancels():
    """Given a silent vehicle, MISSION_COUNT is resent every 1.5 s, 5 times; the 6th
    timeout fails with LinkTimeout and a MISSION_ACK OPERATION_CANCELLED is sent."""
    c = client()
    c.start_upload(mission(2), 0.0)
    assert c.poll(1.49) == []
    for k in range(5):
        out = c.poll(1.5 * (k + 1))
        assert types(out) == ["MISSION_COUNT"]
    out = c.poll(1.5 * 6)
    assert types(out) == ["MISSION_ACK"] and out[0].type == mavlink2.MAV_MISSION_OPERATION_CANCELLED
    assert isinstance(c.error, LinkTimeout) and c.resent == 5


def test_upload_lost_final_ack_resends_last_item_and_completes_on_the_repeated_ack():
    c = client()
    c.start_upload(mission(2), 0.0)
    c.handle(request(0), 0.1)
    c.handle(request(1), 0.2)
    out = c.poll(0.2 + 1.5)
    assert types(out) == ["MISSION_ITEM_INT"] and out[0].seq == 1
    c.handle(ack(), 1.8)
    assert c.ok


def test_upload_progress_resets_the_retry_budget():
    """Five timeouts on one item, then progress, then five more: still alive."""
    c = client()
    c.start_upload(mission(3), 0.0)
    t = 0.0
    c.handle(request(0), t)
    for _ in range(5):
        t += 1.5
        assert c.poll(t)
    c.handle(request(1), t)
    for _ in range(5):
        t += 1.5
        assert types(c.poll(t)) == ["MISSION_ITEM_INT"]
    assert c.phase is Phase.UPLOADING


def test_upload_ignores_requests_out_of_range_and_of_other_mission_types():
    c = client()
    c.start_upload(mission(2), 0.0)
    assert c.handle(request(7), 0.1) == []
    assert c.handle(request(0, mission_type=mavlink2.MAV_MISSION_TYPE_FENCE), 0.1) == []
    assert c.phase is Phase.AWAIT_FIRST_REQUEST and c.ignored == 1


def test_upload_early_accepted_is_stale_and_ignored():
    c = client()
    c.start_upload(mission(3), 0.0)
    c.handle(request(0), 0.1)
    c.handle(ack(), 0.2)
    assert c.phase is Phase.UPLOADING


def test_empty_upload_completes_on_accepted():
    c = client()
    assert c.start_upload([], 0.0)[0].count == 0
    c.handle(ack(), 0.1)
    assert c.ok


def test_upload_refuses_items_out_of_order_or_off_the_wire():
    with pytest.raises(MissionError):
        client().start_upload([MissionItem(seq=1, frame=3, command=16)], 0.0)
    too_big = MissionItem(seq=0, frame=3, command=16, lat_deg=5000.0)
    with pytest.raises(MissionError, match="does not fit"):
        client().start_upload([too_big], 0.0)


def test_second_transaction_while_one_runs_is_a_local_error():
    c = client()
    c.start_upload(mission(2), 0.0)
    with pytest.raises(ProtocolError) as info:
        c.start_download(0.1)
    assert info.value.remote is False


def test_cancel_mid_upload_tells_the_vehicle():
    c = client()
    c.start_upload(mission(2), 0.0)
    out = c.cancel(0.1)
    assert out[0].type == mavlink2.MAV_MISSION_OPERATION_CANCELLED and c.phase is Phase.FAILED


# -- download -----------------------------------------------------------------------------


def item_int(item: MissionItem):
    return item_to_message(item, target_system=255, target_component=191)


def test_download_pulls_every_item_and_acks():
    items = mission(3)
    c = client()
    assert types(c.start_download(0.0)) == ["MISSION_REQUEST_LIST"]
    out = c.handle(count(3), 0.1)
    assert types(out) == ["MISSION_REQUEST_INT"] and out[0].seq == 0
    for seq in range(3):
        out = c.handle(item_int(items[seq]), 0.2 + seq * 0.1)
    assert types(out) == ["MISSION_ACK"] and out[0].type == mavlink2.MAV_MISSION_ACCEPTED
    assert c.ok and [i.seq for i in c.items] == [0, 1, 2]
    assert all(wire_form(a).matches(b, position_tol_deg=1e-7) for a, b in zip(items, c.items))


def test_download_of_empty_mission_acks_at_once():
    c = client()
    c.start_download(0.0)
    assert types(c.handle(count(0), 0.1)) == ["MISSION_ACK"]
    assert c.ok and c.items == ()


def test_download_accepts_legacy_float_items():
    c = client()
    c.start_download(0.0)
    c.handle(count(1), 0.1)
    legacy = mavlink2.MAVLink_mission_item_message(*ME, 0, 0, 16, 0, 1, 0, 0, 0, 0, -35.5, 149.25, 584.0, 0)
    c.handle(legacy, 0.2)
    assert c.ok and c.items[0].lat_deg == -35.5 and c.items[0].lon_deg == 149.25


def test_download_rerequests_at_item_timeout_and_at_once_after_a_gap():
    items = mission(3)
    c = client()
    c.start_download(0.0)
    c.handle(count(3), 0.0)
    assert c.poll(0.24) == []
    out = c.poll(0.25)
    assert types(out) == ["MISSION_REQUEST_INT"] and out[0].seq == 0
    c.handle(item_int(items[0]), 0.3)
    out = c.handle(item_int(items[2]), 0.31)  # item 1 lost, 2 arrived
    assert out[0].seq == 1
    assert c.handle(item_int(items[0]), 0.32) == []  # duplicate
    c.handle(item_int(items[1]), 0.33)
    c.handle(item_int(items[2]), 0.34)
    assert c.ok


def test_download_silence_fails_with_link_timeout():
    c = client()
    c.start_download(0.0)
    c.handle(count(2), 0.0)
    t = 0.0
    for _ in range(5):
        t += 0.25
        c.poll(t)
    out = c.poll(t + 0.25)
    assert isinstance(c.error, LinkTimeout) and "no item 0" in str(c.error)
    assert out[0].type == mavlink2.MAV_MISSION_OPERATION_CANCELLED


def test_download_error_ack_fails_with_protocol_error():
    c = client()
    c.start_download(0.0)
    c.handle(ack(mavlink2.MAV_MISSION_ERROR), 0.1)
    assert isinstance(c.error, ProtocolError) and "MAV_MISSION_ERROR" in str(c.error)


def test_download_of_impossible_item_is_a_remote_protocol_error():
    c = client()
    c.start_download(0.0)
    c.handle(count(1), 0.0)
    bad = mavlink2.MAVLink_mission_item_int_message(*ME, 0, 3, 16, 0, 1, math.inf, 0, 0, 0, 0, 0, 0.0, 0)
    c.handle(bad, 0.1)
    assert isinstance(c.error, ProtocolError) and c.error.remote


# -- clear --------------------------------------------------------------------------------


def test_clear_accepted_and_refused():
    c = client()
    assert types(c.start_clear(0.0)) == ["MISSION_CLEAR_ALL"]
    assert types(c.poll(1.5)) == ["MISSION_CLEAR_ALL"]
    c.handle(ack(), 1.6)
    assert c.ok
    c.start_clear(2.0)
    c.handle(ack(mavlink2.MAV_MISSION_DENIED), 2.1)
    assert "MAV_MISSION_DENIED" in str(c.error)


# -- the wire form ------------------------------------------------------------------------

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)
param = st.one_of(finite, st.just(math.nan))


@settings(max_examples=150, deadline=None)
@given(
    seq=st.integers(0, 500), frame=st.sampled_from([0, 2, 3, 6, 10]), command=st.integers(0, 65535),
    params=st.tuples(param, param, param, param),
    lat=st.floats(-90, 90), lon=st.floats(-180, 180), alt=st.floats(-1000, 20000),
    autocontinue=st.booleans(),
)
def test_item_survives_real_mavlink_packing_as_its_wire_form(seq, frame, command, params, lat, lon, alt, autocontinue):
    """Packed to bytes and parsed back by pymavlink, an item equals ``wire_form(item)``,
    and a global position is within 1e-7 degrees of the original."""
    item = MissionItem(seq=seq, frame=frame, command=command, param1=params[0], param2=params[1],
                       param3=params[2], param4=params[3], lat_deg=lat, lon_deg=lon, alt_m=alt,
                       autocontinue=autocontinue)
    sender = mavlink2.MAVLink(None, srcSystem=255, srcComponent=191)
    receiver = mavlink2.MAVLink(None)
    buf = item_int(item).pack(sender)
    back = message_to_item(receiver.decode(bytearray(buf)))
    assert back == wire_form(item)
    tol = 0.5 if frame == 2 else 1e-7  # frame 2: params 5/6 are integers on the wire
    assert abs(back.lat_deg - lat) <= tol and abs(back.lon_deg - lon) <= tol


def test_nan_position_is_sent_as_zero():
    item = MissionItem(seq=1, frame=2, command=177, param1=2, param2=-1, lat_deg=math.nan, lon_deg=math.nan)
    msg = item_int(item)
    assert (msg.x, msg.y) == (0, 0)
    assert wire_form(item).lat_deg == 0.0


def test_frame_mission_params_5_6_travel_unscaled_global_frames_in_deg_e7():
    plain = item_int(MissionItem(seq=1, frame=2, command=183, param1=9, lat_deg=1500.0, lon_deg=3.0))
    assert (plain.x, plain.y) == (1500, 3)
    located = item_int(MissionItem(seq=1, frame=6, command=16, lat_deg=-35.25, lon_deg=149.5))
    assert (located.x, located.y) == (-352500000, 1495000000)
