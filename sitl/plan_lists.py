"""The fake vehicle's fence and rally lists (mission_type FENCE 1 / RALLY 2): which items it
takes and how it stores them, per personality.

Checked as each item arrives (``check_item``), as ArduPilot's MissionItemProtocol_Fence /
_Rally do: a fence item must be one of the fence commands (5000-5004) in a global frame, a
rally item MAV_CMD_NAV_RALLY_POINT (5100) in a global frame (the arduplane personality:
only GLOBAL_RELATIVE_ALT and its _INT twin, as ArduPilot); param1 finite (a polygon's vertex
count 3..255, a circle's radius > 0); latitude and longitude real and in range; a rally
point's altitude real and within an int16 (ArduPilot). A refused item ends the upload with
that result and the old list stays. When the last item has come, the whole fence must read
as polygons, circles and a return point (``check_list``: a polygon's vertices one run of
one command, as many as param1 says); else MAV_MISSION_ERROR, the old fence stays.

Stored (``stored_item``) as each autopilot gives them back: arduplane as ArduPilot's
get_item does (fence: frame 0, param1 only, z 0 (it keeps no fence altitude, not even the
return point's), autocontinue 0; rally: frame 3, z truncated to whole metres); px4 with the
global frames as their _INT twins (as for its mission); generic as sent.
"""

from __future__ import annotations

import math
from dataclasses import replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.errors import ProtocolError
from carrot_mav.core.mission import Frame, MissionItem
from carrot_mav.mavlink.fence_items import (
    FENCE_CIRCLE_EXCLUSION,
    FENCE_CIRCLE_INCLUSION,
    FENCE_COMMANDS,
    FENCE_POLYGON_EXCLUSION,
    FENCE_POLYGON_INCLUSION,
    MISSION_TYPE_FENCE,
    MISSION_TYPE_RALLY,
    RALLY_POINT,
    fence_from_items,
)
from sitl import px4_mission
from sitl.mission_codec import GLOBAL_FRAMES
from sitl.personality import Personality

M = mavlink2
LIST_TYPES = frozenset({MISSION_TYPE_FENCE, MISSION_TYPE_RALLY})
"""The mission types held besides the mission."""
ARDUPILOT_RALLY_FRAMES = frozenset({Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_RELATIVE_ALT_INT})
_POLYGONS = frozenset({FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION})
_CIRCLES = frozenset({FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION})
_INT16 = 32767


def _param1_error(command: int, value: float) -> int | None:
    if not math.isfinite(value):
        return M.MAV_MISSION_INVALID_PARAM1
    if command in _POLYGONS and not (3 <= value <= 255 and value == int(value)):
        return M.MAV_MISSION_INVALID_PARAM1
    if command in _CIRCLES and not value > 0.0:
        return M.MAV_MISSION_INVALID_PARAM1
    return None


def _position_error(lat: float, lon: float) -> int | None:
    if not (math.isfinite(lat) and abs(lat) <= 90.0):
        return M.MAV_MISSION_INVALID_PARAM5_X
    if not (math.isfinite(lon) and abs(lon) <= 180.0):
        return M.MAV_MISSION_INVALID_PARAM6_Y
    return None


def _frame_error(frame: int, mission_type: int, personality: Personality) -> int | None:
    if frame not in GLOBAL_FRAMES:
        return M.MAV_MISSION_UNSUPPORTED_FRAME
    if mission_type == MISSION_TYPE_RALLY and personality.frameless_commands and frame not in ARDUPILOT_RALLY_FRAMES:
        return M.MAV_MISSION_UNSUPPORTED_FRAME
    return None


def check_item(msg, mission_type: int, personality: Personality) -> tuple[MissionItem | None, int]:
    """A received fence or rally item as (item, MAV_MISSION_ACCEPTED), or (None, why not)."""
    frame, command = int(msg.frame), int(msg.command)
    allowed = FENCE_COMMANDS if mission_type == MISSION_TYPE_FENCE else {RALLY_POINT}
    if command not in allowed:
        return None, M.MAV_MISSION_UNSUPPORTED
    scale = 1e-7 if msg.get_type() == "MISSION_ITEM_INT" else 1.0
    lat, lon, alt = float(msg.x) * scale, float(msg.y) * scale, float(msg.z)
    error = (_frame_error(frame, mission_type, personality) or _param1_error(command, float(msg.param1))
             or _position_error(lat, lon))
    if error is None and mission_type == MISSION_TYPE_RALLY and not (math.isfinite(alt) and abs(alt) <= _INT16):
        error = M.MAV_MISSION_INVALID_PARAM7
    if error is not None:
        return None, error
    params = [float(msg.param1), float(msg.param2), float(msg.param3), float(msg.param4)]
    item = MissionItem(seq=int(msg.seq), frame=frame, command=command, param1=params[0],
                       param2=0.0 if math.isnan(params[1]) else params[1],
                       param3=0.0 if math.isnan(params[2]) else params[2],
                       param4=0.0 if math.isnan(params[3]) else params[3],
                       lat_deg=lat, lon_deg=lon, alt_m=alt if math.isfinite(alt) else 0.0,
                       autocontinue=bool(msg.autocontinue))
    return item, M.MAV_MISSION_ACCEPTED


def check_list(items: list[MissionItem], mission_type: int) -> str | None:
    """None when the whole list can be stored, else why not (a fence that is not whole polygons)."""
    if mission_type != MISSION_TYPE_FENCE:
        return None
    try:
        fence_from_items(items)
    except ProtocolError as exc:
        return str(exc)
    return None


def stored_item(item: MissionItem, mission_type: int, personality: Personality) -> MissionItem:
    """``item`` as this personality gives it back."""
    if personality.frameless_commands:  # arduplane
        if mission_type == MISSION_TYPE_FENCE:
            return MissionItem(seq=item.seq, frame=Frame.GLOBAL, command=item.command, param1=item.param1,
                               lat_deg=item.lat_deg, lon_deg=item.lon_deg, autocontinue=False)
        return MissionItem(seq=item.seq, frame=Frame.GLOBAL_RELATIVE_ALT, command=item.command,
                           lat_deg=item.lat_deg, lon_deg=item.lon_deg, alt_m=float(math.trunc(item.alt_m)),
                           autocontinue=False)
    if personality.is_px4:
        return px4_mission.stored_item(item)
    return replace(item, current=False)
