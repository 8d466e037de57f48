"""Mission items on the wire: MISSION_ITEM_INT / MISSION_ITEM <-> carrot_mav MissionItem.

The only place in sitl where degE7 appears. x / y are latitude / longitude in the global
frames (degE7 in MISSION_ITEM_INT, degrees in MISSION_ITEM); in MAV_FRAME_MISSION (2) they
are plain parameters 5 and 6, carried unscaled (as QGroundControl sends them). NaN cannot
travel in an int32: an item whose x / y is NaN goes out as 0 in MISSION_ITEM_INT.

A received item is refused, naming the field (MAV_MISSION_INVALID_PARAM1..7), for: an
infinite value anywhere; NaN in a param the vehicle flies by (``FLOWN_PARAMS``: a waypoint's
acceptance radius, a loiter's turns, time and radius, DO_JUMP's target and repeats,
DO_CHANGE_SPEED's speed); a NaN or out-of-range latitude / longitude of a command that flies
to a position, in a global frame; a NaN altitude, or one of 83 km or more in size, for a
command that carries one (both as ArduPilot, AP_Mission.cpp: LOCATION_ALT_MAX_M). NaN where
the vehicle reads nothing (a waypoint's yaw or hold time, a loiter's exit heading: fields
QGroundControl leaves null) is stored and read back as sent.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.mission import (
    FRAME_CANONICAL,
    MISSION_FRAMES,
    NAV_POSITION_COMMANDS,
    Cmd,
    Frame,
    MissionItem,
    is_known_command,
)

GLOBAL_FRAMES = frozenset(MISSION_FRAMES - {Frame.MISSION})
"""Frames whose x / y are latitude / longitude."""
ALT_LIMIT_M = 83_000.0
"""Largest altitude magnitude an item may carry [m] (ArduPilot: LOCATION_ALT_MAX_M)."""
ALTITUDE_COMMANDS = frozenset(NAV_POSITION_COMMANDS | {Cmd.NAV_TAKEOFF, Cmd.NAV_LAND,
                                                        Cmd.NAV_CONTINUE_AND_CHANGE_ALT})
"""Commands whose param7 is an altitude the vehicle may fly to."""
FLOWN_PARAMS: dict[int, tuple[int, ...]] = {
    Cmd.NAV_WAYPOINT: (2,),
    Cmd.NAV_SPLINE_WAYPOINT: (2,),
    Cmd.NAV_LOITER_UNLIM: (3,),
    Cmd.NAV_LOITER_TURNS: (1, 3),
    Cmd.NAV_LOITER_TIME: (1, 3),
    Cmd.NAV_LOITER_TO_ALT: (2,),
    Cmd.DO_JUMP: (1, 2),
    Cmd.DO_CHANGE_SPEED: (2,),
}
"""The params (1-4) of each command that the vehicle's AUTO reads: never NaN."""
STORED_IN_LOCATION = frozenset({16, 17, 18, 19, 20, 21, 22, 30, 31, 82, 84, 85, 92, 94, 179, 188, 189, 191,
                                195, 201})
"""Commands ArduPilot stores with a location (AP_Mission::stored_in_location, plus RTL and
DO_SET_ROI_LOCATION): the others keep no frame."""
_INT32_MAX = 2**31 - 1
_PARAM_ERRORS = (
    mavlink2.MAV_MISSION_INVALID_PARAM1,
    mavlink2.MAV_MISSION_INVALID_PARAM2,
    mavlink2.MAV_MISSION_INVALID_PARAM3,
    mavlink2.MAV_MISSION_INVALID_PARAM4,
)


def _scale(frame: int, is_int: bool) -> float:
    return 1e-7 if is_int and frame in GLOBAL_FRAMES else 1.0


def _param_error(command: int, params: tuple[float, ...]) -> int | None:
    flown = FLOWN_PARAMS.get(command, ())
    for number, (value, error) in enumerate(zip(params, _PARAM_ERRORS), start=1):
        if math.isinf(value) or (math.isnan(value) and number in flown):
            return error
    return None


