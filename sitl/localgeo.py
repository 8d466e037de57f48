"""Fast local -> geodetic conversion for the fake vehicle's telemetry.

``carrot_mav.core.geo.ne_to_geodetic`` is exact but costs ~0.1 ms a call, and the vehicle
reports its position up to 50 times a simulated second at high speed-ups. This inverts
``geodetic_to_ne`` (the forward map, ~10 us) by Newton steps from a spherical first
guess, so the companion, which uses ``geodetic_to_ne``, gets back exactly the vehicle's
local position (to well under a millimetre within tens of kilometres). Pure.
"""

from __future__ import annotations

import math

from carrot_mav.core.geo import WGS84_A_M, WGS84_E2, GeoPoint, geodetic_to_ne


def ne_to_latlon(north_m: float, east_m: float, origin: GeoPoint, alt_m: float) -> tuple[float, float]:
    """Latitude and longitude [deg] of the point at ``alt_m`` that projects to (north, east)."""
    lat0 = math.radians(origin.lat_deg)
    s = math.sin(lat0)
    w = math.sqrt(1.0 - WGS84_E2 * s * s)
    meridian = WGS84_A_M * (1.0 - WGS84_E2) / (w * w * w) + alt_m
    normal = (WGS84_A_M / w + alt_m) * max(math.cos(lat0), 1e-9)
    lat = origin.lat_deg + math.degrees(north_m / meridian)
    lon = origin.lon_deg + math.degrees(east_m / normal)
    for _ in range(8):  # usually 1-2 steps; far from the origin at high latitude, more
        n, e = geodetic_to_ne(lat, lon, origin, alt_m)
        dn, de = north_m - float(n), east_m - float(e)
        if abs(dn) < 1e-5 and abs(de) < 1e-5:
            break
        lat += math.degrees(dn / meridian)
        lon += math.degrees(de / normal)
    lon = (lon + 180.0) % 360.0 - 180.0
    return lat, lon
