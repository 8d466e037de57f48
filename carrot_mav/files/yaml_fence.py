"""Our YAML's ``fence`` and ``rally_points`` (documented in missions/README.md): the same
geofence and rally points a `.plan` carries, in the YAML's own spelling.

```yaml
fence:
  polygons:                    # each: inclusion (true = stay inside), vertices [[lat, lon], ...] (>= 3)
    - {inclusion: true, vertices: [[-35.368, 149.160], [-35.355, 149.160], [-35.355, 149.175]]}
  circles:                     # each: inclusion, lat_deg, lon_deg, radius_m (> 0)
    - {inclusion: false, lat_deg: -35.3598, lon_deg: 149.1687, radius_m: 45.5}
  breach_return: {lat_deg: -35.362, lon_deg: 149.164, alt_m: 60}   # optional, alt above home
rally_points:                  # each: lat_deg, lon_deg, alt_m (above home)
  - {lat_deg: -35.3654, lon_deg: 149.1623, alt_m: 50}
```

Unknown keys, wrong types, non-finite numbers and out-of-range positions are refused with
the key path and line. The writer writes every number as a shortest round-trip float, so
reading it back gives an equal fence.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import NoReturn

from carrot_mav.core.geofence import FenceCircle, FencePolygon, GeoFence, RallyPoint
from carrot_mav.files.mission_common import as_float, fail

_FENCE_KEYS = ("polygons", "circles", "breach_return")
_POLYGON_KEYS = ("inclusion", "vertices")
_CIRCLE_KEYS = ("inclusion", "lat_deg", "lon_deg", "radius_m")
_POINT_KEYS = ("lat_deg", "lon_deg", "alt_m")
_MAX_ENTRIES = 10_000


def _line(node: object, key: object = None) -> int | None:
    lines = getattr(node, "key_lines", {})
    return lines[key] if key is not None and key in lines else getattr(node, "line", None)


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, path: str, message: str, node: object, key: object = None) -> NoReturn:
        fail(f"{path}: {message}"[:300], self.source, line=_line(node, key))

    def mapping(self, node: object, path: str, keys: tuple[str, ...], parent: object, key: object = None,
                required: tuple[str, ...] = ()) -> Mapping:
        if not isinstance(node, Mapping):
            self.fail(path, "must be a mapping", parent, key)
        for key in node:
            if key not in keys:
                self.fail(path, f"unknown key {key!r} (allowed: {', '.join(keys)})", node, key)
        for key in required:
            if key not in node:
                self.fail(path, f"missing key '{key}'", node)
        return node

    def entries(self, node: Mapping, key: str, path: str) -> list:
        value = node.get(key, [])
        if not isinstance(value, list) or len(value) > _MAX_ENTRIES:
            self.fail(path, f"must be a list (at most {_MAX_ENTRIES} entries)", node, key)
        return value

    def number(self, node: Mapping, key: str, path: str) -> float:
        value = as_float(node[key])
        if value is None or not math.isfinite(value):
            self.fail(f"{path}.{key}", f"must be a finite number, got {node[key]!r}"[:100], node, key)
        return value

    def flag(self, node: Mapping, key: str, path: str) -> bool:
        if not isinstance(node[key], bool):
            self.fail(f"{path}.{key}", f"must be true or false, got {node[key]!r}"[:100], node, key)
        return node[key]

    def build(self, path: str, node: object, kind: type, **fields: object) -> object:
        try:
            return kind(**fields)
        except ValueError as exc:
            self.fail(path, str(exc), node)

    def polygon(self, node: object, path: str, parent: object) -> FencePolygon:
        entry = self.mapping(node, path, _POLYGON_KEYS, parent, "polygons", required=_POLYGON_KEYS)
        vertices = []
        for index, vertex in enumerate(self.entries(entry, "vertices", f"{path}.vertices")):
            numbers = [as_float(v) for v in vertex] if isinstance(vertex, list) else []
            if len(numbers) != 2 or any(n is None or not math.isfinite(n) for n in numbers):
                self.fail(f"{path}.vertices[{index}]", f"must be [lat_deg, lon_deg], got {vertex!r}"[:120],
                          entry, "vertices")
            vertices.append((numbers[0], numbers[1]))
        return self.build(path, entry, FencePolygon, inclusion=self.flag(entry, "inclusion", path),  # type: ignore[return-value]
                          vertices=tuple(vertices))

    def circle(self, node: object, path: str, parent: object) -> FenceCircle:
        entry = self.mapping(node, path, _CIRCLE_KEYS, parent, "circles", required=_CIRCLE_KEYS)
        return self.build(path, entry, FenceCircle, inclusion=self.flag(entry, "inclusion", path),  # type: ignore[return-value]
                          **{key: self.number(entry, key, path) for key in _CIRCLE_KEYS[1:]})

    def point(self, node: object, path: str, parent: object, key: str) -> RallyPoint:
        entry = self.mapping(node, path, _POINT_KEYS, parent, key, required=_POINT_KEYS)
        return self.build(path, entry, RallyPoint,  # type: ignore[return-value]
                          **{key: self.number(entry, key, path) for key in _POINT_KEYS})


def load_fence_yaml(document: Mapping, source: str) -> GeoFence | None:
    """The document's ``fence`` (None when it has none, or an empty one)."""
    if "fence" not in document:
        return None
    reader = _Reader(source)
    node = reader.mapping(document["fence"], "fence", _FENCE_KEYS, document, "fence")
    polygons = tuple(reader.polygon(entry, f"fence.polygons[{i}]", node)
                     for i, entry in enumerate(reader.entries(node, "polygons", "fence.polygons")))
    circles = tuple(reader.circle(entry, f"fence.circles[{i}]", node)
                    for i, entry in enumerate(reader.entries(node, "circles", "fence.circles")))
    breach = (reader.point(node["breach_return"], "fence.breach_return", node, "breach_return")
              if "breach_return" in node else None)
    fence = GeoFence(polygons=polygons, circles=circles, breach_return=breach)
    return None if fence.empty else fence


def load_rally_yaml(document: Mapping, source: str) -> tuple[RallyPoint, ...]:
    """The document's ``rally_points`` (none when the key is missing)."""
    if "rally_points" not in document:
        return ()
    reader = _Reader(source)
    return tuple(reader.point(entry, f"rally_points[{i}]", document, "rally_points")
                 for i, entry in enumerate(reader.entries(document, "rally_points", "rally_points")))


def _point(point: RallyPoint) -> dict:
    return {"lat_deg": float(point.lat_deg), "lon_deg": float(point.lon_deg), "alt_m": float(point.alt_m)}


def fence_yaml(fence: GeoFence | None, rally_points: tuple[RallyPoint, ...]) -> dict:
    """The ``fence`` and ``rally_points`` keys for a document (only those there is something for)."""
    document: dict = {}
    if fence is not None and not fence.empty:
        body: dict = {}
        if fence.polygons:
            body["polygons"] = [{"inclusion": p.inclusion, "vertices": [[float(a), float(b)] for a, b in p.vertices]}
                                for p in fence.polygons]
        if fence.circles:
            body["circles"] = [{"inclusion": c.inclusion, "lat_deg": float(c.lat_deg), "lon_deg": float(c.lon_deg),
                                "radius_m": float(c.radius_m)} for c in fence.circles]
        if fence.breach_return is not None:
            body["breach_return"] = _point(fence.breach_return)
        document["fence"] = body
    if rally_points:
        document["rally_points"] = [_point(p) for p in rally_points]
    return document
