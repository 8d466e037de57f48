"""Reading the vehicle's home: HOME_POSITION if it has sent one or sends it when asked,
else the position of mission item 0 (where ArduPilot keeps its home; never on PX4, whose
item 0 is the first mission item). ``home_item`` gives it as a mission's item 0.

A plain function of a port (``carrot_mav.mavlink.port``), bounded by its ``timeout_s``.
"""

from __future__ import annotations

import logging

from carrot_mav.core.errors import LinkTimeout, ProtocolError
from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import Cmd, Frame, MissionItem
from carrot_mav.mavlink import encode
from carrot_mav.mavlink.commands import command_long
from carrot_mav.mavlink.mission_transfer import download_mission
from carrot_mav.mavlink.port import VehiclePort, wait_for

log = logging.getLogger("carrot_mav.mavlink.link")


def read_home(port: VehiclePort, timeout_s: float = 3.0) -> GeoPoint | None:
    """The vehicle's home: HOME_POSITION (asked with REQUEST_MESSAGE), else mission
    item 0; None when the vehicle has neither."""
    home = _latest_home(port)
    if home is not None:
        return home
    deadline = port.now() + timeout_s
    try:
        ack = command_long(
            port, encode.MAV_CMD_REQUEST_MESSAGE, (encode.message_id("HOME_POSITION"),),
            timeout_s=min(1.0, timeout_s / 3), retries=0,
        )
        asked = ack.accepted
    except LinkTimeout:
        asked = True  # maybe only the ACK was lost
    if asked and "HOME_POSITION" not in port.latest:
        wait_for(port, lambda m: m.get_type() == "HOME_POSITION", min(1.0, deadline - port.now()))
    home = _latest_home(port)
    if home is not None:
        return home
    vehicle = getattr(port, "vehicle", None)
    if vehicle is not None and not vehicle.has_home_item:
        log.info("no home: HOME_POSITION not sent (and this vehicle keeps no home in its mission)")
        return None
    return _home_from_mission(port, max(0.1, deadline - port.now()))


def home_item(port: VehiclePort, timeout_s: float = 3.0) -> MissionItem | None:
    """The vehicle's home (``read_home``) as a mission item 0: a waypoint in frame 0 (AMSL)."""
    home = read_home(port, timeout_s)
    if home is None:
        return None
    return MissionItem(seq=0, frame=Frame.GLOBAL, command=Cmd.NAV_WAYPOINT, lat_deg=home.lat_deg,
                       lon_deg=home.lon_deg, alt_m=home.alt_m)


def _latest_home(port: VehiclePort) -> GeoPoint | None:
    home: GeoPoint | None = port.latest.get("HOME_POSITION")
    return home


def _home_from_mission(port: VehiclePort, timeout_s: float) -> GeoPoint | None:
    try:
        items = download_mission(port, timeout_s=timeout_s)
    except (LinkTimeout, ProtocolError) as exc:
        log.info("no home: HOME_POSITION not sent and mission read failed (%s)", exc)
        return None
    if items and items[0].has_position:
        item = items[0]
        log.info("home from mission item 0 (frame %d)", item.frame)
        return GeoPoint(lat_deg=item.lat_deg, lon_deg=item.lon_deg, alt_m=item.alt_m)
    return None
