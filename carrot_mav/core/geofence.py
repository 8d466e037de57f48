"""What a ground station plans beside a mission's items: a geofence of inclusion and
exclusion polygons and circles, a breach return point, and rally points, as values in
degrees (and metres above home), each checked when made (finite, latitude and longitude in
range, at least three vertices, a positive radius).

This module owns those values; a ``Mission`` carries them (carrot_mav.core.mission), the
geometry of a leg against the fence is carrot_mav.core.fence, the files and the wire read and
write them (carrot_mav.files.plan_fence, yaml_fence; carrot_mav.mavlink.fence_items).
Pure data: no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def _check_lat_lon(lat_deg: float, lon_deg: float) -> None:
    if not (math.isfinite(lat_deg) and -90.0 <= lat_deg <= 90.0):
        raise ValueError(f"latitude must be within [-90, 90] deg, got {lat_deg!r}")
    if not (math.isfinite(lon_deg) and -180.0 <= lon_deg <= 180.0):
        raise ValueError(f"longitude must be within [-180, 180] deg, got {lon_deg!r}")


@dataclass(frozen=True, kw_only=True, slots=True)
class FencePolygon:
    """A geofence polygon: ``vertices`` as (lat_deg, lon_deg) in order, at least three, the
    last not repeating the first. ``inclusion`` True = the aircraft must stay inside it,
    False = it must keep out."""

    inclusion: bool
    vertices: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        if len(self.vertices) < 3:
            raise ValueError(f"a fence polygon needs at least 3 vertices, got {len(self.vertices)}")
        for lat_deg, lon_deg in self.vertices:
            _check_lat_lon(lat_deg, lon_deg)


@dataclass(frozen=True, kw_only=True, slots=True)
class FenceCircle:
    """A geofence circle: centre [deg], ``radius_m`` [m] > 0; ``inclusion`` as for polygons."""

    inclusion: bool
    lat_deg: float
    lon_deg: float
    radius_m: float

    def __post_init__(self) -> None:
        _check_lat_lon(self.lat_deg, self.lon_deg)
        if not (math.isfinite(self.radius_m) and self.radius_m > 0.0):
            raise ValueError(f"a fence circle radius must be a finite number > 0 m, got {self.radius_m!r}")


@dataclass(frozen=True, kw_only=True, slots=True)
class RallyPoint:
    """A rally point: where to go instead of home. ``alt_m`` is above home (QGroundControl
    sends rally points in MAV_FRAME_GLOBAL_RELATIVE_ALT)."""

    lat_deg: float
    lon_deg: float
    alt_m: float

    def __post_init__(self) -> None:
        _check_lat_lon(self.lat_deg, self.lon_deg)
        if not math.isfinite(self.alt_m):
            raise ValueError(f"altitude must be finite, got {self.alt_m!r}")


@dataclass(frozen=True, kw_only=True, slots=True)
class GeoFence:
    """A mission's geofence: inclusion/exclusion polygons and circles, and the point to fly
    to on a breach (``breach_return``, altitude above home) when one is set."""

    polygons: tuple[FencePolygon, ...] = ()
    circles: tuple[FenceCircle, ...] = ()
    breach_return: RallyPoint | None = None

    @property
    def empty(self) -> bool:
        """True when the fence holds no polygon, circle or return point."""
        return not (self.polygons or self.circles or self.breach_return)
