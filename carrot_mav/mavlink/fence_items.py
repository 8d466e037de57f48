"""A geofence and rally points as mission-protocol items (mission_type FENCE 1 / RALLY 2),
both ways, and their read-back comparison by meaning.

Items as QGroundControl writes them (GeoFenceManager / RallyPointManager), numbered from 0
(these lists have no home item, on ArduPilot or PX4):

- each polygon vertex, in order: MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION (5001) or
  _EXCLUSION (5002), frame MAV_FRAME_GLOBAL (0), param1 = the polygon's vertex count,
  param2 = inclusion group (0, as QGroundControl sends it), x/y = the vertex, z = 0;
- each circle: MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION (5003) / _EXCLUSION (5004), frame 0,
  param1 = radius [m], x/y = the centre;
- the breach return point (when set): MAV_CMD_NAV_FENCE_RETURN_POINT (5000), frame
  MAV_FRAME_GLOBAL_RELATIVE_ALT (3), z = altitude above home;
- each rally point: MAV_CMD_NAV_RALLY_POINT (5100), frame 3, z = altitude above home.

autocontinue is 0 on every item (QGroundControl). Reading a vehicle's list back
(``fence_from_items``) follows QGroundControl's rules: a polygon is the run of vertices
of one command whose param1 says how many there are; a count that changes in mid-polygon,
an unfinished polygon or an unknown command make the whole list unreadable.

Read-back by meaning (``compare_fence``, ``compare_rally``): command, position (within
one degE7 step) and, for fence items, param1; never the frame (ArduPilot gives fence
items back in frame 0 whatever was sent, PX4 in the _INT twins), autocontinue, z of a
fence item (ArduPilot keeps no altitude for fence items: its FENCE_RET_ALT decides the
return point's) or param2-4. A rally point's altitude must match within 1 m: ArduPilot
keeps it in whole metres (an int16).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from carrot_mav.core.errors import ProtocolError
from carrot_mav.core.geofence import FenceCircle, FencePolygon, GeoFence, RallyPoint
from carrot_mav.core.mission import Frame, MissionItem

MISSION_TYPE_FENCE = 1
"""MAV_MISSION_TYPE_FENCE."""
MISSION_TYPE_RALLY = 2
"""MAV_MISSION_TYPE_RALLY."""
FENCE_RETURN_POINT = 5000
FENCE_POLYGON_INCLUSION = 5001
FENCE_POLYGON_EXCLUSION = 5002
FENCE_CIRCLE_INCLUSION = 5003
FENCE_CIRCLE_EXCLUSION = 5004
RALLY_POINT = 5100
FENCE_COMMANDS = frozenset({FENCE_RETURN_POINT, FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION,
                            FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION})
"""The commands a fence list may hold."""
POSITION_TOL_DEG = 1e-7
"""Read-back tolerance on latitude/longitude: one degE7 step."""
RADIUS_TOL_M = 1e-3
"""Read-back tolerance on a circle's radius (float32 on the wire; ArduPilot stores a float)."""
RALLY_ALT_TOL_M = 1.0
"""Read-back tolerance on a rally point's altitude: ArduPilot stores whole metres."""


def _item(seq: int, command: int, frame: int, lat: float, lon: float, *, param1: float = 0.0,
          alt: float = 0.0) -> MissionItem:
    return MissionItem(seq=seq, frame=frame, command=command, param1=param1, lat_deg=lat, lon_deg=lon,
                       alt_m=alt, autocontinue=False)


def fence_items(fence: GeoFence) -> tuple[MissionItem, ...]:
    """The fence's items, seq from 0: polygons' vertices, circles, then the return point."""
    items: list[MissionItem] = []
    for polygon in fence.polygons:
        command = FENCE_POLYGON_INCLUSION if polygon.inclusion else FENCE_POLYGON_EXCLUSION
        for lat, lon in polygon.vertices:
            items.append(_item(len(items), command, Frame.GLOBAL, lat, lon, param1=len(polygon.vertices)))
    for circle in fence.circles:
        command = FENCE_CIRCLE_INCLUSION if circle.inclusion else FENCE_CIRCLE_EXCLUSION
        items.append(_item(len(items), command, Frame.GLOBAL, circle.lat_deg, circle.lon_deg,
                           param1=circle.radius_m))
    point = fence.breach_return
    if point is not None:
        items.append(_item(len(items), FENCE_RETURN_POINT, Frame.GLOBAL_RELATIVE_ALT, point.lat_deg,
                           point.lon_deg, alt=point.alt_m))
    return tuple(items)


def rally_items(points: Sequence[RallyPoint]) -> tuple[MissionItem, ...]:
    """The rally points' items, seq from 0."""
    return tuple(_item(seq, RALLY_POINT, Frame.GLOBAL_RELATIVE_ALT, p.lat_deg, p.lon_deg, alt=p.alt_m)
                 for seq, p in enumerate(points))


def _bad(item: MissionItem, message: str) -> ProtocolError:
    return ProtocolError(f"the vehicle's fence item {item.seq} ({item.name}): {message}")


