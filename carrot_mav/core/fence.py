"""Geofence geometry on the local plane: does a leg leave an inclusion zone or enter an
exclusion zone?

Pure functions of points in the mission's local north-east frame (metres from the
origin, as the legs are). Zones are tested one by one, as ArduPilot does (the aircraft
must be inside every inclusion zone and outside every exclusion zone), so a warning
names the zone it is about. Boundaries count as inside: touching a fence is not a breach.

A line leg leaves an inclusion zone when any point of the segment is outside it; an
orbit leg when any point of its circle is (the circle is tested as 72 chords, within
0.1 % of its radius). Entering an exclusion zone is the same question turned round.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.geofence import GeoFence

if TYPE_CHECKING:
    from carrot_mav.core.legs import Leg

_EPS_M = 1e-6


@dataclass(frozen=True, kw_only=True, slots=True)
class Zone:
    """One fence zone on the local plane: a polygon (``vertices``) or a circle
    (``centre`` and ``radius_m``); ``inclusion`` True = stay inside; ``label`` names it
    (``inclusion polygon 1``)."""

    inclusion: bool
    label: str
    vertices: tuple[PointNE, ...] = ()
    centre: PointNE | None = None
    radius_m: float = 0.0


def zones_on_plane(fence: GeoFence, origin: GeoPoint) -> list[Zone]:
    """The fence's polygons and circles as zones in the local plane of ``origin``."""
    zones: list[Zone] = []
    for number, polygon in enumerate(fence.polygons, start=1):
        points = tuple(_local(lat, lon, origin) for lat, lon in polygon.vertices)
        kind = "inclusion" if polygon.inclusion else "exclusion"
        zones.append(Zone(inclusion=polygon.inclusion, label=f"{kind} polygon {number}", vertices=points))
    for number, circle in enumerate(fence.circles, start=1):
        kind = "inclusion" if circle.inclusion else "exclusion"
        zones.append(Zone(inclusion=circle.inclusion, label=f"{kind} circle {number}",
                          centre=_local(circle.lat_deg, circle.lon_deg, origin), radius_m=circle.radius_m))
    return zones


def _local(lat_deg: float, lon_deg: float, origin: GeoPoint) -> PointNE:
    north, east = geodetic_to_ne(lat_deg, lon_deg, origin)
    return PointNE(north_m=float(north), east_m=float(east))


def _dist(a: PointNE, b: PointNE) -> float:
    return math.hypot(a.north_m - b.north_m, a.east_m - b.east_m)


def point_segment_distance_m(p: PointNE, a: PointNE, b: PointNE) -> float:
    """Distance from ``p`` to the segment a-b [m]."""
    dn, de = b.north_m - a.north_m, b.east_m - a.east_m
    length2 = dn * dn + de * de
    if length2 <= 0.0:
        return _dist(p, a)
    t = ((p.north_m - a.north_m) * dn + (p.east_m - a.east_m) * de) / length2
    t = min(1.0, max(0.0, t))
    return math.hypot(p.north_m - (a.north_m + t * dn), p.east_m - (a.east_m + t * de))


def inside_polygon(p: PointNE, vertices: Sequence[PointNE]) -> bool:
    """True when ``p`` is inside the polygon or on its boundary (even-odd rule)."""
    count = len(vertices)
    if any(point_segment_distance_m(p, vertices[i], vertices[(i + 1) % count]) <= _EPS_M for i in range(count)):
        return True
    inside = False
    for i in range(count):
        a, b = vertices[i], vertices[(i + 1) % count]
        if (a.north_m > p.north_m) != (b.north_m > p.north_m):
            east_at = a.east_m + (p.north_m - a.north_m) * (b.east_m - a.east_m) / (b.north_m - a.north_m)
            if p.east_m < east_at:
                inside = not inside
    return inside


def _cross(o: PointNE, a: PointNE, b: PointNE) -> float:
    return (a.north_m - o.north_m) * (b.east_m - o.east_m) - (a.east_m - o.east_m) * (b.north_m - o.north_m)


def segments_cross(a: PointNE, b: PointNE, c: PointNE, d: PointNE) -> bool:
    """True when segments a-b and c-d cross at a point inside both (touching excluded)."""
    d1, d2 = _cross(c, d, a), _cross(c, d, b)
    d3, d4 = _cross(a, b, c), _cross(a, b, d)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


