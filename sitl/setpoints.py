"""Guided setpoint messages, decoded the way each personality's autopilot reads them.

- SET_POSITION_TARGET_LOCAL_NED: generic = frame 1 only, type_mask honoured (z -> target
  altitude -(z) above home, yaw rate -> turn rate); arduplane = frame 7 only, only z, which
  moves the altitude target by -z, with a STATUSTEXT "Change alt to ..." (AUTOPILOTS.md).
- SET_POSITION_TARGET_GLOBAL_INT: both use only the altitude (as ArduPlane).
- SET_ATTITUDE_TARGET: ArduPlane's reading of the mask: roll from the quaternion always;
  0x80 clear also forces pitch; 0x40 clear applies the thrust field as throttle.
All are ignored outside GUIDED. Non-finite values are ignored, never flown.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.modes import ArduPlaneMode
from sitl.vehicle import Vehicle

M = mavlink2
_IGNORE_Z = M.POSITION_TARGET_TYPEMASK_Z_IGNORE
_IGNORE_YAW_RATE = M.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
_IGNORE_THROTTLE = M.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE
_IGNORE_ATTITUDE = M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
_AMSL_FRAMES = (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT)
_TERRAIN_FRAMES = (M.MAV_FRAME_GLOBAL_TERRAIN_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def alt_above_home(vehicle: Vehicle, alt_m: float, frame: int) -> float:
    """An altitude in a MAVLink frame, as metres above home (terrain frames: above the ground
    under the aircraft now, sitl/terrain.py)."""
    if frame in _TERRAIN_FRAMES:
        return vehicle.ground_above_home_m() + alt_m
    return alt_m - vehicle.home.alt_m if frame in _AMSL_FRAMES else alt_m


def set_alt_in_frame(vehicle: Vehicle, alt_m: float, frame: int) -> None:
    """A new altitude target in a MAVLink frame: one above terrain follows the ground."""
    if frame in _TERRAIN_FRAMES:
        vehicle.set_terrain_alt_target(alt_m)
    else:
        vehicle.set_alt_target(alt_above_home(vehicle, alt_m, frame))


def local_ned(vehicle: Vehicle, msg, obeys_yaw_rate: bool) -> str | None:
    """Apply a SET_POSITION_TARGET_LOCAL_NED; returns a STATUSTEXT to send, if any."""
    if vehicle.mode != ArduPlaneMode.GUIDED:
        return None
    frame, mask = int(msg.coordinate_frame), int(msg.type_mask)
    if not obeys_yaw_rate:
        if frame == M.MAV_FRAME_LOCAL_OFFSET_NED and _finite(msg.z):
            vehicle.set_alt_target(vehicle.alt_target_m - float(msg.z))
            return f"Change alt to {vehicle.alt_target_m:.1f}"
        return None
    if frame != M.MAV_FRAME_LOCAL_NED:
        return None
    if not mask & _IGNORE_Z and _finite(msg.z):
        vehicle.set_alt_target(-float(msg.z))
    if not mask & _IGNORE_YAW_RATE and _finite(msg.yaw_rate):
        vehicle.set_yaw_rate(float(msg.yaw_rate))
    return None


def global_int(vehicle: Vehicle, msg) -> None:
    """SET_POSITION_TARGET_GLOBAL_INT: only the altitude is used."""
    if vehicle.mode != ArduPlaneMode.GUIDED or int(msg.type_mask) & _IGNORE_Z or not _finite(msg.alt):
        return
    set_alt_in_frame(vehicle, float(msg.alt), int(msg.coordinate_frame))


def quaternion_roll_pitch(q) -> tuple[float, float] | None:
    """Roll and pitch [rad] of a (w, x, y, z) quaternion; None if it is not usable."""
    if len(q) != 4 or not _finite(*q):
        return None
    norm = math.sqrt(sum(c * c for c in q))
    if norm < 0.5:
        return None
    w, x, y, z = (c / norm for c in q)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return roll, pitch


def attitude_target(vehicle: Vehicle, msg) -> None:
    """SET_ATTITUDE_TARGET, read as ArduPlane reads it."""
    if vehicle.mode != ArduPlaneMode.GUIDED:
        return
    angles = quaternion_roll_pitch(list(msg.q))
    if angles is None:
        return
    roll, pitch = angles
    mask = int(msg.type_mask)
    forced_pitch = None if mask & _IGNORE_ATTITUDE else pitch
    thrust = None
    if not mask & _IGNORE_THROTTLE:
        if not _finite(msg.thrust):
            return
        thrust = min(max(float(msg.thrust), 0.0), 1.0)
    vehicle.set_attitude(roll, forced_pitch, thrust)

