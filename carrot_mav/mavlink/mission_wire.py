"""The mission protocol's wire form and timing: items <-> MISSION_ITEM_INT, result names,
and the timeouts and resends the client keeps to.

Owns the conversion of a ``MissionItem`` to and from its message, ``wire_form`` (what a
faithful vehicle gives back), ``MissionTiming`` and the MAV_MISSION numbers the client
reads. Pure: message objects are built and read, nothing is sent.

Wire form of x/y in MISSION_ITEM_INT: degrees x 1e7 in the global frames; in
MAV_FRAME_MISSION (and any non-global frame) params 5/6 go unscaled, rounded to
integers (mavlink.io "Param 5, 6 For Non-Positional Data"; QGroundControl does the
same). NaN, which an int32 cannot carry, goes out as 0. Params and z are float32 on
the wire. A legacy float MISSION_ITEM carries x/y as plain degrees.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.errors import MissionError
from carrot_mav.core.mission import MISSION_FRAMES, Frame, MissionItem

MAV_MISSION_ACCEPTED = mavlink2.MAV_MISSION_ACCEPTED
MAV_MISSION_INVALID_SEQUENCE = mavlink2.MAV_MISSION_INVALID_SEQUENCE
MAV_MISSION_OPERATION_CANCELLED = mavlink2.MAV_MISSION_OPERATION_CANCELLED
MAV_MISSION_TYPE_MISSION = mavlink2.MAV_MISSION_TYPE_MISSION
_INT32 = 2**31


def mission_result_name(result: int) -> str:
    """The MAV_MISSION_RESULT's name (``"MAV_MISSION_DENIED"``), or a numbered stand-in."""
    entry = mavlink2.enums["MAV_MISSION_RESULT"].get(int(result))
    return entry.name if entry is not None else f"MAV_MISSION_RESULT_{int(result)}"


@dataclass(frozen=True, kw_only=True, slots=True)
class MissionTiming:
    """Timeouts [s] and resends of the mission protocol (defaults: the MAVLink spec)."""

    timeout_s: float = 1.5
    item_timeout_s: float = 0.25
    retries: int = 5

    def __post_init__(self) -> None:
        if not (self.timeout_s > 0 and self.item_timeout_s > 0 and self.retries >= 0):
            raise ValueError(f"bad mission timing {self}")


SPEC_TIMING = MissionTiming()
"""The MAVLink spec's recommendation: 1.5 s, 0.25 s for download items, 5 resends."""

GLOBAL_FRAMES = frozenset(MISSION_FRAMES - {Frame.MISSION})
"""Frames whose x/y are latitude/longitude (degE7 in MISSION_ITEM_INT)."""


def _xy_scale(frame: int) -> float:
    return 1e7 if frame in GLOBAL_FRAMES else 1.0


def _to_int32(value: float, scale: float, seq: int, name: str) -> int:
    if math.isnan(value):
        return 0
    scaled = round(value * scale)
    if not -_INT32 <= scaled < _INT32:
        raise MissionError(f"item {seq}: {name} = {value} does not fit MISSION_ITEM_INT")
    return scaled


def _float32(value: float) -> float:
    result: float = struct.unpack("<f", struct.pack("<f", value))[0]
    return result


def item_to_message(
    item: MissionItem, *, target_system: int, target_component: int, mission_type: int = MAV_MISSION_TYPE_MISSION
) -> mavlink2.MAVLink_mission_item_int_message:
    """MISSION_ITEM_INT for ``item`` (see the module docstring for x/y)."""
    scale = _xy_scale(item.frame)
    return mavlink2.MAVLink_mission_item_int_message(
        target_system, target_component, item.seq, item.frame, item.command, int(item.current),
        int(item.autocontinue), item.param1, item.param2, item.param3, item.param4,
        _to_int32(item.lat_deg, scale, item.seq, "latitude/param5"),
        _to_int32(item.lon_deg, scale, item.seq, "longitude/param6"),
        item.alt_m, mission_type,
    )


def message_to_item(msg: Any) -> MissionItem:
    """MissionItem from MISSION_ITEM_INT (x/y degE7) or legacy MISSION_ITEM (x/y degrees)."""
    frame = int(msg.frame)
    scale = _xy_scale(frame) if msg.get_type() == "MISSION_ITEM_INT" else 1.0
    return MissionItem(
        seq=int(msg.seq), frame=frame, command=int(msg.command),
        param1=float(msg.param1), param2=float(msg.param2), param3=float(msg.param3), param4=float(msg.param4),
        lat_deg=msg.x / scale, lon_deg=msg.y / scale, alt_m=float(msg.z),
        autocontinue=bool(msg.autocontinue), current=bool(msg.current),
    )


def wire_form(item: MissionItem) -> MissionItem:
    """``item`` as a faithful vehicle gives it back: float32 params, int32 x/y."""
    scale = _xy_scale(item.frame)
    return MissionItem(
        seq=item.seq, frame=item.frame, command=item.command,
        param1=_float32(item.param1), param2=_float32(item.param2),
        param3=_float32(item.param3), param4=_float32(item.param4),
        lat_deg=_to_int32(item.lat_deg, scale, item.seq, "latitude/param5") / scale,
        lon_deg=_to_int32(item.lon_deg, scale, item.seq, "longitude/param6") / scale,
        alt_m=_float32(item.alt_m), autocontinue=item.autocontinue, current=item.current,
    )


@dataclass(frozen=True, kw_only=True, slots=True)
class MissionMessages:
    """The client's messages to one vehicle component, for one mission type."""

    target_system: int
    target_component: int
    mission_type: int = MAV_MISSION_TYPE_MISSION

    def count(self, count: int) -> Any:
        """MISSION_COUNT: an upload of ``count`` items begins."""
        return mavlink2.MAVLink_mission_count_message(
            self.target_system, self.target_component, count, self.mission_type
        )

    def request_list(self) -> Any:
        """MISSION_REQUEST_LIST: a download begins."""
        return mavlink2.MAVLink_mission_request_list_message(
            self.target_system, self.target_component, self.mission_type
        )

    def clear_all(self) -> Any:
        """MISSION_CLEAR_ALL."""
        return mavlink2.MAVLink_mission_clear_all_message(
            self.target_system, self.target_component, self.mission_type
        )

    def request(self, seq: int) -> Any:
        """MISSION_REQUEST_INT for item ``seq`` of a download."""
        return mavlink2.MAVLink_mission_request_int_message(
            self.target_system, self.target_component, seq, self.mission_type
        )

    def item(self, item: MissionItem) -> Any:
        """MISSION_ITEM_INT carrying ``item`` in an upload."""
        return item_to_message(
            item, target_system=self.target_system, target_component=self.target_component,
            mission_type=self.mission_type,
        )

    def ack(self, result: int) -> Any:
        """MISSION_ACK with MAV_MISSION_RESULT ``result``."""
        return mavlink2.MAVLink_mission_ack_message(
            self.target_system, self.target_component, result, self.mission_type
        )
