"""Geodesy: round trips, agreement with pymap3d, antimeridian and high latitude."""

import math

import numpy as np
import pymap3d
from hypothesis import given, settings
from hypothesis import strategies as st

from carrot_mav.core.geo import GeoPoint, geodetic_to_ne, ne_to_geodetic

origins = st.builds(
    GeoPoint,
    lat_deg=st.floats(-85.0, 85.0),
    lon_deg=st.floats(-180.0, 180.0),
    alt_m=st.floats(-400.0, 5000.0),
)
offsets = st.floats(-50_000.0, 50_000.0)


@given(origin=origins, north=offsets, east=offsets)
@settings(max_examples=300, deadline=None)
def test_given_a_point_within_50km_when_converted_there_and_back_then_it_moves_under_1mm(origin, north, east):
    if math.hypot(north, east) > 50_000.0:
        north, east = north / 2.0, east / 2.0
    lat, lon = ne_to_geodetic(north, east, origin)
    n2, e2 = geodetic_to_ne(lat, lon, origin)
    assert math.hypot(n2 - north, e2 - east) < 1e-3


@given(origin=origins, north=offsets, east=offsets)
@settings(max_examples=200, deadline=None)
def test_geodetic_to_local_agrees_with_pymap3d_within_1cm(origin, north, east):
    lat, lon = ne_to_geodetic(north, east, origin)
    ref_n, ref_e, _ = pymap3d.geodetic2ned(lat, lon, origin.alt_m, origin.lat_deg, origin.lon_deg, origin.alt_m)
    n, e = geodetic_to_ne(lat, lon, origin)
    assert abs(n - ref_n) < 0.01 and abs(e - ref_e) < 0.01


def test_at_50km_east_pymap3d_and_we_agree_on_both_directions():
    origin = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
    lat, lon, _ = pymap3d.ned2geodetic(0.0, 50_000.0, 0.0, origin.lat_deg, origin.lon_deg, origin.alt_m)
    n, e = geodetic_to_ne(lat, lon, origin)
    ref_n, ref_e, _ = pymap3d.geodetic2ned(lat, lon, origin.alt_m, origin.lat_deg, origin.lon_deg, origin.alt_m)
    assert abs(n - ref_n) < 0.01 and abs(e - ref_e) < 0.01
    assert 49_990.0 < e < 50_000.0  # the surface point drops below the tangent plane


def test_across_the_antimeridian_east_is_east():
    origin = GeoPoint(lat_deg=-16.5, lon_deg=179.99, alt_m=0.0)
    n, e = geodetic_to_ne(-16.5, -179.99, origin)  # 0.02 deg further east, across 180
    expected = 0.02 * math.pi / 180.0 * 6378137.0 * math.cos(math.radians(16.5))
    assert abs(n) < 5.0
    assert abs(e - expected) < 0.01 * expected
    lat, lon = ne_to_geodetic(n, e, origin)
    assert abs(lat + 16.5) < 1e-9 and abs(lon + 179.99) < 1e-9


def test_at_80_degrees_latitude_round_trip_and_scale():
    origin = GeoPoint(lat_deg=80.0, lon_deg=10.0, alt_m=100.0)
    lat, lon = ne_to_geodetic(np.array([0.0, 20_000.0]), np.array([20_000.0, 0.0]), origin)
    n, e = geodetic_to_ne(lat, lon, origin)
    assert np.allclose(n, [0.0, 20_000.0], atol=1e-3)
    assert np.allclose(e, [20_000.0, 0.0], atol=1e-3)
    # 20 km east at 80 deg N is about 1 degree of longitude (cos 80 ~ 0.17)
    assert 0.9 < lon[0] - 10.0 < 1.1


def test_vectorised_input_gives_the_same_as_scalars():
    origin = GeoPoint(lat_deg=47.4, lon_deg=8.5, alt_m=400.0)
    north = np.linspace(-3000, 3000, 7)
    east = np.linspace(2000, -2000, 7)
    lat, lon = ne_to_geodetic(north, east, origin)
    for i in range(7):
        la, lo = ne_to_geodetic(north[i], east[i], origin)
        assert la == lat[i] and lo == lon[i]
