"""The payload's MAVLink face: the DO commands that act on it, and the messages it reports.

``PAYLOAD_COMMANDS`` maps each MAV_CMD (DO_SET_SERVO, DO_REPEAT_SERVO, DO_SET_RELAY,
DO_REPEAT_RELAY, DO_GRIPPER, DO_SET_CAM_TRIGG_DIST, DO_DIGICAM_CONTROL,
IMAGE_START_CAPTURE / STOP_CAPTURE, DO_SET_ROI_LOCATION / ROI_NONE) to a handler of the
payload (sitl/payload.py), its seven params (p5 / p6 in degrees for a location), the frame
and the time; each returns the MAV_RESULT as ArduPlane answers: a servo it will not move
FAILED, bad arguments DENIED. The payload is acted on in any mode. ``servo_output_raw``,
``relay_status`` and ``camera_feedback`` build its messages; ``PayloadMessages`` is the
telemetry encoder's part that sends them. Pure: no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.geo import GeoPoint
from sitl.control import CRUISE_THROTTLE
from sitl.localgeo import ne_to_latlon
from sitl.mission_codec import GLOBAL_FRAMES
from sitl.payload import Payload, Picture

M = mavlink2
ACCEPTED, DENIED, FAILED = M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_DENIED, M.MAV_RESULT_FAILED
Params = tuple[float, float, float, float, float, float, float]
PayloadHandler = Callable[[Payload, Params, int, float], int]


def _int(value: float, default: int = -1) -> int:
    """A float parameter as an int; ``default`` for NaN or infinity."""
    return int(value) if math.isfinite(value) else default


def _ok(accepted: bool, refusal: int = DENIED) -> int:
    return ACCEPTED if accepted else refusal


def _set_servo(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    return _ok(pay.set_servo(_int(p[0]), _int(p[1])), FAILED)


def _repeat_servo(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    return _ok(pay.repeat_servo(_int(p[0]), _int(p[1]), _int(p[2]), p[3], now_s))


def _set_relay(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    return _ok(pay.set_relay(_int(p[0]), _int(p[1])))


def _repeat_relay(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    return _ok(pay.repeat_relay(_int(p[0]), _int(p[1]), p[2], now_s))


def _gripper(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    action = _int(p[1])
    if action not in (M.GRIPPER_ACTION_RELEASE, M.GRIPPER_ACTION_GRAB):
        return DENIED
    pay.gripper(grab=action == M.GRIPPER_ACTION_GRAB)
    return ACCEPTED


def _trigger_distance(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    return _ok(pay.set_trigger_distance(p[0], p[2] == 1.0))


def _digicam_control(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    if p[4] == 1.0:  # param5: shoot
        pay.shoot()
    return ACCEPTED


def _start_capture(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    return _ok(pay.start_capture(p[1], _int(p[2], 0), now_s))


def _stop_capture(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    pay.stop_capture()
    return ACCEPTED


def _roi_location(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    lat, lon, alt = p[4], p[5], p[6]
    if frame not in GLOBAL_FRAMES or not (abs(lat) <= 90.0 and abs(lon) <= 180.0 and math.isfinite(alt)):
        return DENIED
    pay.roi = (lat, lon, alt)
    return ACCEPTED


def _roi_none(pay: Payload, p: Params, frame: int, now_s: float) -> int:
    pay.roi = None
    return ACCEPTED


PAYLOAD_COMMANDS: dict[int, PayloadHandler] = {
    M.MAV_CMD_DO_SET_SERVO: _set_servo,
    M.MAV_CMD_DO_REPEAT_SERVO: _repeat_servo,
    M.MAV_CMD_DO_SET_RELAY: _set_relay,
    M.MAV_CMD_DO_REPEAT_RELAY: _repeat_relay,
    M.MAV_CMD_DO_GRIPPER: _gripper,
    M.MAV_CMD_DO_SET_CAM_TRIGG_DIST: _trigger_distance,
    M.MAV_CMD_DO_DIGICAM_CONTROL: _digicam_control,
    M.MAV_CMD_IMAGE_START_CAPTURE: _start_capture,
    M.MAV_CMD_IMAGE_STOP_CAPTURE: _stop_capture,
    M.MAV_CMD_DO_SET_ROI_LOCATION: _roi_location,
    M.MAV_CMD_DO_SET_ROI_NONE: _roi_none,
}
"""MAV_CMD -> its payload handler."""


def servo_output_raw(pay: Payload, throttle: float, time_us: int) -> mavlink2.MAVLink_servo_output_raw_message:
    """SERVO_OUTPUT_RAW of outputs 1-16: output 3 shows the throttle (0..1 as 1100..1900 us)."""
    servos = list(pay.servos)
    servos[2] = round(1100 + 800 * min(max(throttle, 0.0), 1.0))
    return M.MAVLink_servo_output_raw_message(time_us & 0xFFFFFFFF, 0, *servos)


def relay_status(pay: Payload, time_ms: int) -> mavlink2.MAVLink_relay_status_message:
    """RELAY_STATUS: which relays are on, of those present."""
    present = (1 << len(pay.relays)) - 1
    return M.MAVLink_relay_status_message(time_ms & 0xFFFFFFFF, pay.relay_bits, present)


def camera_feedback(picture: Picture, home: GeoPoint, *, alt_rel_m: float, roll_rad: float,
                    yaw_rad: float) -> mavlink2.MAVLink_camera_feedback_message:
    """CAMERA_FEEDBACK of one picture: where (degE7, metres AMSL and above home) and the attitude [deg]."""
    lat, lon = ne_to_latlon(picture.position.north_m, picture.position.east_m, home, home.alt_m)
    return M.MAVLink_camera_feedback_message(
        round(picture.time_s * 1e6), 0, 0, picture.index, round(lat * 1e7), round(lon * 1e7),
        home.alt_m + alt_rel_m, alt_rel_m, math.degrees(roll_rad), 0.0, math.degrees(yaw_rad) % 360.0, 0.0,
        M.CAMERA_FEEDBACK_PHOTO, picture.index)


class PayloadMessages:
    """The payload's messages from the vehicle's state (mixed into sitl.telemetry.Encoder, which
    gives ``vehicle``, ``_us()`` and ``_ms()``)."""

    payload: Payload
    vehicle: Any

    def _us(self) -> int:
        raise NotImplementedError

    def _ms(self) -> int:
        raise NotImplementedError

    def servo_output_raw(self) -> mavlink2.MAVLink_servo_output_raw_message:
        """SERVO_OUTPUT_RAW: the payload's outputs and the throttle."""
        return servo_output_raw(self.payload, self.vehicle.throttle / (2 * CRUISE_THROTTLE), self._us())

    def relay_status(self) -> mavlink2.MAVLink_relay_status_message:
        """RELAY_STATUS: the payload's relays."""
        return relay_status(self.payload, self._ms())

    def payload_messages(self, now_s: float) -> list[mavlink2.MAVLink_camera_feedback_message]:
        """The payload stepped to ``now_s``: a CAMERA_FEEDBACK for each picture it took."""
        v = self.vehicle
        return [camera_feedback(picture, v.home, alt_rel_m=picture.alt_m, roll_rad=v.state.bank_rad,
                                yaw_rad=v.state.heading_rad)
                for picture in self.payload.step(now_s, v.position, v.state.alt_m)]
