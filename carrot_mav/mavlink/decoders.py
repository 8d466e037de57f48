"""The autopilot's state and reply messages as typed SI values: one decoder per message type.

Owns the wire-unit conversion (degE7, mm, cm/s, cdeg, ms -> degrees for latitude and
longitude only, metres, m/s, radians, seconds) of GLOBAL_POSITION_INT, ATTITUDE,
VFR_HUD, HOME_POSITION, COMMAND_ACK, STATUSTEXT, MISSION_CURRENT and
MISSION_ITEM_REACHED. The heartbeat, the vehicle's identity and the table that picks a
decoder by message name are in ``carrot_mav.mavlink.telemetry``.

A decoder takes a pymavlink message object (any object with the message's field
names works: the decoders never import pymavlink) and returns a frozen value, or
raises ``ValueError`` when the message carries values that cannot be true (latitude
out of range, NaN attitude): the link counts those as bad packets and drops them, so
nothing computed from them can reach the wire.

Frames and signs (DESIGN.md): north-east-down velocities; yaw, heading and course
from north, clockwise positive; roll positive = right wing down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from carrot_mav.core.geo import GeoPoint

UINT16_UNKNOWN = 65535
"""GLOBAL_POSITION_INT.hdg when the vehicle does not know its heading."""

MAV_RESULT_NAMES = {
    0: "ACCEPTED",
    1: "TEMPORARILY_REJECTED",
    2: "DENIED",
    3: "UNSUPPORTED",
    4: "FAILED",
    5: "IN_PROGRESS",
    6: "CANCELLED",
    7: "COMMAND_LONG_ONLY",
    8: "COMMAND_INT_ONLY",
    9: "COMMAND_UNSUPPORTED_MAV_FRAME",
}
"""MAV_RESULT number -> its name without the ``MAV_RESULT_`` prefix (common.xml)."""


@dataclass(frozen=True, kw_only=True, slots=True)
class Position:
    """GLOBAL_POSITION_INT: fused position and NED ground velocity.

    ``heading_rad`` is None when the vehicle does not know it.
    """

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    rel_alt_m: float
    vn_m_s: float
    ve_m_s: float
    vd_m_s: float
    heading_rad: float | None
    time_boot_s: float

    @property
    def ground_speed_m_s(self) -> float:
        """Horizontal speed over ground [m/s]."""
        return math.hypot(self.vn_m_s, self.ve_m_s)

    @property
    def course_rad(self) -> float:
        """Course over ground in [-pi, pi] (0 when standing still)."""
        return math.atan2(self.ve_m_s, self.vn_m_s)

    def geo(self) -> GeoPoint:
        """The position as a GeoPoint (height above mean sea level)."""
        return GeoPoint(lat_deg=self.lat_deg, lon_deg=self.lon_deg, alt_m=self.alt_amsl_m)


@dataclass(frozen=True, kw_only=True, slots=True)
class Attitude:
    """ATTITUDE: Euler angles [rad] and body rates [rad/s]."""

    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    rollspeed_rad_s: float
    pitchspeed_rad_s: float
    yawspeed_rad_s: float
    time_boot_s: float


@dataclass(frozen=True, kw_only=True, slots=True)
class VfrHud:
    """VFR_HUD: what a pilot's head-up display shows."""

    airspeed_m_s: float
    groundspeed_m_s: float
    heading_rad: float
    throttle_frac: float
    alt_m: float
    climb_m_s: float


@dataclass(frozen=True, kw_only=True, slots=True)
class CommandAck:
    """COMMAND_ACK for one MAV_CMD."""

    command: int
    result: int

    @property
    def accepted(self) -> bool:
        """True for MAV_RESULT_ACCEPTED."""
        return self.result == 0

    @property
    def result_name(self) -> str:
        """The MAV_RESULT's name (``"DENIED"``), ``RESULT_<n>`` for an unknown one."""
        return MAV_RESULT_NAMES.get(self.result, f"RESULT_{self.result}")


@dataclass(frozen=True, kw_only=True, slots=True)
class StatusText:
    """STATUSTEXT: a line of text from the vehicle and its MAV_SEVERITY; ``chunk_id`` (0 = not
    chunked) and ``chunk_seq`` place it in a longer text (see carrot_mav.mavlink.texts)."""

    severity: int
    text: str
    chunk_id: int = 0
    chunk_seq: int = 0


@dataclass(frozen=True, kw_only=True, slots=True)
class MissionCurrent:
    """MISSION_CURRENT: the mission item the vehicle is flying to; ``total``: the items it
    holds (home excluded), None when the message does not say (0 or no field; 65535 = no
    mission is 0 here); ``mission_id``: the mission's checksum, None when not given."""

    seq: int
    total: int | None = None
    mission_id: int | None = None


