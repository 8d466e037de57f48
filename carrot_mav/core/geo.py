"""WGS84 geodetic coordinates <-> a local north/east plane about an origin.

Units for the whole module: latitude and longitude in degrees (they only exist at the
file and MAVLink edges), heights in metres above the WGS84 ellipsoid (or any datum the
caller uses consistently: only differences to the origin's height matter), local
coordinates in metres. The origin is marked with a trailing 0 (``lat0_deg``), as in
pymap3d.

The local frame is the tangent plane at the origin (north, east, up). ``geodetic_to_ne``
projects a point on that plane; ``ne_to_geodetic`` is its exact inverse for a point at a
given height, so that mission altitudes are never derived from the local "up".
The conversion goes through Earth-centred Earth-fixed coordinates, so it holds anywhere
on Earth, across the antimeridian and near the poles. Every function takes scalars or
numpy arrays (broadcast together).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
"""What the conversions return: numpy float arrays (0-d for scalar input)."""

WGS84_A_M = 6378137.0
"""WGS84 semi-major axis [m]."""
WGS84_F = 1.0 / 298.257223563
"""WGS84 flattening [-]."""
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)
"""WGS84 first eccentricity squared [-]."""
GRAVITY_M_S2 = 9.80665
"""Standard gravity [m/s^2] (the guidance laws' bank limits and the point-mass model)."""


@dataclass(frozen=True, kw_only=True, slots=True)
class GeoPoint:
    """A WGS84 position: latitude and longitude [deg], height [m]."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0

    def __post_init__(self) -> None:
        if not -90.0 <= self.lat_deg <= 90.0:
            raise ValueError(f"latitude must be within [-90, 90] deg, got {self.lat_deg}")
        if not -180.0 <= self.lon_deg <= 360.0:
            raise ValueError(f"longitude must be within [-180, 360] deg, got {self.lon_deg}")
        if not np.isfinite(self.alt_m):
            raise ValueError(f"altitude must be finite, got {self.alt_m}")


@dataclass(frozen=True, kw_only=True, slots=True)
class PointNE:
    """A point of the local plane: metres north and east of the origin."""

    north_m: float
    east_m: float


def geodetic_to_ecef(lat_deg: ArrayLike, lon_deg: ArrayLike,
                     alt_m: ArrayLike = 0.0) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Geodetic -> ECEF x, y, z [m]."""
    lat = np.radians(lat_deg)
    lon = np.radians(lon_deg)
    h = np.asarray(alt_m, dtype=float)
    sin_lat = np.sin(lat)
    n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * sin_lat * sin_lat)
    x = (n + h) * np.cos(lat) * np.cos(lon)
    y = (n + h) * np.cos(lat) * np.sin(lon)
    z = (n * (1.0 - WGS84_E2) + h) * sin_lat
    return x, y, z


