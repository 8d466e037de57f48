"""PX4's mission rules for the ``px4`` personality (PX4 ``mavlink_mission.cpp`` and the
navigator's feasibility checks, as read in PX4's source and measured in SITL).

- Numbering: item 0 is the first mission item; there is no home item. The vehicle's
  AUTO flies the items with its home put in front (``runner_items``).
- Each item as it arrives (``check_item``): in a global frame only the commands that
  carry a position (waypoint, loiters, take-off, landing, ...); commands without one
  (DO_*, RTL, delays) only in MAV_FRAME_MISSION; anything else MAV_MISSION_UNSUPPORTED
  (NAV_LOITER_TURNS among them: it is not a PX4 fixed-wing mission item). The upload
  then ends with that error ACK, as PX4 does.
- Items are stored as PX4 sends them back over MISSION_ITEM_INT: the global frames as
  their _INT twins (``stored_item``).
- After a complete upload PX4 still ACKs MISSION_ACK ACCEPTED: the transfer worked. Its
  navigator then checks the mission (``feasibility``): with ``MIS_TKO_LAND_REQ`` 2 (the
  fixed-wing default) a mission without a landing is rejected with the STATUSTEXT
  "Mission rejected: Landing waypoint/pattern required." (severity CRITICAL); the mission
  stays stored (a download returns it) but AUTO.MISSION is refused. The text is longer
  than a STATUSTEXT holds: PX4 sends it in MAVLink 2 chunks (``statustext_chunks``).
- MISSION_CURRENT (``mission_current``): seq counts from the first item, total is the item
  count (UINT16_MAX when empty), and a refused mission's state is UNKNOWN.
Pure: no I/O.
"""

from __future__ import annotations

from dataclasses import replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import Cmd, Frame, MissionItem
from carrot_mav.core.modes import ArduPlaneMode
from carrot_mav.core.numbering import with_home

M = mavlink2
WITH_POSITION = frozenset({
    M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_LAND,
    M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LOITER_TO_ALT, M.MAV_CMD_NAV_VTOL_TAKEOFF, M.MAV_CMD_NAV_VTOL_LAND,
    M.MAV_CMD_DO_SET_ROI_LOCATION, M.MAV_CMD_CONDITION_GATE,
})
"""Commands PX4 takes in a global frame."""
WITHOUT_POSITION = frozenset({
    M.MAV_CMD_DO_JUMP, M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_DO_SET_HOME, M.MAV_CMD_DO_LAND_START,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_NAV_DELAY, M.MAV_CMD_CONDITION_DELAY,
    M.MAV_CMD_CONDITION_DISTANCE, M.MAV_CMD_DO_SET_ROI_NONE, M.MAV_CMD_DO_TRIGGER_CONTROL,
    M.MAV_CMD_DO_DIGICAM_CONTROL, M.MAV_CMD_DO_SET_CAM_TRIGG_DIST, M.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL,
    M.MAV_CMD_IMAGE_START_CAPTURE, M.MAV_CMD_IMAGE_STOP_CAPTURE, M.MAV_CMD_DO_VTOL_TRANSITION,
    M.MAV_CMD_DO_SET_SERVO,
})
"""Commands PX4 takes in MAV_FRAME_MISSION (among them DO_SET_SERVO, in PX4's list of fixed-wing
mission commands; DO_SET_RELAY, DO_REPEAT_SERVO / _RELAY and DO_GRIPPER are not in that documented list)."""
_INT_FRAMES: dict[int, int] = {Frame.GLOBAL: Frame.GLOBAL_INT, Frame.GLOBAL_RELATIVE_ALT: Frame.GLOBAL_RELATIVE_ALT_INT,
                                Frame.GLOBAL_TERRAIN_ALT: Frame.GLOBAL_TERRAIN_ALT_INT}
