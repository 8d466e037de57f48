"""The companion's outgoing MAVLink messages, built from SI values.

One function per message the companion sends; each takes radians, metres and m/s and
does the unit conversion, the frame and the type mask in one place, exactly as
DESIGN.md's output profiles and AUTOPILOTS.md's measurements say. Pure: message
objects of the ardupilotmega MAVLink 2 dialect are returned, nothing is sent. Every
function refuses non-finite input (``ValueError``), so NaN or inf never reaches the wire.

``Target`` is the (system, component) the message is addressed to.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

# MAV_FRAME values
FRAME_GLOBAL = 0
FRAME_LOCAL_NED = 1
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT_INT = 11

YAW_RATE_TYPE_MASK = 0x5FB
"""SET_POSITION_TARGET_LOCAL_NED: use z and yaw rate only (all else ignored)."""

ALTITUDE_ONLY_TYPE_MASK = 0xDFB
"""SET_POSITION_TARGET_GLOBAL_INT: use the altitude only."""

POSITION_TYPE_MASK = 0xDF8
"""SET_POSITION_TARGET_GLOBAL_INT: use the position (lat, lon, alt) only: the ``course``
profile's setpoint, which PX4 flies to with its own lateral, altitude and airspeed control."""

ATTITUDE_TYPE_MASK = 0xC6
"""SET_ATTITUDE_TARGET as ArduPlane reads it (AUTOPILOTS.md): pitch and yaw rate
ignored (0x02, 0x04), throttle ignored (0x40: a clear bit makes ArduPlane apply the
thrust field, and thrust 0 cuts the motor), attitude bit 0x80 set (ArduPlane still
takes the quaternion's roll and leaves pitch to itself)."""

HARMLESS_THRUST = 0.5
"""Thrust field sent with the throttle-ignore bit set: never a zero that an autopilot
misreading the mask would apply as 'motor off'."""

MIN_LATERAL_ACCEL_M_S2 = 0.05
"""ArduPlane barely turns for GUIDED_CHANGE_HEADING param3 below this."""

SPEED_TYPE_AIRSPEED = 0
HEADING_TYPE_COURSE_OVER_GROUND = 0
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1

MAV_CMD_DO_SET_MODE = 176
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_REQUEST_MESSAGE = 512
MAV_CMD_GUIDED_CHANGE_SPEED = 43000
MAV_CMD_GUIDED_CHANGE_ALTITUDE = 43001
MAV_CMD_GUIDED_CHANGE_HEADING = 43002


@dataclass(frozen=True, kw_only=True, slots=True)
class Target:
    """The (system, component) a message is addressed to."""

    system: int
    component: int = 1


def message_id(name: str) -> int:
    """The MAVLink message id of ``name`` (``"HOME_POSITION"`` -> 242); ValueError if unknown."""
    try:
        return int(getattr(mavlink2, f"MAVLINK_MSG_ID_{name}"))
    except AttributeError:
        raise ValueError(f"unknown MAVLink message {name!r}") from None


def _finite(**values: float) -> None:
    for name, value in values.items():
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")


def _float32(value: float) -> float:
    result: float = struct.unpack("<f", struct.pack("<f", value))[0]
    return result


def heartbeat() -> mavlink2.MAVLink_heartbeat_message:
    """The companion's HEARTBEAT: an onboard controller, not an autopilot."""
    return mavlink2.MAVLink_heartbeat_message(
        type=mavlink2.MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot=mavlink2.MAV_AUTOPILOT_INVALID,
        base_mode=0,
        custom_mode=0,
        system_status=mavlink2.MAV_STATE_ACTIVE,
        mavlink_version=3,
    )


def yaw_rate_setpoint(
    target: Target, *, time_boot_ms: int, yaw_rate_rad_s: float, alt_above_origin_m: float
) -> mavlink2.MAVLink_set_position_target_local_ned_message:
    """``yaw-rate`` profile: frame LOCAL_NED (1, never 7), z = -(altitude above origin)."""
    _finite(yaw_rate_rad_s=yaw_rate_rad_s, alt_above_origin_m=alt_above_origin_m)
    return mavlink2.MAVLink_set_position_target_local_ned_message(
        time_boot_ms & 0xFFFFFFFF, target.system, target.component, FRAME_LOCAL_NED,
        YAW_RATE_TYPE_MASK, 0.0, 0.0, -alt_above_origin_m, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        0.0, yaw_rate_rad_s,
    )


