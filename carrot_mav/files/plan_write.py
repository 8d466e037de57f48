"""Writing QGroundControl ``.plan`` files (JSON); reading them: ``plan``.

A Plan that QGroundControl opens (fileType Plan, mission version 2, the mission's
geoFence and rallyPoints), doJumpId = seq, DO_JUMP param1 = target seq, NaN -> null
(only where a param may be not given; x/y/z of an item without a location not given
-> 0, as the wire carries them). An item with a location gets its QGroundControl
AltitudeMode from its frame. The WPL ``current`` flag has no place in a .plan and is
not written.
"""

from __future__ import annotations

import json
import math

from carrot_mav.core.mission import Mission, MissionItem
from carrot_mav.files.mission_common import has_location, unknown_home
from carrot_mav.files.plan_fence import fence_json, rally_json

_ALT_MODE_FOR_FRAME = {0: 2, 5: 2, 3: 1, 6: 1, 10: 4, 11: 4}  # QGC AltitudeMode by MAV_FRAME


def _json_number(value: float) -> float | None:
    return None if math.isnan(value) else value


def _item_json(item: MissionItem) -> dict:
    xyz: tuple[float, ...] = (item.lat_deg, item.lon_deg, item.alt_m)
    if not has_location(item):  # no location: 0 where nothing is given, as the wire carries it
        xyz = tuple(0.0 if math.isnan(value) else value for value in xyz)
    values = (item.param1, item.param2, item.param3, item.param4, *xyz)
    entry = {
        "autoContinue": bool(item.autocontinue),
        "command": int(item.command),
        "doJumpId": int(item.seq),
        "frame": int(item.frame),
        "params": [_json_number(float(v)) for v in values],
        "type": "SimpleItem",
    }
    if has_location(item):
        entry.update(AMSLAltAboveTerrain=None, Altitude=_json_number(float(item.alt_m)),
                     AltitudeMode=_ALT_MODE_FOR_FRAME[item.frame])
    return entry


def dumps_plan(mission: Mission, *, firmware_type: int = 3, vehicle_type: int = 1,
               cruise_speed_m_s: float = 15.0, hover_speed_m_s: float = 5.0) -> str:
    """Write a Mission as a ``.plan`` (default firmware ArduPilot = 3, vehicle fixed wing = 1)."""
    home = mission.items[0] if mission.items else unknown_home()
    document = {
        "fileType": "Plan",
        "geoFence": fence_json(mission.fence),
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": cruise_speed_m_s,
            "firmwareType": firmware_type,
            "hoverSpeed": hover_speed_m_s,
            "items": [_item_json(item) for item in mission.items[1:]],
            "plannedHomePosition": [_json_number(float(value)) for value in (home.lat_deg, home.lon_deg,
                                                                            home.alt_m)],
            "vehicleType": vehicle_type,
            "version": 2,
        },
        "rallyPoints": rally_json(mission.rally_points),
        "version": 1,
    }
    return json.dumps(document, indent=4, sort_keys=True, allow_nan=False) + "\n"
