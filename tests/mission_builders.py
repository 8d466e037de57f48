"""Build small missions in code for tests: local north/east points about a home."""

from __future__ import annotations

from carrot_mav.core.geo import GeoPoint, ne_to_geodetic
from carrot_mav.core.mission import Cmd, Mission, MissionItem, StartState

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)


def item(seq: int, command: int, north_m: float = 0.0, east_m: float = 0.0, *, alt_m: float = 100.0,
         frame: int = 3, p1: float = 0.0, p2: float = 0.0, p3: float = 0.0, p4: float = 0.0,
         positioned: bool = True) -> MissionItem:
    lat, lon = ne_to_geodetic(north_m, east_m, HOME) if positioned else (0.0, 0.0)
    return MissionItem(seq=seq, frame=frame if positioned else 2, command=command, param1=p1, param2=p2,
                       param3=p3, param4=p4, lat_deg=float(lat), lon_deg=float(lon),
                       alt_m=alt_m if positioned else 0.0)


def home_item() -> MissionItem:
    return MissionItem(seq=0, frame=0, command=Cmd.NAV_WAYPOINT, lat_deg=HOME.lat_deg, lon_deg=HOME.lon_deg,
                       alt_m=HOME.alt_m)


def mission(*rows: tuple, start: StartState | None = None, **kwargs) -> Mission:
    """rows: (command, north, east, {extra item kwargs}) in order, seq from 1."""
    items = [home_item()]
    for seq, row in enumerate(rows, start=1):
        command, north, east, *extra = row
        items.append(item(seq, command, north, east, **(extra[0] if extra else {})))
    return Mission(items=tuple(items), source="<test>", start=start, **kwargs)
