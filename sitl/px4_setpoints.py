"""Offboard setpoint messages as the ``px4`` personality reads them: message -> OffboardSetpoint.

- SET_POSITION_TARGET_LOCAL_NED: frame LOCAL_NED (1): x / y (both used and finite) make a
  ``position`` at (x, y) north / east of home, z (if used) its altitude -z above home;
  otherwise a used velocity (vx / vy) makes a ``velocity`` (also in BODY_NED, 8); otherwise
  a used z, yaw, yaw rate or acceleration makes a ``partial``. Other frames: ignored.
- SET_POSITION_TARGET_GLOBAL_INT: frames GLOBAL_INT (5, AMSL), GLOBAL_RELATIVE_ALT_INT (6)
  and GLOBAL_TERRAIN_ALT_INT (11, taken as relative): the same with lat / lon in degE7.
- SET_ATTITUDE_TARGET: with the attitude used (bit 0x80 clear), an ``attitude``: roll and
  pitch from the quaternion, the thrust field as the throttle, and THROTTLE_IGNORE (0x40)
  read as PX4 reads it: zero thrust. Body rates alone are not flown here (``partial``).
A message with nothing usable (every field ignored or non-finite) gives None and does not
count as a setpoint. No clock: the arrival time is an argument.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.geo import GeoPoint, PointNE
from sitl.px4_offboard import OffboardSetpoint
from sitl.setpoints import quaternion_roll_pitch

M = mavlink2
_X, _Y, _Z = (M.POSITION_TARGET_TYPEMASK_X_IGNORE, M.POSITION_TARGET_TYPEMASK_Y_IGNORE,
              M.POSITION_TARGET_TYPEMASK_Z_IGNORE)
_VX, _VY = M.POSITION_TARGET_TYPEMASK_VX_IGNORE, M.POSITION_TARGET_TYPEMASK_VY_IGNORE
_ACCEL = (M.POSITION_TARGET_TYPEMASK_AX_IGNORE | M.POSITION_TARGET_TYPEMASK_AY_IGNORE
          | M.POSITION_TARGET_TYPEMASK_AZ_IGNORE)
_YAW, _YAW_RATE = M.POSITION_TARGET_TYPEMASK_YAW_IGNORE, M.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
_RATES = (M.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE | M.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
          | M.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
_LOCAL_FRAMES = (M.MAV_FRAME_LOCAL_NED,)
_VELOCITY_FRAMES = (M.MAV_FRAME_LOCAL_NED, M.MAV_FRAME_BODY_NED)
_GLOBAL_FRAMES = (M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT)


def _used(mask: int, bits: int, *values: float) -> bool:
    return not mask & bits and all(math.isfinite(v) for v in values)


def _kind(mask: int, has_xy: bool, msg, velocity_ok: bool) -> str | None:
    """The setpoint kind of a position-target message (see the module doc)."""
    if has_xy:
        return "position"
    if velocity_ok and (_used(mask, _VX, msg.vx) or _used(mask, _VY, msg.vy)):
        return "velocity"
    if (_used(mask, _Z, msg.z if hasattr(msg, "z") else msg.alt) or _used(mask, _YAW, msg.yaw)
            or _used(mask, _YAW_RATE, msg.yaw_rate) or (mask & _ACCEL) != _ACCEL):
        return "partial"
    return None


def local_ned(msg, time_s: float) -> OffboardSetpoint | None:
    """A SET_POSITION_TARGET_LOCAL_NED as a setpoint, or None."""
    frame, mask = int(msg.coordinate_frame), int(msg.type_mask)
    if frame not in _VELOCITY_FRAMES:
        return None
    has_xy = frame in _LOCAL_FRAMES and _used(mask, _X | _Y, msg.x, msg.y)
    kind = _kind(mask, has_xy, msg, velocity_ok=True)
    if kind is None:
        return None
    alt = -float(msg.z) if frame in _LOCAL_FRAMES and _used(mask, _Z, msg.z) else None
    point = PointNE(north_m=float(msg.x), east_m=float(msg.y)) if kind == "position" else None
    return OffboardSetpoint(kind=kind, time_s=time_s, point=point, alt_m=alt if kind == "position" else None)


def global_int(msg, time_s: float, home: GeoPoint, local) -> OffboardSetpoint | None:
    """A SET_POSITION_TARGET_GLOBAL_INT as a setpoint, or None (``local(lat, lon)`` -> PointNE)."""
    frame, mask = int(msg.coordinate_frame), int(msg.type_mask)
    if frame not in _GLOBAL_FRAMES:
        return None
    lat, lon = msg.lat_int * 1e-7, msg.lon_int * 1e-7
    has_xy = _used(mask, _X | _Y, lat, lon) and abs(lat) <= 90.0 and abs(lon) <= 180.0
    kind = _kind(mask, has_xy, msg, velocity_ok=True)
    if kind != "position":
        return None if kind is None else OffboardSetpoint(kind=kind, time_s=time_s)
    alt = None
    if _used(mask, _Z, msg.alt):
        alt = float(msg.alt) - (home.alt_m if frame == M.MAV_FRAME_GLOBAL_INT else 0.0)
    return OffboardSetpoint(kind="position", time_s=time_s, point=local(lat, lon), alt_m=alt)


def attitude_target(msg, time_s: float) -> OffboardSetpoint | None:
    """A SET_ATTITUDE_TARGET as a setpoint, or None."""
    mask = int(msg.type_mask)
    if mask & M.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE:
        return OffboardSetpoint(kind="partial", time_s=time_s) if (mask & _RATES) != _RATES else None
    angles = quaternion_roll_pitch(list(msg.q))
    if angles is None:
        return None
    thrust = 0.0
    if not mask & M.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE:
        if not math.isfinite(msg.thrust):
            return None
        thrust = min(max(float(msg.thrust), 0.0), 1.0)
    return OffboardSetpoint(kind="attitude", time_s=time_s, roll_rad=angles[0], pitch_rad=angles[1], thrust=thrust)
