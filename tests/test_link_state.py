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
    s = state(target_component=1)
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
    s = state(target_system=1, target_component=1)
    theirs = M.MAVLink_command_ack_message(176, 2, 0, 0, 42, 1)
    ours = M.MAVLink_command_ack_message(176, 0, 0, 0, 255, 191)
    broadcast = M.MAVLink_command_ack_message(176, 0)
    assert not s.accept(sent_by(1, 1, theirs), 0.0)
    assert s.accept(sent_by(1, 1, ours), 0.0) and s.accept(sent_by(1, 1, broadcast), 0.0)


def test_impossible_values_and_bad_data_are_counted_not_kept():
    s = state(target_system=1, target_component=1)
    assert not s.accept(sent_by(1, 1, position(1.0, lat_e7=950000000)), 0.0)
    assert s.counts["bad_values"] == 1 and "GLOBAL_POSITION_INT" not in s.latest
    assert not s.accept(M.MAVLink_bad_data(b"\x01\x02", "Invalid signature"), 0.0)
    assert not s.accept(M.MAVLink_bad_data(b"\x01\x02", "invalid MAVLink CRC"), 0.0)
    assert (s.counts["bad_signature"], s.counts["bad_data"]) == (1, 1)


def test_time_boot_going_back_to_near_zero_is_a_reboot_and_reordering_is_not():
    """At a 10x speed-up, a datagram 0.3 s late on the wall is 3 s old in vehicle time:
    not a reboot. A restart (100 s -> 2 s) is one, and clears the home."""
    s = state(target_system=1, target_component=1)
    s.latest["HOME_POSITION"] = object()
    for t in (100.0, 100.1, 97.0, 100.2, 99.5):
        s.accept(sent_by(1, 1, position(t)), 0.0)
    assert s.counts["reboots"] == 0
    s.accept(sent_by(1, 1, position(2.0)), 0.0)
    assert s.counts["reboots"] == 0  # one small boot time could be forged: the next one confirms it
    s.accept(sent_by(1, 1, position(2.1)), 0.0)
    assert s.counts["reboots"] == 1 and "HOME_POSITION" not in s.latest
    s.accept(sent_by(1, 1, position(2.2)), 0.0)
    assert s.counts["reboots"] == 1


def test_given_a_boot_time_3000_s_ahead_once_then_back_then_it_is_no_reboot():
    s = state(target_system=1, target_component=1)
    for i, t in enumerate((100.0, 100.05, 3100.1, 100.15, 100.2)):
        s.accept(sent_by(1, 1, position(t)), 0.05 * i)
    assert s.counts["reboots"] == 0


def test_given_no_target_then_the_first_autopilot_on_any_component_is_flown_and_others_are_named(caplog):
    s = state()
    assert s.accept(sent_by(7, 2, heartbeat()), 0.0)
    assert (s.target_system, s.target_component) == (7, 2)
    assert not s.accept(sent_by(2, 1, heartbeat()), 0.1)
    assert s.other_autopilots == {(2, 1)} and "system 2 component 1" in caplog.text


def test_given_a_target_system_then_another_vehicle_heard_first_is_not_flown():
    s = state(target_system=1)
    assert not s.accept(sent_by(2, 1, heartbeat()), 0.0)
    assert s.target_system is None and s.accept(sent_by(1, 1, heartbeat()), 0.1)
    assert (s.target_system, s.target_component, s.other_autopilots) == (1, 1, {(2, 1)})


def test_another_controllers_heartbeat_or_setpoints_and_others_uploads_are_remembered():
    s = state(target_system=1, target_component=1)
    s.accept(sent_by(1, 192, heartbeat(M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID)), 1.0)
    s.accept(sent_by(9, 9, M.MAVLink_set_attitude_target_message(0, 1, 1, 0xC6, [1, 0, 0, 0], 0, 0, 0, 0)), 2.0)
    s.accept(sent_by(1, 1, M.MAVLink_mission_ack_message(250, 190, 0)), 3.0)
    assert s.controllers_heard == {(1, 192): 1.0, (9, 9): 2.0} and s.foreign_mission_acks == 1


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