_TAKEOFFS = frozenset({Cmd.NAV_TAKEOFF, Cmd.NAV_VTOL_TAKEOFF})
_LANDINGS = frozenset({Cmd.NAV_LAND, Cmd.NAV_VTOL_LAND})
_REJECTIONS = {
    1: "Mission rejected: Takeoff waypoint required.",
    2: "Mission rejected: Landing waypoint/pattern required.",
    3: "Mission rejected: Takeoff or Landing item missing.",
    4: "Mission rejected: Add Landing item or remove Takeoff.",
    5: "Mission rejected: Landing waypoint/pattern required.",
}


def check_item(item: MissionItem) -> int:
    """MAV_MISSION_ACCEPTED, or the MAV_MISSION_RESULT PX4 ends the upload with."""
    if item.frame == Frame.MISSION:
        ok = item.command in WITHOUT_POSITION
    else:
        ok = item.command in WITH_POSITION
    return M.MAV_MISSION_ACCEPTED if ok else M.MAV_MISSION_UNSUPPORTED


def stored_item(item: MissionItem) -> MissionItem:
    """``item`` as PX4 gives it back over MISSION_ITEM_INT (global frames as _INT frames)."""
    return replace(item, frame=_INT_FRAMES.get(item.frame, item.frame))


def feasibility(items: tuple[MissionItem, ...], takeoff_land_required: int) -> str | None:
    """None if PX4's navigator takes the mission, else its STATUSTEXT saying why not
    (``takeoff_land_required``: MIS_TKO_LAND_REQ). An empty mission is not checked."""
    if not items:
        return None
    takeoff = any(item.command in _TAKEOFFS for item in items)
    landing = any(item.command in _LANDINGS for item in items)
    ok = {0: True, 1: takeoff, 2: landing, 3: takeoff and landing, 4: takeoff == landing,
          5: landing or not takeoff}.get(int(takeoff_land_required), True)
    return None if ok else _REJECTIONS[int(takeoff_land_required)]


def runner_items(items: tuple[MissionItem, ...], home: GeoPoint) -> tuple[MissionItem, ...]:
    """PX4's stored items as the vehicle's AUTO flies them: with ``home`` as item 0."""
    if not items:
        return ()
    home_item = MissionItem(seq=0, frame=Frame.GLOBAL, command=Cmd.NAV_WAYPOINT, lat_deg=home.lat_deg,
                            lon_deg=home.lon_deg, alt_m=home.alt_m)
    return with_home(items, home_item)


def mission_current(vehicle, total: int):
    """MISSION_CURRENT as PX4 sends it, for ``vehicle`` (a Px4Vehicle) holding ``total`` items."""
    runner = vehicle.runner
    in_auto = vehicle.mode == ArduPlaneMode.AUTO
    if total == 0:
        state = M.MISSION_STATE_NO_MISSION
    elif not vehicle.mission_feasible:
        state = M.MISSION_STATE_UNKNOWN
    elif runner.complete:
        state = M.MISSION_STATE_COMPLETE
    elif in_auto:
        state = M.MISSION_STATE_ACTIVE
    else:
        state = M.MISSION_STATE_PAUSED if runner.started else M.MISSION_STATE_NOT_STARTED
    seq = max(runner.current_seq - vehicle.mission_seq_offset, 0) if total else 0
    return M.MAVLink_mission_current_message(seq, total if total else 65535, state, 1 if in_auto else 2)


def statustext_chunks(severity: int, text: str, text_id: int) -> list:
    """STATUSTEXT messages for ``text``: one if it fits 50 characters, else MAVLink 2 chunks
    (id ``text_id``, chunk_seq 0, 1, ...; the last chunk under 50 characters, so NUL-ended)."""
    data = text.encode("ascii", "replace")
    if len(data) <= 50:
        return [M.MAVLink_statustext_message(severity, data)]
    chunks = [data[i:i + 50] for i in range(0, len(data), 50)]
    if len(chunks[-1]) == 50:
        chunks.append(b"")
    return [M.MAVLink_statustext_message(severity, chunk, text_id, seq) for seq, chunk in enumerate(chunks)]
