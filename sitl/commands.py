"""COMMAND_LONG / COMMAND_INT handling: one function per MAV_CMD, one table.

Each handler gets the decoded arguments and returns the MAV_RESULT for the COMMAND_ACK,
plus any messages to send after it. Results follow what ArduPlane answers
(AUTOPILOTS.md): guided-only commands FAILED outside GUIDED, bad arguments DENIED,
DO_REPOSITION only as COMMAND_INT, anything not in the table UNSUPPORTED. The ``px4``
personality answers DO_SET_MODE in PX4's encoding (param2 main mode, param3 sub-mode,
sitl/px4.py) and UNSUPPORTED for ArduPilot's GUIDED_CHANGE_* (PX4 has none) and for
DO_REPOSITION (PX4's, a move of its Hold position, is not modelled).
The payload commands (servos, relays, camera, gripper, region of interest) act on
``ap.payload`` (sitl/payload.py) in any mode, as a companion sends them in GUIDED.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.actions import DoCommand
from carrot_mav.core.modes import ArduPlaneMode
from sitl import payload_io
from sitl.mission_codec import GLOBAL_FRAMES
from sitl.payload import Payload
from sitl.personality import Personality
from sitl.px4 import Px4Vehicle
from sitl.setpoints import alt_above_home, set_alt_in_frame
from sitl.telemetry import ON_REQUEST, STREAMS, StreamSchedule
from sitl.vehicle import Vehicle
from sitl.vehicle_values import SEVERITY_WARNING, HeadingHold

log = logging.getLogger(__name__)
M = mavlink2
ACCEPTED, DENIED, FAILED, UNSUPPORTED = (M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_DENIED, M.MAV_RESULT_FAILED,
                                         M.MAV_RESULT_UNSUPPORTED)
FORCE_DISARM_MAGIC = 21196
MIN_HEADING_ACCEL_M_S2 = 0.05


@dataclass(frozen=True, kw_only=True, slots=True)
class CommandArgs:
    """A command as received: p1..p4, then p5 / p6 (degrees for COMMAND_INT in a global
    frame), p7; the frame (COMMAND_LONG: taken as relative altitude); the link it came on."""

    command: int
    p: tuple[float, float, float, float, float, float, float]
    frame: int
    is_int: bool
    link: int
    source: tuple[int, int]


class CommandHost(Protocol):
    """What a handler may use of the autopilot that received the command
    (``sitl.autopilot.Autopilot`` is one; this module never imports it)."""

    vehicle: Vehicle
    personality: Personality
    payload: Payload

    def schedule(self, link: int) -> StreamSchedule:
        """The stream rates of ``link``."""

    def encode(self, msg_id: int) -> object:
        """The message ``msg_id`` (a key of telemetry.ON_REQUEST) as it would be sent now."""

    def text(self, severity: int, text: str) -> object:
        """A STATUSTEXT, ready to send to every link."""

    def set_mission_current(self, seq: int) -> bool:
        """Make ``seq`` the current mission item; False if there is no such item."""


def mission_args(action: DoCommand, source: tuple[int, int]) -> CommandArgs:
    """A mission's DO command (carrot_mav.core.actions) as if received, for AUTO to run it itself."""
    return CommandArgs(command=action.command, p=action.params, frame=action.frame, is_int=action.located, link=0,
                       source=source)


def decode_command(msg, link: int) -> CommandArgs:
    """A received COMMAND_LONG or COMMAND_INT as ``CommandArgs``."""
    is_int = msg.get_type() == "COMMAND_INT"
    if is_int:
        frame = int(msg.frame)
        scale = 1e-7 if frame in GLOBAL_FRAMES else 1.0
        p5, p6, p7 = float(msg.x) * scale, float(msg.y) * scale, float(msg.z)
    else:
        frame = M.MAV_FRAME_GLOBAL_RELATIVE_ALT
        p5, p6, p7 = float(msg.param5), float(msg.param6), float(msg.param7)
    p = (float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4), p5, p6, p7)
    return CommandArgs(command=int(msg.command), p=p, frame=frame, is_int=is_int, link=link,
                       source=(msg.get_srcSystem(), msg.get_srcComponent()))


def _int(value: float, default: int = -1) -> int:
    """A float parameter as an int; ``default`` for NaN or infinity."""
    return int(value) if math.isfinite(value) else default


Result = tuple[int, list]
Handler = Callable[[CommandHost, CommandArgs], Result]


