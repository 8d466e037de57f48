"""LinkState: the per-packet bookkeeping of the link, fed with parsed packets and a time."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.mavlink.link_state import LinkState
from carrot_mav.mavlink.telemetry import AutopilotKind


def sent_by(system: int, component: int, msg):
    """``msg`` as parsed off the wire from (system, component)."""
    buf = msg.pack(M.MAVLink(None, srcSystem=system, srcComponent=component))
    return M.MAVLink(None).decode(bytearray(buf))


def heartbeat(mav_type=M.MAV_TYPE_FIXED_WING, autopilot=M.MAV_AUTOPILOT_ARDUPILOTMEGA, mode=12):
    return M.MAVLink_heartbeat_message(mav_type, autopilot, 129, mode, 4, 3)


def position(t_s: float, lat_e7: int = -353632621):
    return M.MAVLink_global_position_int_message(int(t_s * 1000), lat_e7, 1491652374, 0, 0, 0, 0, 0, 0)


def state(**kw) -> LinkState:
    return LinkState(source_system=255, source_component=191, **kw)


def test_locks_onto_the_first_autopilot_heartbeat_only():
    s = state()
    for system, component, msg in [
        (255, 190, heartbeat(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID)),
        (3, 191, heartbeat(M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID)),
        (3, 100, heartbeat(M.MAV_TYPE_CAMERA, M.MAV_AUTOPILOT_INVALID)),
        (3, 2, heartbeat()),
        (3, 1, position(1.0)),
    ]:
        assert not s.accept(sent_by(system, component, msg), 0.0)
    assert s.target_system is None and s.counts["foreign"] == 5
    assert s.accept(sent_by(3, 1, heartbeat()), 0.1)
    assert s.vehicle.system_id == 3 and s.vehicle.autopilot is AutopilotKind.ARDUPILOT
    assert not s.accept(sent_by(4, 1, heartbeat()), 0.2)  # a second vehicle
    assert s.accept(sent_by(3, 1, position(1.0)), 0.3) and s.latest["GLOBAL_POSITION_INT"].time_boot_s == 1.0


def test_messages_addressed_to_someone_else_are_dropped():
    s = state(target_system=1)
    theirs = M.MAVLink_command_ack_message(176, 2, 0, 0, 42, 1)
    ours = M.MAVLink_command_ack_message(176, 0, 0, 0, 255, 191)
    broadcast = M.MAVLink_command_ack_message(176, 0)
    assert not s.accept(sent_by(1, 1, theirs), 0.0)
    assert s.accept(sent_by(1, 1, ours), 0.0) and s.accept(sent_by(1, 1, broadcast), 0.0)


def test_impossible_values_and_bad_data_are_counted_not_kept():
    s = state(target_system=1)
    assert not s.accept(sent_by(1, 1, position(1.0, lat_e7=950000000)), 0.0)
    assert s.counts["bad_values"] == 1 and "GLOBAL_POSITION_INT" not in s.latest
    assert not s.accept(M.MAVLink_bad_data(b"\x01\x02", "Invalid signature"), 0.0)
    assert not s.accept(M.MAVLink_bad_data(b"\x01\x02", "invalid MAVLink CRC"), 0.0)
    assert (s.counts["bad_signature"], s.counts["bad_data"]) == (1, 1)


def test_time_boot_going_back_to_near_zero_is_a_reboot_and_reordering_is_not():
    """At a 10x speed-up, a datagram 0.3 s late on the wall is 3 s old in vehicle time:
    not a reboot. A restart (100 s -> 2 s) is one, and clears the home."""
    s = state(target_system=1)
    s.latest["HOME_POSITION"] = object()
    for t in (100.0, 100.1, 97.0, 100.2, 99.5):
        s.accept(sent_by(1, 1, position(t)), 0.0)
    assert s.counts["reboots"] == 0
    s.accept(sent_by(1, 1, position(2.0)), 0.0)
    assert s.counts["reboots"] == 1 and "HOME_POSITION" not in s.latest
    s.accept(sent_by(1, 1, position(2.1)), 0.0)
    assert s.counts["reboots"] == 1


def test_heartbeat_silence_marks_the_vehicle_lost_until_it_returns():
    s = state(heartbeat_timeout_s=3.0)
    s.accept(sent_by(1, 1, heartbeat()), 0.0)
    s.check_silence(2.9)
    assert not s.vehicle_lost
    s.check_silence(3.1)
    assert s.vehicle_lost
    s.accept(sent_by(1, 1, heartbeat()), 5.0)
    assert not s.vehicle_lost and s.counts["link_losses"] == 1
    assert s.age_s("HEARTBEAT", 5.5) == 0.5 and s.age_s("ATTITUDE", 5.5) == float("inf")