def _vertex_count(item: MissionItem) -> int:
    count = item.param1
    if not (math.isfinite(count) and count == int(count) and count >= 3):
        raise _bad(item, f"param1 (vertex count) must be a whole number >= 3, got {count!r}")
    return int(count)


def _build(item: MissionItem, kind: type, **fields: object) -> object:
    try:
        return kind(**fields)
    except ValueError as exc:
        raise _bad(item, str(exc)) from None


def fence_from_items(items: Sequence[MissionItem]) -> GeoFence | None:
    """The GeoFence a vehicle's fence list holds (None when empty); ProtocolError when the
    list cannot be read as QGroundControl reads it."""
    polygons: list[FencePolygon] = []
    circles: list[FenceCircle] = []
    breach: RallyPoint | None = None
    vertices: list[tuple[float, float]] = []
    command = count = 0
    for item in items:
        if item.command in (FENCE_POLYGON_INCLUSION, FENCE_POLYGON_EXCLUSION):
            if not vertices:
                command, count = item.command, _vertex_count(item)
            elif item.command != command or item.param1 != count:
                raise _bad(item, f"polygon of {count} vertices changes before it is complete")
            vertices.append((item.lat_deg, item.lon_deg))
            if len(vertices) == count:
                polygons.append(_build(item, FencePolygon, inclusion=command == FENCE_POLYGON_INCLUSION,  # type: ignore[arg-type]
                                       vertices=tuple(vertices)))
                vertices = []
            continue
        if vertices:
            raise _bad(item, f"polygon of {count} vertices ends after {len(vertices)}")
        if item.command in (FENCE_CIRCLE_INCLUSION, FENCE_CIRCLE_EXCLUSION):
            circles.append(_build(item, FenceCircle, inclusion=item.command == FENCE_CIRCLE_INCLUSION,  # type: ignore[arg-type]
                                  lat_deg=item.lat_deg, lon_deg=item.lon_deg, radius_m=item.param1))
        elif item.command == FENCE_RETURN_POINT:
            breach = _build(item, RallyPoint, lat_deg=item.lat_deg, lon_deg=item.lon_deg,  # type: ignore[assignment]
                            alt_m=item.alt_m)
        else:
            raise _bad(item, "not a fence command")
    if vertices:
        raise ProtocolError(f"the vehicle's fence list ends inside a polygon ({len(vertices)} of {count} vertices)")
    fence = GeoFence(polygons=tuple(polygons), circles=tuple(circles), breach_return=breach)
    return None if fence.empty else fence


def rally_from_items(items: Sequence[MissionItem]) -> tuple[RallyPoint, ...]:
    """The rally points a vehicle's rally list holds; ProtocolError for an item that is not one."""
    points = []
    for item in items:
        if item.command != RALLY_POINT:
            raise ProtocolError(f"the vehicle's rally item {item.seq} is {item.name}, not NAV_RALLY_POINT")
        points.append(_build(item, RallyPoint, lat_deg=item.lat_deg, lon_deg=item.lon_deg, alt_m=item.alt_m))
    return tuple(points)  # type: ignore[arg-type]


def _near(a: float, b: float, tol: float) -> bool:
    return math.isfinite(b) and abs(a - b) <= tol * (1.0 + 1e-6)


def _same(sent: MissionItem, held: MissionItem, *, rally: bool) -> bool:
    if sent.command != held.command:
        return False
    if not (_near(sent.lat_deg, held.lat_deg, POSITION_TOL_DEG) and _near(sent.lon_deg, held.lon_deg,
                                                                          POSITION_TOL_DEG)):
        return False
    if rally:
        return _near(sent.alt_m, held.alt_m, RALLY_ALT_TOL_M)
    if sent.command == FENCE_RETURN_POINT:
        return True
    return _near(sent.param1, held.param1, RADIUS_TOL_M)


def _describe(item: MissionItem) -> str:
    return f"{item.name} param1 {item.param1:g} at ({item.lat_deg:.7f}, {item.lon_deg:.7f}, {item.alt_m:g})"


def _compare(sent: Sequence[MissionItem], got: Sequence[MissionItem], what: str, *, rally: bool) -> list[str]:
    problems = []
    if len(sent) != len(got):
        problems.append(f"{what}: vehicle holds {len(got)} items, {len(sent)} were sent")
    for mine, theirs in zip(sent, got):
        if not _same(mine, theirs, rally=rally):
            problems.append(f"{what} item {mine.seq}: sent {_describe(mine)}; vehicle has {_describe(theirs)}")
    return problems


def compare_fence(sent: Sequence[MissionItem], got: Sequence[MissionItem]) -> list[str]:
    """Differences between the fence items sent and those read back ([] = the same fence)."""
    return _compare(sent, got, "fence", rally=False)


def compare_rally(sent: Sequence[MissionItem], got: Sequence[MissionItem]) -> list[str]:
    """Differences between the rally items sent and those read back ([] = the same points)."""
    return _compare(sent, got, "rally", rally=True)