def ecef_to_geodetic(x: ArrayLike, y: ArrayLike, z: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
    """ECEF [m] -> latitude, longitude [deg], height [m] (Bowring's iteration).

    The height formula used is well conditioned at the poles as well as the equator.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    z = np.asarray(z, dtype=float)
    p = np.hypot(x, y)
    lon = np.arctan2(y, x)
    lat = np.arctan2(z, p * (1.0 - WGS84_E2))
    for _ in range(6):
        sin_lat = np.sin(lat)
        n = WGS84_A_M / np.sqrt(1.0 - WGS84_E2 * sin_lat * sin_lat)
        lat = np.arctan2(z + WGS84_E2 * n * sin_lat, p)
    sin_lat = np.sin(lat)
    h = p * np.cos(lat) + z * sin_lat - WGS84_A_M * np.sqrt(1.0 - WGS84_E2 * sin_lat * sin_lat)
    return np.degrees(lat), np.degrees(lon), h


def _rotation(lat0_deg: float, lon0_deg: float) -> tuple[float, float, float, float]:
    lat0 = np.radians(lat0_deg)
    lon0 = np.radians(lon0_deg)
    return np.sin(lat0), np.cos(lat0), np.sin(lon0), np.cos(lon0)


def geodetic_to_neu(
    lat_deg: ArrayLike,
    lon_deg: ArrayLike,
    alt_m: ArrayLike,
    lat0_deg: float,
    lon0_deg: float,
    alt0_m: float = 0.0,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Geodetic -> local north, east, up [m] about the origin (lat0, lon0, alt0)."""
    x, y, z = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
    x0, y0, z0 = geodetic_to_ecef(lat0_deg, lon0_deg, alt0_m)
    dx, dy, dz = x - x0, y - y0, z - z0
    sl, cl, so, co = _rotation(lat0_deg, lon0_deg)
    east = -so * dx + co * dy
    north = -sl * co * dx - sl * so * dy + cl * dz
    up = cl * co * dx + cl * so * dy + sl * dz
    return north, east, up


def neu_to_geodetic(
    north_m: ArrayLike,
    east_m: ArrayLike,
    up_m: ArrayLike,
    lat0_deg: float,
    lon0_deg: float,
    alt0_m: float = 0.0,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Local north, east, up [m] about the origin -> latitude, longitude [deg], height [m]."""
    n = np.asarray(north_m, dtype=float)
    e = np.asarray(east_m, dtype=float)
    u = np.asarray(up_m, dtype=float)
    sl, cl, so, co = _rotation(lat0_deg, lon0_deg)
    dx = -so * e - sl * co * n + cl * co * u
    dy = co * e - sl * so * n + cl * so * u
    dz = cl * n + sl * u
    x0, y0, z0 = geodetic_to_ecef(lat0_deg, lon0_deg, alt0_m)
    lat, lon, h = ecef_to_geodetic(x0 + dx, y0 + dy, z0 + dz)
    return lat, _wrap_lon_deg(lon), h


def geodetic_to_ne(lat_deg: ArrayLike, lon_deg: ArrayLike, origin: GeoPoint,
                   alt_m: ArrayLike | None = None) -> tuple[FloatArray, FloatArray]:
    """Geodetic -> local north, east [m] about ``origin``.

    The point is taken at height ``alt_m`` (default: the origin's height) and projected
    on the origin's tangent plane.
    """
    h = origin.alt_m if alt_m is None else alt_m
    north, east, _ = geodetic_to_neu(lat_deg, lon_deg, h, origin.lat_deg, origin.lon_deg, origin.alt_m)
    return north, east


def ne_to_geodetic(north_m: ArrayLike, east_m: ArrayLike, origin: GeoPoint,
                   alt_m: ArrayLike | None = None) -> tuple[FloatArray, FloatArray]:
    """Local north, east [m] about ``origin`` -> latitude, longitude [deg].

    Finds the point at height ``alt_m`` (default: the origin's height) whose projection
    on the tangent plane is (north, east): the exact inverse of ``geodetic_to_ne``.
    """
    h_target = np.asarray(origin.alt_m if alt_m is None else alt_m, dtype=float)
    n = np.asarray(north_m, dtype=float)
    e = np.asarray(east_m, dtype=float)
    # The plane drops away from the ellipsoid as d^2 / 2R: start there, then step along
    # the origin's up until the height is right (dh/du = cos(angle between normals) ~ 1).
    up = h_target - origin.alt_m - (n * n + e * e) / (2.0 * WGS84_A_M)
    for _ in range(5):
        lat, lon, h = neu_to_geodetic(n, e, up, origin.lat_deg, origin.lon_deg, origin.alt_m)
        up = up - (h - h_target)
    return lat, lon


def _wrap_lon_deg(lon_deg: ArrayLike) -> FloatArray:
    return (np.asarray(lon_deg) + 180.0) % 360.0 - 180.0


def bearing_rad(d_north_m: float, d_east_m: float) -> float:
    """Bearing of a local vector [rad], from north, clockwise positive."""
    return float(np.arctan2(d_east_m, d_north_m))