def _position_error(frame: int, command: int, lat: float, lon: float, alt: float) -> int | None:
    if math.isinf(lat):
        return mavlink2.MAV_MISSION_INVALID_PARAM5_X
    if math.isinf(lon):
        return mavlink2.MAV_MISSION_INVALID_PARAM6_Y
    if math.isinf(alt) or (command in ALTITUDE_COMMANDS and not abs(alt) < ALT_LIMIT_M):
        return mavlink2.MAV_MISSION_INVALID_PARAM7
    if frame in GLOBAL_FRAMES:
        needs_position = command in NAV_POSITION_COMMANDS
        if (math.isnan(lat) and needs_position) or abs(lat) > 90.0:
            return mavlink2.MAV_MISSION_INVALID_PARAM5_X
        if (math.isnan(lon) and needs_position) or abs(lon) > 180.0:
            return mavlink2.MAV_MISSION_INVALID_PARAM6_Y
    return None


def decode_item(msg) -> tuple[MissionItem | None, int]:
    """A received MISSION_ITEM_INT or MISSION_ITEM as (item, MAV_MISSION_ACCEPTED), or
    (None, the MAV_MISSION_RESULT that says what is wrong with it)."""
    is_int = msg.get_type() == "MISSION_ITEM_INT"
    frame, command = int(msg.frame), int(msg.command)
    if frame not in MISSION_FRAMES:
        return None, mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
    if not is_known_command(command):
        return None, mavlink2.MAV_MISSION_UNSUPPORTED
    params = (float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4))
    scale = _scale(frame, is_int)
    lat, lon, alt = float(msg.x) * scale, float(msg.y) * scale, float(msg.z)
    error = _param_error(command, params) or _position_error(frame, command, lat, lon, alt)
    if error is not None:
        return None, error
    item = MissionItem(seq=int(msg.seq), frame=frame, command=command, param1=params[0], param2=params[1],
                       param3=params[2], param4=params[3], lat_deg=lat, lon_deg=lon, alt_m=alt,
                       autocontinue=bool(msg.autocontinue), current=bool(msg.current))
    return item, mavlink2.MAV_MISSION_ACCEPTED


def _to_int32(value: float) -> int:
    if math.isnan(value):
        return 0
    return max(-_INT32_MAX, min(_INT32_MAX, round(value)))


def encode_item_int(item: MissionItem, target_system: int, target_component: int, mission_type: int = 0,
                    *, current: bool = False) -> mavlink2.MAVLink_mission_item_int_message:
    """``item`` as MISSION_ITEM_INT (degE7 in the global frames)."""
    scale = 1.0 / _scale(item.frame, True)
    return mavlink2.MAVLink_mission_item_int_message(
        target_system, target_component, item.seq, item.frame, item.command, int(current),
        int(item.autocontinue), item.param1, item.param2, item.param3, item.param4,
        _to_int32(item.lat_deg * scale), _to_int32(item.lon_deg * scale), item.alt_m, mission_type)


def encode_item_float(item: MissionItem, target_system: int, target_component: int, mission_type: int = 0,
                      *, current: bool = False) -> mavlink2.MAVLink_mission_item_message:
    """``item`` as the legacy float MISSION_ITEM."""
    return mavlink2.MAVLink_mission_item_message(
        target_system, target_component, item.seq, item.frame, item.command, int(current),
        int(item.autocontinue), item.param1, item.param2, item.param3, item.param4,
        item.lat_deg, item.lon_deg, item.alt_m, mission_type)


def arduplane_frame(item: MissionItem) -> int:
    """The frame ArduPilot gives a mission item back in: 0 for a command it stores without a
    location, else the frame with the _INT twins as one (5 / 6 / 11 -> 0 / 3 / 10)."""
    if item.command not in STORED_IN_LOCATION:
        return Frame.GLOBAL
    return FRAME_CANONICAL.get(item.frame, item.frame)