def quaternion_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple[float, ...]:
    """(w, x, y, z) of the aerospace Z-Y-X rotation (yaw, then pitch, then roll)."""
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def attitude_setpoint(
    target: Target, *, time_boot_ms: int, roll_rad: float, yaw_rad: float
) -> mavlink2.MAVLink_set_attitude_target_message:
    """``attitude`` profile: a bank angle (roll only; pitch 0, yaw = current yaw).

    Mask 0xC6 with a harmless thrust: the autopilot keeps pitch and throttle.
    """
    _finite(roll_rad=roll_rad, yaw_rad=yaw_rad)
    q = quaternion_from_euler(roll_rad, 0.0, yaw_rad)
    return mavlink2.MAVLink_set_attitude_target_message(
        time_boot_ms & 0xFFFFFFFF, target.system, target.component, ATTITUDE_TYPE_MASK,
        list(q), 0.0, 0.0, 0.0, HARMLESS_THRUST,
    )


def altitude_setpoint(
    target: Target,
    *,
    time_boot_ms: int,
    alt_m: float,
    frame: int = FRAME_GLOBAL_RELATIVE_ALT_INT,
    lat_deg: float = 0.0,
    lon_deg: float = 0.0,
) -> mavlink2.MAVLink_set_position_target_global_int_message:
    """SET_POSITION_TARGET_GLOBAL_INT carrying only an altitude (all else masked)."""
    _finite(alt_m=alt_m, lat_deg=lat_deg, lon_deg=lon_deg)
    return mavlink2.MAVLink_set_position_target_global_int_message(
        time_boot_ms & 0xFFFFFFFF, target.system, target.component, frame,
        ALTITUDE_ONLY_TYPE_MASK, round(lat_deg * 1e7), round(lon_deg * 1e7), alt_m,
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    )


def position_setpoint(
    target: Target, *, time_boot_ms: int, lat_deg: float, lon_deg: float, alt_m: float,
    frame: int = FRAME_GLOBAL_RELATIVE_ALT_INT,
) -> mavlink2.MAVLink_set_position_target_global_int_message:
    """``course`` profile: SET_POSITION_TARGET_GLOBAL_INT with a position only (mask 0xDF8),
    altitude ``alt_m`` in ``frame`` (default: above home)."""
    _finite(lat_deg=lat_deg, lon_deg=lon_deg, alt_m=alt_m)
    if not (abs(lat_deg) <= 90.0 and abs(lon_deg) <= 180.0):
        raise ValueError(f"not a position: {lat_deg}, {lon_deg}")
    return mavlink2.MAVLink_set_position_target_global_int_message(
        time_boot_ms & 0xFFFFFFFF, target.system, target.component, frame,
        POSITION_TYPE_MASK, round(lat_deg * 1e7), round(lon_deg * 1e7), alt_m,
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    )


def command_long(
    target: Target, command: int, params: tuple[float, ...] = (), *, confirmation: int = 0
) -> mavlink2.MAVLink_command_long_message:
    """COMMAND_LONG with up to seven params (missing ones are 0)."""
    padded = tuple(float(p) for p in params) + (0.0,) * (7 - len(params))
    if len(padded) != 7:
        raise ValueError(f"COMMAND_LONG takes at most 7 params, got {len(params)}")
    _finite(**{f"param{i + 1}": p for i, p in enumerate(padded)})
    return mavlink2.MAVLink_command_long_message(
        target.system, target.component, int(command), confirmation & 0xFF, *padded
    )


def command_int(
    target: Target,
    command: int,
    params: tuple[float, ...] = (),
    *,
    frame: int = FRAME_GLOBAL,
    x: int = 0,
    y: int = 0,
    z: float = 0.0,
) -> mavlink2.MAVLink_command_int_message:
    """COMMAND_INT with up to four params, x/y as integers (degE7 in global frames) and z."""
    padded = tuple(float(p) for p in params) + (0.0,) * (4 - len(params))
    if len(padded) != 4:
        raise ValueError(f"COMMAND_INT takes at most 4 params, got {len(params)}")
    _finite(z=z, **{f"param{i + 1}": p for i, p in enumerate(padded)})
    return mavlink2.MAVLink_command_int_message(
        target.system, target.component, frame, int(command), 0, 0, *padded, int(x), int(y), z
    )


