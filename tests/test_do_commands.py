"""DO commands executed in place (issue 10, item 3): where they ride in the legs, how the
companion sends them and checks their ACKs, and what the fake vehicle does with them."""

from __future__ import annotations

import math

import pytest

from carrot_mav.core.actions import (
    DO_JUMP_TAG,
    DO_SET_CAM_TRIGG_DIST,
    DO_SET_SERVO,
    JUMP_TAG,
    unsupported_items,
)
from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg_plan import plan_legs
from carrot_mav.core.mission import Cmd
from carrot_mav.core.sequencer import Sequencer
from carrot_mav.mavlink.decoders import CommandAck
from carrot_mav.mavlink.do_commands import CommandQueue, command_message
from tests.mission_builders import HOME, mission
from tests.test_sequencer import SETTINGS

START = PointNE(north_m=0.0, east_m=0.0)
NOPOS = {"positioned": False}


def _survey():
    return mission((Cmd.NAV_WAYPOINT, 500, 0), (DO_SET_CAM_TRIGG_DIST, 0, 0, {**NOPOS, "p1": 40}),
                   (Cmd.NAV_WAYPOINT, 500, 500), (DO_SET_SERVO, 0, 0, {**NOPOS, "p1": 10, "p2": 1900}),
                   (Cmd.NAV_WAYPOINT, 0, 500))


def test_given_do_items_after_a_waypoint_then_they_ride_on_the_leg_that_starts_there():
    legs = plan_legs(_survey(), HOME, SETTINGS, START, 100.0).legs
    assert [(leg.item_seq, [a.seq for a in leg.actions]) for leg in legs] == [(1, []), (3, [2]), (5, [4]), (5, [])]
    camera = legs[1].actions[0]
    assert camera.name == "DO_SET_CAM_TRIGG_DIST" and camera.params[0] == 40.0 and not camera.located


def test_given_several_legs_ending_in_one_update_then_no_action_is_lost():
    seq = Sequencer(_survey(), HOME, SETTINGS, start=START, start_alt_m=100.0)
    assert seq.take_actions() == []
    seq.update(PointNE(north_m=500.5, east_m=500.0), 100.0, 1.0, 20.0)  # on the corner: two legs end
    assert [a.seq for a in seq.take_actions()] == [2, 4]
    assert seq.take_actions() == []


def test_given_a_ground_speed_change_then_the_airspeed_setpoint_stays():
    m = mission((Cmd.DO_CHANGE_SPEED, 0, 0, {**NOPOS, "p1": 1, "p2": 12}), (Cmd.NAV_WAYPOINT, 500, 0),
                (Cmd.DO_CHANGE_SPEED, 0, 0, {**NOPOS, "p1": 0, "p2": 25}), (Cmd.NAV_WAYPOINT, 500, 500))
    legs = plan_legs(m, HOME, SETTINGS, START, 100.0).legs
    assert [leg.speed_m_s for leg in legs] == [None, 25.0, 25.0]
    assert [a.params[:2] for a in legs[0].actions] == [(1.0, 12.0)]  # still sent: the autopilot's business


def test_do_jump_tag_jumps_to_its_tag_and_an_unknown_tag_is_noted():
    m = mission((Cmd.NAV_WAYPOINT, 500, 0), (JUMP_TAG, 0, 0, {**NOPOS, "p1": 7}), (Cmd.NAV_WAYPOINT, 500, 500),
                (DO_JUMP_TAG, 0, 0, {**NOPOS, "p1": 7, "p2": 1}), (DO_JUMP_TAG, 0, 0, {**NOPOS, "p1": 9, "p2": 1}),
                (Cmd.NAV_WAYPOINT, 0, 0))
    plan = plan_legs(m, HOME, SETTINGS, START, 100.0)
    assert [leg.item_seq for leg in plan.legs if leg.kind == "line"] == [1, 3, 3, 6]
    assert any("item 5 DO_JUMP_TAG" in note and "does not exist" in note for note in plan.notes)


def test_unsupported_commands_are_listed_as_unsupported_not_left_to_the_autopilot():
    m = mission((Cmd.NAV_WAYPOINT, 500, 0), (112, 0, 0, {**NOPOS, "p1": 5}), (Cmd.NAV_WAYPOINT, 500, 500))
    plan = plan_legs(m, HOME, SETTINGS, START, 100.0)
    assert [i.seq for i in unsupported_items(m)] == [2]
    assert any("item 2 CONDITION_DELAY: unsupported" in note for note in plan.notes)
    assert not any("left to the autopilot" in note for note in plan.notes)


class FakePort:
    """A link that records what is sent and hears the ACKs a test gives it."""

    target_system, target_component = 1, 1

    def __init__(self) -> None:
        self.time_s = 0.0
        self.sent: list = []
        self.acks: list[CommandAck] = []

    def now(self) -> float:
        return self.time_s

    def send(self, msg) -> None:
        self.sent.append(msg)

    def recv(self, timeout_s: float):
        return None

    def acks_since(self, mark: int):
        return self.acks[mark:], len(self.acks)


