"""A `.plan`'s ``geoFence`` and ``rallyPoints``, read and written as QGroundControl does.

``geoFence`` (version 2): ``polygons`` = [{"inclusion": bool, "polygon": [[lat, lon], ...],
"version": 1}], ``circles`` = [{"inclusion": bool, "circle": {"center": [lat, lon],
"radius": m}, "version": 1}], an optional ``breachReturn`` [lat, lon, alt].
``rallyPoints`` (version 2): ``points`` = [[lat, lon, alt], ...], altitudes above home.
As in QGroundControl, a section that is missing, or of version 1, holds nothing (QGC
ignores those old sections); any other version is refused. Extra keys QGroundControl
forks add (names, altitude bands) are not kept.
"""

from __future__ import annotations

import math
from typing import NoReturn

from carrot_mav.core.geofence import FenceCircle, FencePolygon, GeoFence, RallyPoint
from carrot_mav.files.mission_common import as_float, fail

_MAX_VERTICES = 10_000
_MAX_ENTRIES = 1_000


class _Section:
    """Typed access to one section, failing with its key path."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, path: str, message: str) -> NoReturn:
        fail(f"{path}: {message}"[:300], self.source)

    def key(self, obj: object, key: str, path: str, kind: type | tuple) -> object:
        if not isinstance(obj, dict):
            self.fail(path, "must be an object")
        if key not in obj:
            self.fail(path, f"missing key '{key}'")
        value = obj[key]
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            self.fail(f"{path}.{key}", f"must be {_KIND_NAMES.get(kind, 'a number')}")
        return value

    def numbers(self, value: object, path: str, count: int) -> list[float]:
        numbers = [as_float(v) for v in value] if isinstance(value, list) else []
        if len(numbers) != count or any(n is None or not math.isfinite(n) for n in numbers):
            self.fail(path, f"must be {count} finite numbers, got {value!r}"[:120])
        return numbers  # type: ignore[return-value]

    def entries(self, obj: dict, key: str, path: str) -> list:
        values = self.key(obj, key, path, list)
        if len(values) > _MAX_ENTRIES:  # type: ignore[arg-type]
            self.fail(f"{path}.{key}", f"too many entries (the limit is {_MAX_ENTRIES})")
        return values  # type: ignore[return-value]

    def build(self, path: str, kind: type, **fields: object) -> object:
        try:
            return kind(**fields)
        except ValueError as exc:
            self.fail(path, str(exc))


_KIND_NAMES: dict[object, str] = {dict: "an object", list: "an array", bool: "true or false", int: "a number"}


def _version(section: _Section, obj: object, path: str) -> int | None:
    """The section's version: None for missing or version 1 (ignored, as QGroundControl does)."""
    if obj is None:
        return None
    if not isinstance(obj, dict):
        section.fail(path, "must be an object")
    version = obj.get("version")
    if version is None or version == 1:
        return None
    if version != 2:
        section.fail(f"{path}.version", f"{version!r} is not supported (only version 2)"[:100])
    return 2


def _polygon(section: _Section, entry: object, path: str) -> FencePolygon:
    inclusion = section.key(entry, "inclusion", path, bool)
    vertices: list[object] = section.key(entry, "polygon", path, list)  # type: ignore[assignment]
    if len(vertices) > _MAX_VERTICES:
        section.fail(f"{path}.polygon", f"too many vertices (the limit is {_MAX_VERTICES})")
    points = tuple((lat, lon) for lat, lon in (section.numbers(vertex, f"{path}.polygon[{index}]", 2)
                                               for index, vertex in enumerate(vertices)))
    if len(points) > 3 and points[0] == points[-1]:
        points = points[:-1]  # a closed ring: the first vertex is not a corner twice
    return section.build(path, FencePolygon, inclusion=inclusion, vertices=points)  # type: ignore[return-value]


def _circle(section: _Section, entry: object, path: str) -> FenceCircle:
    inclusion = section.key(entry, "inclusion", path, bool)
    circle = section.key(entry, "circle", path, dict)
    lat, lon = section.numbers(section.key(circle, "center", f"{path}.circle", list), f"{path}.circle.center", 2)
    radius = section.numbers([section.key(circle, "radius", f"{path}.circle", (int, float))],
                             f"{path}.circle.radius", 1)[0]
    return section.build(path, FenceCircle, inclusion=inclusion, lat_deg=lat, lon_deg=lon,  # type: ignore[return-value]
                         radius_m=radius)


def _point(section: _Section, value: object, path: str) -> RallyPoint:
    lat, lon, alt = section.numbers(value, path, 3)
    return section.build(path, RallyPoint, lat_deg=lat, lon_deg=lon, alt_m=alt)  # type: ignore[return-value]


def load_fence(document: dict, source: str) -> GeoFence | None:
    """The ``geoFence`` section, or None when it holds nothing."""
    section, path = _Section(source), "geoFence"
    obj = document.get(path)
    if _version(section, obj, path) is None:
        return None
    assert isinstance(obj, dict)
    polygons = tuple(_polygon(section, entry, f"{path}.polygons[{i}]")
                     for i, entry in enumerate(section.entries(obj, "polygons", path)))
    circles = tuple(_circle(section, entry, f"{path}.circles[{i}]")
                    for i, entry in enumerate(section.entries(obj, "circles", path)))
    breach = _point(section, obj["breachReturn"], f"{path}.breachReturn") if "breachReturn" in obj else None
    fence = GeoFence(polygons=polygons, circles=circles, breach_return=breach)
    return None if fence.empty else fence


def load_rally(document: dict, source: str) -> tuple[RallyPoint, ...]:
    """The ``rallyPoints`` section's points (none when the section is missing or old)."""
    section, path = _Section(source), "rallyPoints"
    obj = document.get(path)
    if _version(section, obj, path) is None:
        return ()
    assert isinstance(obj, dict)
    return tuple(_point(section, value, f"{path}.points[{i}]")
                 for i, value in enumerate(section.entries(obj, "points", path)))


def fence_json(fence: GeoFence | None) -> dict:
    """The ``geoFence`` section QGroundControl writes for ``fence`` (empty lists for None)."""
    fence = fence or GeoFence()
    document: dict = {
        "circles": [{"circle": {"center": [c.lat_deg, c.lon_deg], "radius": c.radius_m},
                     "inclusion": c.inclusion, "version": 1} for c in fence.circles],
        "polygons": [{"inclusion": p.inclusion, "polygon": [list(v) for v in p.vertices], "version": 1}
                     for p in fence.polygons],
        "version": 2,
    }
    if fence.breach_return is not None:
        point = fence.breach_return
        document["breachReturn"] = [point.lat_deg, point.lon_deg, point.alt_m]
    return document


def rally_json(points: tuple[RallyPoint, ...]) -> dict:
    """The ``rallyPoints`` section QGroundControl writes."""
    return {"points": [[p.lat_deg, p.lon_deg, p.alt_m] for p in points], "version": 2}
