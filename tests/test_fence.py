"""Geofence geometry on the local plane (carrot_mav.core.fence): which legs leave an
inclusion zone or enter an exclusion zone."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from carrot_mav.core.fence import Zone, breaches, inside_polygon, leg_breaches, segments_cross, zones_on_plane
from carrot_mav.core.geo import GeoPoint, PointNE, ne_to_geodetic
from carrot_mav.core.geofence import FenceCircle, FencePolygon, GeoFence
from carrot_mav.core.legs import Leg
from carrot_mav.core.shapes import Line, Orbit


def p(n: float, e: float) -> PointNE:
    return PointNE(north_m=n, east_m=e)


# A "U" (concave): 0..300 m square with a notch from the north edge down to 100 m, 100..200 m east.
U = (p(0, 0), p(300, 0), p(300, 100), p(100, 100), p(100, 200), p(300, 200), p(300, 300), p(0, 300))
U_IN = Zone(inclusion=True, label="inclusion polygon 1", vertices=U)
U_OUT = Zone(inclusion=False, label="exclusion polygon 1", vertices=U)
DISC_IN = Zone(inclusion=True, label="inclusion circle 1", centre=p(0, 0), radius_m=100.0)
DISC_OUT = Zone(inclusion=False, label="exclusion circle 1", centre=p(0, 0), radius_m=100.0)


def test_points_in_a_concave_polygon_boundary_counts_as_inside() -> None:
    assert inside_polygon(p(50, 150), U) and inside_polygon(p(250, 50), U)
    assert not inside_polygon(p(250, 150), U)  # in the notch
    assert inside_polygon(p(0, 150), U) and inside_polygon(p(100, 150), U)  # on edges
    assert not inside_polygon(p(-1, 150), U)


def test_given_a_line_across_the_notch_then_it_leaves_the_inclusion_polygon() -> None:
    assert breaches(U_IN, line=(p(250, 50), p(250, 250)))  # both ends inside, the middle in the notch
    assert not breaches(U_IN, line=(p(50, 50), p(50, 250)))  # below the notch
    assert not breaches(U_IN, line=(p(100, 50), p(100, 250)))  # along the notch's floor: touching is not leaving
    assert breaches(U_IN, line=(p(50, 50), p(50, 350)))  # out of the east side


def test_given_an_exclusion_polygon_then_a_line_through_the_notch_does_not_enter_it() -> None:
    assert not breaches(U_OUT, line=(p(400, 150), p(150, 150)))  # down into the notch only
    assert breaches(U_OUT, line=(p(400, 150), p(50, 150)))  # through the notch's floor
    assert breaches(U_OUT, line=(p(-50, -50), p(50, 50)))  # ends inside
    assert not breaches(U_OUT, line=(p(-10, -10), p(-10, 400)))  # alongside, outside


def test_circles_and_orbits() -> None:
    assert not breaches(DISC_IN, line=(p(-50, 0), p(50, 0)))
    assert breaches(DISC_IN, line=(p(-50, 0), p(150, 0)))
    assert breaches(DISC_OUT, line=(p(-200, 50), p(200, 50)))  # passes 50 m from the centre
    assert not breaches(DISC_OUT, line=(p(-200, 150), p(200, 150)))
    assert not breaches(DISC_IN, circle=(p(20, 0), 70.0)) and breaches(DISC_IN, circle=(p(40, 0), 70.0))
    assert breaches(DISC_OUT, circle=(p(150, 0), 70.0)) and not breaches(DISC_OUT, circle=(p(200, 0), 70.0))
    assert not breaches(DISC_OUT, circle=(p(0, 0), 150.0))  # the orbit goes round the zone, never in it
    assert breaches(U_IN, circle=(p(50, 150), 80.0)) and not breaches(U_IN, circle=(p(50, 150), 45.0))
    assert breaches(U_OUT, circle=(p(250, 150), 80.0)) and not breaches(U_OUT, circle=(p(250, 150), 45.0))


def test_segments_cross_only_at_an_inner_point() -> None:
    assert segments_cross(p(0, 0), p(10, 10), p(0, 10), p(10, 0))
    assert not segments_cross(p(0, 0), p(5, 5), p(5, 5), p(10, 0))  # touching at an end


def test_zones_come_from_the_fence_in_the_local_plane_and_legs_are_reported_once() -> None:
    origin = GeoPoint(lat_deg=47.4, lon_deg=8.5, alt_m=400.0)
    corners = [ne_to_geodetic(n, e, origin) for n, e in ((-100, -100), (100, -100), (100, 100), (-100, 100))]
    fence = GeoFence(polygons=(FencePolygon(inclusion=True, vertices=tuple((float(a), float(b))
                                                                          for a, b, *_ in corners)),),
                     circles=(FenceCircle(inclusion=False, lat_deg=47.4, lon_deg=8.5, radius_m=20.0),))
    zones = zones_on_plane(fence, origin)
    assert [zone.label for zone in zones] == ["inclusion polygon 1", "exclusion circle 1"]
    assert abs(zones[0].vertices[2].north_m - 100.0) < 1e-6 and abs(zones[1].centre.east_m) < 1e-9
    out = Leg(index=0, kind="line", item_seq=1, alt_m=50, line=Line(start=p(-50, -50), end=p(50, 50)))
    again = Leg(index=3, kind="line", item_seq=1, alt_m=50, line=Line(start=p(-50, -50), end=p(50, 50)))
    orbit = Leg(index=1, kind="orbit", item_seq=2, alt_m=50, orbit=Orbit(centre=p(60, 60), radius_m=45.0))
    found = [(leg.index, zone.label) for leg, zone in leg_breaches(zones, [out, orbit, again])]
    assert found == [(0, "exclusion circle 1"), (1, "inclusion polygon 1")]


@given(st.floats(0, 300), st.floats(0, 300), st.floats(0, 300), st.floats(0, 300))
def test_a_segment_in_the_lower_bar_of_the_u_never_leaves_it_and_is_inside_the_exclusion_twin(
        n1: float, n2: float, e1: float, e2: float) -> None:
    a, b = p(n1 / 3, e1), p(n2 / 3, e2)  # the bar 0..100 m north is convex and inside the U
    assert not breaches(U_IN, line=(a, b))
    strictly_inside = 1e-3 < a.north_m < 100 - 1e-3 and 1e-3 < a.east_m < 300 - 1e-3  # off the edges
    if strictly_inside:
        assert breaches(U_OUT, line=(a, b))