def _queue_with(port: FakePort) -> CommandQueue:
    queue = CommandQueue(port, timeout_s=1.0, retries=2)
    for action in plan_legs(_survey(), HOME, SETTINGS, START, 100.0).legs[1].actions:
        queue.submit(action)
    for action in plan_legs(_survey(), HOME, SETTINGS, START, 100.0).legs[2].actions:
        queue.submit(action)
    return queue


def test_commands_go_one_at_a_time_and_each_ack_settles_its_command():
    port = FakePort()
    queue = _queue_with(port)
    queue.service()
    assert [m.command for m in port.sent] == [206]
    port.acks.append(CommandAck(command=206, result=0))
    queue.service()
    assert [m.command for m in port.sent] == [206, 183] and port.sent[1].param1 == 10.0
    port.acks.append(CommandAck(command=183, result=2))  # DENIED
    queue.service()
    port.time_s = 10.0
    queue.service()
    assert not queue.busy and len(port.sent) == 2  # a refusal is not sent again
    assert [r.as_dict() for r in queue.results] == [
        {"seq": 2, "command": "DO_SET_CAM_TRIGG_DIST", "result": "ACCEPTED"},
        {"seq": 4, "command": "DO_SET_SERVO", "result": "DENIED"}]


def test_a_command_never_acked_is_resent_then_reported_and_the_next_goes():
    port = FakePort()
    queue = _queue_with(port)
    for step in range(1, 8):
        queue.service()
        port.time_s = step * 1.01
    assert [m.command for m in port.sent][:4] == [206, 206, 206, 183]
    assert [m.confirmation for m in port.sent[:3]] == [0, 1, 2]
    assert queue.results[0].result == "no ACK"


def test_a_command_with_a_location_goes_as_command_int_in_its_frame():
    from carrot_mav.core.actions import DoCommand
    from carrot_mav.mavlink.encode import Target

    roi = DoCommand(seq=3, command=195, params=(0, 0, 0, 0, -35.36, 149.17, 50.0), frame=6, located=True)
    msg = command_message(Target(system=1), roi)
    assert msg.get_type() == "COMMAND_INT" and msg.frame == 3 and msg.x == -353600000 and msg.z == 50.0


# -- the fake vehicle -------------------------------------------------------------------


def test_the_camera_takes_a_picture_every_n_metres_from_where_it_starts():
    from sitl.payload import Payload

    payload = Payload()
    assert payload.set_trigger_distance(40.0, shoot_now=False)
    shots = []
    for k in range(1001):  # 1 m steps north
        shots += payload.step(k * 0.05, PointNE(north_m=float(k), east_m=0.0))
    assert [s.position.north_m for s in shots] == [40.0 * i for i in range(26)]
    payload.set_trigger_distance(0.0, shoot_now=False)
    assert payload.step(60.0, PointNE(north_m=2000.0, east_m=0.0)) == []


def test_servo_relay_and_repeat_servo_change_the_outputs():
    from sitl.payload import Payload

    payload = Payload()
    assert not payload.set_servo(3, 1900)  # flight control channel
    assert payload.set_servo(10, 1900) and payload.servos[9] == 1900
    assert payload.set_relay(1, 1) and payload.relay_bits == 0b10
    assert payload.repeat_servo(11, 1800, 2, 1.0, now_s=0.0)
    seen = []
    for k in range(50):
        payload.step(k * 0.1, PointNE(north_m=0.0, east_m=0.0))
        seen.append(payload.servos[10])
    assert seen[0] == 1800 and seen[6] == 1500 and seen[11] == 1800 and seen[-1] == 1500


@pytest.mark.parametrize(("command", "params", "result"), [
    (183, (10, 1900), 0), (183, (2, 1900), 4), (181, (0, 1), 0), (211, (1, 1), 0), (211, (1, 5), 2),
    (206, (50, 0, 1), 0), (2000, (0, 2.0, 3), 0), (2001, (), 0), (203, (0, 0, 0, 0, 1), 0), (197, (), 0),
    (178, (0, -1, 50), 0), (178, (0, 100), 2),
])
def test_the_fake_vehicle_answers_payload_commands_as_arduplane(command, params, result):
    from pymavlink.dialects.v20 import ardupilotmega as M

    from carrot_mav.core.geo import GeoPoint
    from sitl.autopilot import Autopilot
    from sitl.params import ParamStore, Tuning
    from sitl.personality import ARDUPLANE
    from sitl.vehicle import Vehicle

    store = ParamStore()
    home = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
    ap = Autopilot(vehicle=Vehicle(home=home, personality=ARDUPLANE, tuning=Tuning.from_params(store)),
                   params=store, personality=ARDUPLANE, sysid=1)
    p = [*map(float, params), *([0.0] * (7 - len(params)))]
    msg = M.MAVLink_command_long_message(1, 1, command, 0, *p)
    msg._header = M.MAVLink_header(msg.id, srcSystem=255, srcComponent=191)
    replies = ap.handle(msg, 0)
    assert replies[0].msg.get_type() == "COMMAND_ACK" and replies[0].msg.result == result
    if command == 2000:
        shots = [m for _ in range(200) for m in (o.msg for o in ap.step()) if m.get_type() == "CAMERA_FEEDBACK"]
        assert [m.img_idx for m in shots] == [1, 2, 3] and not math.isnan(shots[0].lat)