def _segment_edges_cross(a: PointNE, b: PointNE, vertices: Sequence[PointNE]) -> bool:
    count = len(vertices)
    return any(segments_cross(a, b, vertices[i], vertices[(i + 1) % count]) for i in range(count))


def segment_leaves(zone: Zone, a: PointNE, b: PointNE) -> bool:
    """True when some point of segment a-b is outside the zone."""
    if zone.centre is not None:
        return max(_dist(a, zone.centre), _dist(b, zone.centre)) > zone.radius_m + _EPS_M
    if not (inside_polygon(a, zone.vertices) and inside_polygon(b, zone.vertices)):
        return True
    if _segment_edges_cross(a, b, zone.vertices):
        return True
    middle = PointNE(north_m=(a.north_m + b.north_m) / 2, east_m=(a.east_m + b.east_m) / 2)
    return not inside_polygon(middle, zone.vertices)  # along an edge, then across a notch


def segment_enters(zone: Zone, a: PointNE, b: PointNE) -> bool:
    """True when some point of segment a-b is strictly inside the zone."""
    if zone.centre is not None:
        return point_segment_distance_m(zone.centre, a, b) < zone.radius_m - _EPS_M
    if _strictly_inside(a, zone.vertices) or _strictly_inside(b, zone.vertices):
        return True
    if _segment_edges_cross(a, b, zone.vertices):
        return True
    middle = PointNE(north_m=(a.north_m + b.north_m) / 2, east_m=(a.east_m + b.east_m) / 2)
    return _strictly_inside(middle, zone.vertices)


def _strictly_inside(p: PointNE, vertices: Sequence[PointNE]) -> bool:
    count = len(vertices)
    on_edge = any(point_segment_distance_m(p, vertices[i], vertices[(i + 1) % count]) <= _EPS_M
                  for i in range(count))
    return not on_edge and inside_polygon(p, vertices)


_CIRCLE_CHORDS = 72  # an orbit is tested as this many chords: within 0.1 % of its radius


def circle_chords(centre: PointNE, radius_m: float) -> list[tuple[PointNE, PointNE]]:
    """The orbit circle as short chords (within 0.1 % of the radius of the true circle)."""
    points = [PointNE(north_m=centre.north_m + radius_m * math.cos(2 * math.pi * k / _CIRCLE_CHORDS),
                      east_m=centre.east_m + radius_m * math.sin(2 * math.pi * k / _CIRCLE_CHORDS))
              for k in range(_CIRCLE_CHORDS)]
    return [(points[k], points[(k + 1) % _CIRCLE_CHORDS]) for k in range(_CIRCLE_CHORDS)]


def breaches(zone: Zone, *, line: tuple[PointNE, PointNE] | None = None,
             circle: tuple[PointNE, float] | None = None) -> bool:
    """True when the line (start, end) or circle (centre, radius) leaves this inclusion
    zone or enters this exclusion zone."""
    test = segment_leaves if zone.inclusion else segment_enters
    if line is not None:
        return test(zone, *line)
    assert circle is not None
    return any(test(zone, a, b) for a, b in circle_chords(*circle))


def leg_breaches(zones: Sequence[Zone], legs: Iterable[Leg]) -> list[tuple[Leg, Zone]]:
    """(leg, zone) for every leg that leaves an inclusion zone or enters an exclusion one;
    a leg flown again (a DO_JUMP loop) is tested and reported once per item and zone."""
    found: list[tuple[Leg, Zone]] = []
    tested: set[tuple[object, ...]] = set()
    for leg in legs:
        if leg.line is not None:
            shape: tuple[object, ...] = (leg.item_seq, "line", leg.line.start, leg.line.end)
        else:
            assert leg.orbit is not None
            shape = (leg.item_seq, "orbit", leg.orbit.centre, leg.orbit.radius_m)
        if shape in tested:
            continue
        tested.add(shape)
        for zone in zones:
            if leg.line is not None:
                hit = breaches(zone, line=(leg.line.start, leg.line.end))
            else:
                hit = breaches(zone, circle=(leg.orbit.centre, leg.orbit.radius_m))  # type: ignore[union-attr]
            if hit and not any(seen.item_seq == leg.item_seq and seen.kind == leg.kind and z is zone
                               for seen, z in found):
                found.append((leg, zone))
    return found
