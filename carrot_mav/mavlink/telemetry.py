"""Typed, SI-unit values decoded from the autopilot's MAVLink messages.

This is the only place where MAVLink's wire units (degE7, mm, cm/s, cdeg, ms) turn
into the program's units (degrees only for latitude/longitude, metres, m/s, radians,
seconds). There is exactly one decoder per message type, listed in ``DECODERS``.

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
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Any

from carrot_mav.core.geo import GeoPoint

# MAVLink enum values used here (common.xml); kept as plain numbers so that the
# decoders stay free of pymavlink.
MAV_TYPE_FIXED_WING = 1
MAV_TYPE_GCS = 6
MAV_TYPE_ONBOARD_CONTROLLER = 18
MAV_AUTOPILOT_GENERIC = 0
MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_INVALID = 8
MAV_AUTOPILOT_PX4 = 12
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
UINT16_UNKNOWN = 65535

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


PLANE_MODES = {
    "MANUAL": 0,
    "CIRCLE": 1,
    "STABILIZE": 2,
    "FBWA": 5,
    "FBWB": 6,
    "CRUISE": 7,
    "AUTO": 10,
    "RTL": 11,
    "LOITER": 12,
    "TAKEOFF": 13,
    "GUIDED": 15,
    "INITIALISING": 16,
}
"""ArduPlane custom_mode numbers (ArduPlane mode.h), used by the fake vehicle too."""

PLANE_MODE_NAMES = {number: name for name, number in PLANE_MODES.items()}


def plane_mode_name(custom_mode: int) -> str:
    return PLANE_MODE_NAMES.get(int(custom_mode), f"MODE_{int(custom_mode)}")


class AutopilotKind(str, Enum):
    """Which flight stack the vehicle's heartbeat names."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"
    GENERIC = "generic"
    OTHER = "other"

    @classmethod
    def from_mav_autopilot(cls, value: int) -> AutopilotKind:
        return {
            MAV_AUTOPILOT_ARDUPILOTMEGA: cls.ARDUPILOT,
            MAV_AUTOPILOT_PX4: cls.PX4,
            MAV_AUTOPILOT_GENERIC: cls.GENERIC,
        }.get(int(value), cls.OTHER)


@dataclass(frozen=True, kw_only=True, slots=True)
class Heartbeat:
    """HEARTBEAT of one component."""

    system_id: int
    component_id: int
    mav_type: int
    autopilot: int
    base_mode: int
    custom_mode: int
    system_status: int

    @property
    def armed(self) -> bool:
        return bool(self.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def mode_name(self) -> str:
        """ArduPlane's name for ``custom_mode`` (both personalities use its numbering)."""
        return plane_mode_name(self.custom_mode)

    @property
    def is_autopilot_candidate(self) -> bool:
        """True for a flight controller's heartbeat (not a GCS, companion or INVALID)."""
        return (
            self.mav_type not in (MAV_TYPE_GCS, MAV_TYPE_ONBOARD_CONTROLLER)
            and self.autopilot != MAV_AUTOPILOT_INVALID
        )


@dataclass(frozen=True, kw_only=True, slots=True)
class VehicleInfo:
    """Who the link is talking to, from the autopilot's first heartbeat."""

    system_id: int
    component_id: int
    autopilot: AutopilotKind
    mav_type: int

    @property
    def is_fixed_wing(self) -> bool:
        return self.mav_type == MAV_TYPE_FIXED_WING

    @property
    def keeps_own_home(self) -> bool:
        """ArduPilot discards an uploaded item 0 and reports its own home there."""
        return self.autopilot is AutopilotKind.ARDUPILOT

    def as_dict(self) -> dict[str, Any]:
        return {
            "system_id": self.system_id,
            "component_id": self.component_id,
            "autopilot": self.autopilot.value,
            "mav_type": self.mav_type,
            "fixed_wing": self.is_fixed_wing,
        }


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
        return math.hypot(self.vn_m_s, self.ve_m_s)

    @property
    def course_rad(self) -> float:
        """Course over ground in [-pi, pi] (0 when standing still)."""
        return math.atan2(self.ve_m_s, self.vn_m_s)

    def geo(self) -> GeoPoint:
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
        return self.result == 0

    @property
    def result_name(self) -> str:
        return MAV_RESULT_NAMES.get(self.result, f"RESULT_{self.result}")


@dataclass(frozen=True, kw_only=True, slots=True)
class StatusText:
    severity: int
    text: str


@dataclass(frozen=True, kw_only=True, slots=True)
class MissionCurrent:
    seq: int


@dataclass(frozen=True, kw_only=True, slots=True)
class MissionItemReached:
    seq: int


def _finite(name: str, *values: float) -> None:
    for value in values:
        if not math.isfinite(value):
            raise ValueError(f"{name}: non-finite value {value!r}")


def _check_lat_lon(name: str, lat_deg: float, lon_deg: float) -> None:
    if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0):
        raise ValueError(f"{name}: position out of range ({lat_deg}, {lon_deg})")


def decode_heartbeat(msg: Any) -> Heartbeat:
    return Heartbeat(
        system_id=int(msg.get_srcSystem()),
        component_id=int(msg.get_srcComponent()),
        mav_type=int(msg.type),
        autopilot=int(msg.autopilot),
        base_mode=int(msg.base_mode),
        custom_mode=int(msg.custom_mode),
        system_status=int(msg.system_status),
    )


def decode_global_position_int(msg: Any) -> Position:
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
    lat_deg = msg.latitude * 1e-7
    lon_deg = msg.longitude * 1e-7
    _check_lat_lon("HOME_POSITION", lat_deg, lon_deg)
    return GeoPoint(lat_deg=lat_deg, lon_deg=lon_deg, alt_m=msg.altitude / 1000.0)


def decode_command_ack(msg: Any) -> CommandAck:
    return CommandAck(command=int(msg.command), result=int(msg.result))


def decode_statustext(msg: Any) -> StatusText:
    text = msg.text
    if isinstance(text, (bytes, bytearray)):
        text = text.decode("utf-8", errors="replace")
    return StatusText(severity=int(msg.severity), text=str(text).rstrip("\x00"))


def decode_mission_current(msg: Any) -> MissionCurrent:
    return MissionCurrent(seq=int(msg.seq))


def decode_mission_item_reached(msg: Any) -> MissionItemReached:
    return MissionItemReached(seq=int(msg.seq))


Telemetry = (
    Heartbeat
    | Position
    | Attitude
    | VfrHud
    | GeoPoint
    | CommandAck
    | StatusText
    | MissionCurrent
    | MissionItemReached
)

DECODERS: dict[str, Callable[[Any], Telemetry]] = {
    "HEARTBEAT": decode_heartbeat,
    "GLOBAL_POSITION_INT": decode_global_position_int,
    "ATTITUDE": decode_attitude,
    "VFR_HUD": decode_vfr_hud,
    "HOME_POSITION": decode_home_position,
    "COMMAND_ACK": decode_command_ack,
    "STATUSTEXT": decode_statustext,
    "MISSION_CURRENT": decode_mission_current,
    "MISSION_ITEM_REACHED": decode_mission_item_reached,
}
"""Message name -> its one decoder."""


def decode(msg: Any) -> Telemetry | None:
    """Typed value of ``msg``, or None for a message type without a decoder.

    Raises ValueError when the message's values cannot be true.
    """
    decoder = DECODERS.get(msg.get_type())
    return None if decoder is None else decoder(msg)