def do_set_mode(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_DO_SET_MODE: param1 needs the custom-mode flag, param2 is the mode."""
    if not math.isfinite(a.p[1]) or not _int(a.p[0], 0) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return DENIED, []
    v = ap.vehicle
    if isinstance(v, Px4Vehicle):
        return _px4_set_mode(v, a), []
    return (ACCEPTED if v.set_mode(int(a.p[1])) else FAILED), []


def _px4_set_mode(v: Px4Vehicle, a: CommandArgs) -> int:
    was_offboard = v.mode == ArduPlaneMode.GUIDED
    result = v.request_mode(a.p[1], _int(a.p[2], 0))
    if v.mode == ArduPlaneMode.GUIDED and not was_offboard:
        first = v.offboard.first_usable_s
        log.info("OFFBOARD entered at %.2f s: %d setpoints in the last second, the first %.2f s before",
                 v.time_s, v.offboard.recent_count(v.time_s), v.time_s - (first if first is not None else v.time_s))
    return result


def arm_disarm(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_COMPONENT_ARM_DISARM: disarming in flight needs param2 = 21196 (force)."""
    if a.p[0] == 1.0:
        ap.vehicle.arm(True)
        return ACCEPTED, []
    if a.p[0] != 0.0:
        return DENIED, []
    if a.p[1] != FORCE_DISARM_MAGIC and ap.vehicle.state.alt_m > 1.0:
        return FAILED, [ap.text(SEVERITY_WARNING, "Disarm rejected: flying")]
    ap.vehicle.arm(False)
    return ACCEPTED, []


def set_mission_current(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_DO_SET_MISSION_CURRENT: param1 = seq."""
    if not ap.set_mission_current(_int(a.p[0])):
        return DENIED, []
    return ACCEPTED, []


def set_message_interval(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_SET_MESSAGE_INTERVAL: param2 [us]; -1 stops, 0 the default; capped by the personality."""
    msg_id, interval_us = _int(a.p[0]), a.p[1]
    if msg_id not in STREAMS or not math.isfinite(interval_us):
        return DENIED, []
    if interval_us < 0:
        interval = None
    elif interval_us == 0:
        interval = 1.0
    else:
        interval = interval_us * 1e-6
        limit_hz = ap.personality.max_stream_hz
        if 1.0 / interval > limit_hz * (1.0 + 1e-6):
            return DENIED, [ap.text(SEVERITY_WARNING, f"Message {msg_id} rate above {limit_hz:g} Hz refused")]
    ap.schedule(a.link).set_interval(msg_id, interval, ap.vehicle.time_s)
    return ACCEPTED, []


def get_message_interval(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_GET_MESSAGE_INTERVAL: answered with MESSAGE_INTERVAL."""
    msg_id = _int(a.p[0])
    if not 0 <= msg_id <= 0xFFFF:
        return DENIED, []
    if msg_id not in STREAMS:
        return ACCEPTED, [M.MAVLink_message_interval_message(msg_id, 0)]
    interval = ap.schedule(a.link).interval_s[msg_id]
    return ACCEPTED, [M.MAVLink_message_interval_message(msg_id, -1 if interval is None else round(interval * 1e6))]


def request_message(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_REQUEST_MESSAGE: the message, after the ACK."""
    msg_id = _int(a.p[0])
    if msg_id not in ON_REQUEST:
        return DENIED, []
    return ACCEPTED, [ap.encode(msg_id)]


def request_capabilities(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: AUTOPILOT_VERSION after the ACK."""
    return ACCEPTED, [ap.encode(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)]


def get_home_position(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_GET_HOME_POSITION: HOME_POSITION after the ACK."""
    return ACCEPTED, [ap.encode(M.MAVLINK_MSG_ID_HOME_POSITION)]


def guided_change_heading(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_GUIDED_CHANGE_HEADING (GUIDED only): hold a course or heading, or cancel."""
    v = ap.vehicle
    if v.mode != ArduPlaneMode.GUIDED:
        return FAILED, []
    kind = a.p[0]
    if kind == 2.0:
        v.set_heading_hold(None)
        return ACCEPTED, []
    heading_deg, accel = a.p[1], a.p[2]
    if kind not in (0.0, 1.0) or not 0.0 <= heading_deg < 360.0 or math.isnan(accel):
        return DENIED, []
    v.set_heading_hold(HeadingHold(target_rad=math.radians(heading_deg), use_course=kind == 0.0,
                                   accel_limit_m_s2=max(accel, MIN_HEADING_ACCEL_M_S2)))
    return ACCEPTED, []


def guided_change_speed(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_GUIDED_CHANGE_SPEED (GUIDED only): airspeed type only, within the airspeed range."""
    v = ap.vehicle
    if v.mode != ArduPlaneMode.GUIDED:
        return FAILED, []
    if a.p[0] != M.SPEED_TYPE_AIRSPEED or not _airspeed_ok(ap, a.p[1]):
        return DENIED, []
    v.set_guided_speed(a.p[1])
    return ACCEPTED, []


def guided_change_altitude(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_GUIDED_CHANGE_ALTITUDE (GUIDED only): param7 in the command's frame."""
    v = ap.vehicle
    if v.mode != ArduPlaneMode.GUIDED:
        return FAILED, []
    if not math.isfinite(a.p[6]):
        return DENIED, []
    set_alt_in_frame(v, a.p[6], a.frame)
    return ACCEPTED, []


def do_reposition(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_DO_REPOSITION (COMMAND_INT only): loiter around the point; param2 bit 1 enters GUIDED."""
    v = ap.vehicle
    lat, lon, alt = a.p[4], a.p[5], a.p[6]
    if a.frame not in GLOBAL_FRAMES or not (abs(lat) <= 90.0 and abs(lon) <= 180.0) or (lat == 0 and lon == 0):
        return DENIED, []
    change_mode = _int(a.p[1], 0) & M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE
    if v.mode != ArduPlaneMode.GUIDED and not change_mode:
        return FAILED, []
    v.reposition(v.local(lat, lon), alt_above_home(v, alt, a.frame) if math.isfinite(alt) else None)
    return ACCEPTED, []


def do_change_speed(ap: CommandHost, a: CommandArgs) -> Result:
    """MAV_CMD_DO_CHANGE_SPEED: new airspeed for the rest of the flight, within the airspeed range."""
    kind, speed = a.p[0], a.p[1]
    if kind not in (M.SPEED_TYPE_AIRSPEED, M.SPEED_TYPE_GROUNDSPEED):
        return DENIED, []
    if speed in (-1.0, 0.0) and math.isfinite(a.p[2]):
        return ACCEPTED, []  # "no change" of speed (ArduPlane takes only the throttle then)
    if not _airspeed_ok(ap, speed):
        return DENIED, []
    ap.vehicle.set_speed(speed)  # ground speed is taken as airspeed (no wind estimator here)
    return ACCEPTED, []


def payload_command(ap: CommandHost, a: CommandArgs) -> Result:
    """A payload command (servos, relays, camera, gripper, region of interest): sitl/payload_io.py."""
    return payload_io.PAYLOAD_COMMANDS[a.command](ap.payload, a.p, a.frame, ap.vehicle.time_s), []


def _airspeed_ok(ap: CommandHost, speed: float) -> bool:
    t = ap.vehicle.tuning
    return math.isfinite(speed) and t.airspeed_min_m_s <= speed <= t.airspeed_max_m_s


COMMANDS: dict[int, Handler] = {
    M.MAV_CMD_DO_SET_MODE: do_set_mode,
    M.MAV_CMD_COMPONENT_ARM_DISARM: arm_disarm,
    M.MAV_CMD_DO_SET_MISSION_CURRENT: set_mission_current,
    M.MAV_CMD_SET_MESSAGE_INTERVAL: set_message_interval,
    M.MAV_CMD_GET_MESSAGE_INTERVAL: get_message_interval,
    M.MAV_CMD_REQUEST_MESSAGE: request_message,
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: request_capabilities,
    M.MAV_CMD_GET_HOME_POSITION: get_home_position,
    M.MAV_CMD_GUIDED_CHANGE_HEADING: guided_change_heading,
    M.MAV_CMD_GUIDED_CHANGE_SPEED: guided_change_speed,
    M.MAV_CMD_GUIDED_CHANGE_ALTITUDE: guided_change_altitude,
    M.MAV_CMD_DO_REPOSITION: do_reposition,
    M.MAV_CMD_DO_CHANGE_SPEED: do_change_speed,
    **dict.fromkeys(payload_io.PAYLOAD_COMMANDS, payload_command),
}
INT_ONLY = frozenset({M.MAV_CMD_DO_REPOSITION, M.MAV_CMD_DO_SET_ROI_LOCATION})
NOT_ON_PX4 = frozenset({M.MAV_CMD_GUIDED_CHANGE_HEADING, M.MAV_CMD_GUIDED_CHANGE_SPEED,
                        M.MAV_CMD_GUIDED_CHANGE_ALTITUDE, M.MAV_CMD_DO_REPOSITION})
"""ArduPilot's guided commands PX4 does not have, and DO_REPOSITION, which is not modelled for PX4."""


def run_command(ap: CommandHost, args: CommandArgs) -> Result:
    """The handler's result for ``args``; UNSUPPORTED for a command not in the table."""
    handler = COMMANDS.get(args.command)
    if handler is None or (args.command in INT_ONLY and not args.is_int):
        return UNSUPPORTED, []
    if args.command in NOT_ON_PX4 and isinstance(ap.vehicle, Px4Vehicle):
        return UNSUPPORTED, []
    return handler(ap, args)