@dataclass(frozen=True, kw_only=True, slots=True)
class MissionItemReached:
    """MISSION_ITEM_REACHED: the mission item the vehicle has just reached."""

    seq: int


def _finite(name: str, *values: float) -> None:
    for value in values:
        if not math.isfinite(value):
            raise ValueError(f"{name}: non-finite value {value!r}")


def _check_lat_lon(name: str, lat_deg: float, lon_deg: float) -> None:
    if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0):
        raise ValueError(f"{name}: position out of range ({lat_deg}, {lon_deg})")


def decode_global_position_int(msg: Any) -> Position:
    """GLOBAL_POSITION_INT (degE7, mm, cm/s, cdeg, ms) -> Position; ValueError off the globe."""
    lat_deg = msg.lat * 1e-7
    lon_deg = msg.lon * 1e-7
    _check_lat_lon("GLOBAL_POSITION_INT", lat_deg, lon_deg)
    heading = None if msg.hdg == UINT16_UNKNOWN else math.radians(msg.hdg / 100.0)
    return Position(
        lat_deg=lat_deg,
        lon_deg=lon_deg,
        alt_amsl_m=msg.alt / 1000.0,
        rel_alt_m=msg.relative_alt / 1000.0,
        vn_m_s=msg.vx / 100.0,
        ve_m_s=msg.vy / 100.0,
        vd_m_s=msg.vz / 100.0,
        heading_rad=heading,
        time_boot_s=msg.time_boot_ms / 1000.0,
    )


def decode_attitude(msg: Any) -> Attitude:
    """ATTITUDE -> Attitude; ValueError for a non-finite angle or rate."""
    values = (msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed, msg.yawspeed)
    _finite("ATTITUDE", *values)
    return Attitude(
        roll_rad=float(msg.roll),
        pitch_rad=float(msg.pitch),
        yaw_rad=float(msg.yaw),
        rollspeed_rad_s=float(msg.rollspeed),
        pitchspeed_rad_s=float(msg.pitchspeed),
        yawspeed_rad_s=float(msg.yawspeed),
        time_boot_s=msg.time_boot_ms / 1000.0,
    )


def decode_vfr_hud(msg: Any) -> VfrHud:
    """VFR_HUD (heading in degrees, throttle in percent) -> VfrHud."""
    _finite("VFR_HUD", msg.airspeed, msg.groundspeed, msg.alt, msg.climb)
    return VfrHud(
        airspeed_m_s=float(msg.airspeed),
        groundspeed_m_s=float(msg.groundspeed),
        heading_rad=math.radians(msg.heading),
        throttle_frac=msg.throttle / 100.0,
        alt_m=float(msg.alt),
        climb_m_s=float(msg.climb),
    )


def decode_home_position(msg: Any) -> GeoPoint:
    """HOME_POSITION (degE7, mm) -> GeoPoint (height above mean sea level)."""
    lat_deg = msg.latitude * 1e-7
    lon_deg = msg.longitude * 1e-7
    _check_lat_lon("HOME_POSITION", lat_deg, lon_deg)
    return GeoPoint(lat_deg=lat_deg, lon_deg=lon_deg, alt_m=msg.altitude / 1000.0)


def decode_command_ack(msg: Any) -> CommandAck:
    """COMMAND_ACK -> CommandAck."""
    return CommandAck(command=int(msg.command), result=int(msg.result))


def decode_statustext(msg: Any) -> StatusText:
    """STATUSTEXT -> StatusText (bytes decoded as UTF-8, trailing NULs dropped)."""
    text = msg.text
    if isinstance(text, (bytes, bytearray)):
        text = text.decode("utf-8", errors="replace")
    return StatusText(severity=int(msg.severity), text=str(text).rstrip("\x00"),
                      chunk_id=int(getattr(msg, "id", 0) or 0), chunk_seq=int(getattr(msg, "chunk_seq", 0) or 0))


def decode_mission_current(msg: Any) -> MissionCurrent:
    """MISSION_CURRENT -> MissionCurrent."""
    total = int(getattr(msg, "total", 0) or 0)
    mission_id = int(getattr(msg, "mission_id", 0) or 0)
    return MissionCurrent(seq=int(msg.seq), total=0 if total == UINT16_UNKNOWN else (total or None),
                          mission_id=mission_id or None)


def decode_mission_item_reached(msg: Any) -> MissionItemReached:
    """MISSION_ITEM_REACHED -> MissionItemReached."""
    return MissionItemReached(seq=int(msg.seq))