def set_mode_command(target: Target, custom_mode: int) -> mavlink2.MAVLink_command_long_message:
    """MAV_CMD_DO_SET_MODE: param1 = custom mode enabled, param2 = the mode number."""
    return command_long(target, MAV_CMD_DO_SET_MODE, (MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode))


def message_interval_command(
    target: Target, message_id: int, rate_hz: float, *, confirmation: int = 0
) -> mavlink2.MAVLink_command_long_message:
    """MAV_CMD_SET_MESSAGE_INTERVAL: param1 message id, param2 interval [us]."""
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    interval_us = round(1e6 / rate_hz)
    return command_long(
        target, MAV_CMD_SET_MESSAGE_INTERVAL, (message_id, interval_us), confirmation=confirmation
    )


def request_message_command(
    target: Target, message_id: int, *, confirmation: int = 0
) -> mavlink2.MAVLink_command_long_message:
    """MAV_CMD_REQUEST_MESSAGE: ask for one message ``message_id`` now."""
    return command_long(target, MAV_CMD_REQUEST_MESSAGE, (message_id,), confirmation=confirmation)


def request_data_stream(
    target: Target, stream_id: int, rate_hz: float, *, start: bool = True
) -> mavlink2.MAVLink_request_data_stream_message:
    """The legacy stream request (whole groups, integer Hz)."""
    _finite(rate_hz=rate_hz)
    return mavlink2.MAVLink_request_data_stream_message(
        target.system, target.component, stream_id, max(1, min(65535, round(rate_hz))), int(start)
    )


def change_speed_command(target: Target, airspeed_m_s: float) -> mavlink2.MAVLink_command_int_message:
    """MAV_CMD_GUIDED_CHANGE_SPEED, airspeed type (ArduPlane denies ground speed)."""
    _finite(airspeed_m_s=airspeed_m_s)
    if airspeed_m_s <= 0:
        raise ValueError(f"airspeed_m_s must be > 0, got {airspeed_m_s}")
    return command_int(target, MAV_CMD_GUIDED_CHANGE_SPEED, (SPEED_TYPE_AIRSPEED, airspeed_m_s, 0.0))


def change_altitude_command(
    target: Target, alt_m: float, *, frame: int = FRAME_GLOBAL_RELATIVE_ALT_INT
) -> mavlink2.MAVLink_command_int_message:
    """MAV_CMD_GUIDED_CHANGE_ALTITUDE: altitude in z, in ``frame``; rate 0 = the autopilot's."""
    _finite(alt_m=alt_m)
    return command_int(target, MAV_CMD_GUIDED_CHANGE_ALTITUDE, (0.0, 0.0, 0.0), frame=frame, z=alt_m)


def heading_param_deg(course_rad: float) -> float:
    """Course as MAVLink degrees in [0, 360), safe against float32 rounding up to 360."""
    _finite(course_rad=course_rad)
    deg = math.degrees(course_rad) % 360.0
    if deg >= 360.0 or _float32(deg) >= 360.0:
        deg = 0.0
    return deg


def change_heading_command(
    target: Target, course_rad: float, max_lateral_accel_m_s2: float
) -> mavlink2.MAVLink_command_int_message:
    """``heading`` profile: MAV_CMD_GUIDED_CHANGE_HEADING holding a course over ground.

    param1 0 = course over ground, param2 degrees in [0, 360), param3 the lateral
    acceleration limit [m/s^2], floored at 0.05 (ArduPlane barely turns below it).
    """
    _finite(max_lateral_accel_m_s2=max_lateral_accel_m_s2)
    accel = max(MIN_LATERAL_ACCEL_M_S2, max_lateral_accel_m_s2)
    return command_int(
        target,
        MAV_CMD_GUIDED_CHANGE_HEADING,
        (HEADING_TYPE_COURSE_OVER_GROUND, heading_param_deg(course_rad), accel),
    )
