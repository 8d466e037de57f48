"""Who the vehicle is, from its HEARTBEAT, and the one table of message decoders.

Owns the heartbeat's decoding (``Heartbeat``), the autopilot's identity
(``AutopilotKind``, ``VehicleInfo``) and ``DECODERS``: message name -> its one decoder,
with ``decode`` as the entry point. The other messages' values and decoders (position,
attitude, HUD, home, ACK, text, mission progress) are in ``carrot_mav.mavlink.decoders``.
Mode numbers and names come from ``carrot_mav.core.modes``.

Like the decoders, nothing here imports pymavlink: any object with the message's
field names (and ``get_srcSystem`` / ``get_srcComponent`` for a heartbeat) works.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import Any

from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.modes import arduplane_mode_name
from carrot_mav.mavlink.decoders import (
    Attitude,
    CommandAck,
    MissionCurrent,
    MissionItemReached,
    Position,
    StatusText,
    VfrHud,
    decode_attitude,
    decode_command_ack,
    decode_global_position_int,
    decode_home_position,
    decode_mission_current,
    decode_mission_item_reached,
    decode_statustext,
    decode_vfr_hud,
)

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


class AutopilotKind(str, Enum):
    """Which flight stack the vehicle's heartbeat names."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"
    GENERIC = "generic"
    OTHER = "other"

    @classmethod
    def from_mav_autopilot(cls, value: int) -> AutopilotKind:
        """The kind for a HEARTBEAT.autopilot (MAV_AUTOPILOT) number; OTHER if unknown."""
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
        """True when the base mode's safety-armed flag is set."""
        return bool(self.base_mode & MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def mode_name(self) -> str:
        """ArduPlane's name for ``custom_mode`` (both personalities use its numbering)."""
        return arduplane_mode_name(self.custom_mode)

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
        """True when the heartbeat says MAV_TYPE_FIXED_WING."""
        return self.mav_type == MAV_TYPE_FIXED_WING

    @property
    def keeps_own_home(self) -> bool:
        """ArduPilot discards an uploaded item 0 and reports its own home there."""
        return self.autopilot is AutopilotKind.ARDUPILOT

    @property
    def has_home_item(self) -> bool:
        """The vehicle numbers its mission with home as item 0 (PX4 does not: its item 0 is
        the first mission item, see carrot_mav.core.numbering)."""
        return self.autopilot is not AutopilotKind.PX4

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {
            "system_id": self.system_id,
            "component_id": self.component_id,
            "autopilot": self.autopilot.value,
            "mav_type": self.mav_type,
            "fixed_wing": self.is_fixed_wing,
        }


def decode_heartbeat(msg: Any) -> Heartbeat:
    """HEARTBEAT -> Heartbeat, with the sender's system and component ids."""
    return Heartbeat(
        system_id=int(msg.get_srcSystem()),
        component_id=int(msg.get_srcComponent()),
        mav_type=int(msg.type),
        autopilot=int(msg.autopilot),
        base_mode=int(msg.base_mode),
        custom_mode=int(msg.custom_mode),
        system_status=int(msg.system_status),
    )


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
"""Any value a decoder returns."""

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
