"""The carrot-chasing law: geometry properties (Hypothesis) and closed-loop behaviour."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import CarrotGains, NavState, follow_line, follow_orbit
from carrot_mav.core.model import AircraftState, Wind
from carrot_mav.core.shapes import Line, Orbit
from carrot_mav.files.config import load_config
from tests.closed_loop import fly, settle_time

coord = st.floats(-5000.0, 5000.0)
angle = st.floats(-10.0, 10.0)
speed = st.floats(0.0, 60.0)
points = st.builds(PointNE, north_m=coord, east_m=coord)
navs = st.builds(NavState, position=points, course_rad=angle, ground_speed_m_s=speed, heading_rad=angle,
                 airspeed_m_s=speed)
gains_st = st.builds(CarrotGains, lookahead_m=st.floats(0.5, 200.0), lookahead_time_s=st.floats(0.0, 5.0),
                     k1=st.floats(0.05, 50.0), k2=st.floats(0.0, 50.0),
                     orbit_lookahead_rad=st.floats(0.05, 1.5), bank_limit_rad=st.floats(0.1, 1.3),
                     intercept_limit_rad=st.floats(0.1, math.pi), curvature_feedforward=st.booleans(),
                     min_ground_speed_m_s=st.just(3.0), orbit_tangent=st.just(False),
                     wind_rate_correction=st.just(False), reversal_upwind=st.just(False),
                     slow_wind_heading=st.just(False))
lines = st.builds(Line, start=points, end=points)
orbits = st.builds(Orbit, centre=points, radius_m=st.floats(1.0, 2000.0), clockwise=st.booleans())
DEFAULT = load_config().gains


def _mirror(p: PointNE) -> PointNE:
    return PointNE(north_m=p.north_m, east_m=-p.east_m)


def _mirror_nav(nav: NavState) -> NavState:
    return NavState(position=_mirror(nav.position), course_rad=-nav.course_rad,
                    ground_speed_m_s=nav.ground_speed_m_s, heading_rad=-nav.heading_rad,
                    airspeed_m_s=nav.airspeed_m_s)


def _rotate(p: PointNE, a: float) -> PointNE:
    c, s = math.cos(a), math.sin(a)
    return PointNE(north_m=c * p.north_m - s * p.east_m, east_m=s * p.north_m + c * p.east_m)


def _behind(g, nav, gains) -> bool:
    """True when the target is exactly behind: left and right turns are equally right."""
    psi = nav.course_rad if nav.ground_speed_m_s >= gains.min_ground_speed_m_s else nav.heading_rad
    return abs(abs(wrap_pi(g.desired_course_rad - psi)) - math.pi) < 1e-5


def _finite(g) -> bool:
    return all(math.isfinite(v) for v in (g.yaw_rate_rad_s, g.lateral_accel_m_s2, g.desired_course_rad,
                                          g.vtp.north_m, g.vtp.east_m, g.xtrack_m, g.along_track_m))


def test_track_due_north_aircraft_20m_east_has_xtrack_plus_20_and_turns_left():
    nav = NavState(position=PointNE(north_m=0.0, east_m=20.0), course_rad=0.0, ground_speed_m_s=20.0,
                   heading_rad=0.0, airspeed_m_s=20.0)
    g = follow_line(nav, Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=100.0, east_m=0.0)),
                    CarrotGains.paper(lookahead_m=5.0, k1=0.5, k2=0.0))
    assert g.xtrack_m == pytest.approx(20.0)
    assert g.along_track_m == pytest.approx(0.0)
    assert g.vtp == PointNE(north_m=5.0, east_m=0.0)
    assert g.yaw_rate_rad_s < 0.0 and g.lateral_accel_m_s2 < 0.0


@given(nav=navs, line=lines, gains=gains_st)
@settings(max_examples=400, deadline=None)
def test_line_command_is_finite_bounded_and_vtp_on_the_line(nav, line, gains):
    g = follow_line(nav, line, gains)
    assert _finite(g)
    assert abs(g.lateral_accel_m_s2) <= gains.accel_limit_m_s2 + 1e-9
    if line.length_m > 1e-3:
        # the VTP lies on the line through start and end: zero cross-track from it
        theta = line.bearing_rad
        dn, de = g.vtp.north_m - line.start.north_m, g.vtp.east_m - line.start.east_m
        assert abs(-dn * math.sin(theta) + de * math.cos(theta)) < 1e-6 * max(1.0, abs(dn) + abs(de))


@given(nav=navs, orbit=orbits, gains=gains_st)
@settings(max_examples=400, deadline=None)
def test_orbit_command_is_finite_bounded_and_vtp_on_the_circle(nav, orbit, gains):
    g = follow_orbit(nav, orbit, gains)
    assert _finite(g)
    assert abs(g.lateral_accel_m_s2) <= gains.accel_limit_m_s2 + 1e-9
    r = math.hypot(g.vtp.north_m - orbit.centre.north_m, g.vtp.east_m - orbit.centre.east_m)
    assert r == pytest.approx(orbit.radius_m, rel=1e-9, abs=1e-6)


@given(nav=navs, line=lines, gains=gains_st)
@settings(max_examples=300, deadline=None)
def test_mirrored_geometry_gives_the_mirrored_command(nav, line, gains):
    g = follow_line(nav, line, gains)
    m = follow_line(_mirror_nav(nav), Line(start=_mirror(line.start), end=_mirror(line.end)), gains)
    if _behind(g, nav, gains):
        return  # exactly behind: either turn is right, the tie breaks one way
    assert m.lateral_accel_m_s2 == pytest.approx(-g.lateral_accel_m_s2, abs=1e-6)
    assert m.xtrack_m == pytest.approx(-g.xtrack_m, abs=1e-6)


@given(nav=navs, orbit=orbits, gains=gains_st, turn=st.floats(-math.pi, math.pi))
@settings(max_examples=300, deadline=None)
def test_rotating_everything_gives_the_same_command(nav, orbit, gains, turn):
    line = Line(start=orbit.centre, end=nav.position)
    rotated_nav = NavState(position=_rotate(nav.position, turn), course_rad=nav.course_rad + turn,
                           ground_speed_m_s=nav.ground_speed_m_s, heading_rad=nav.heading_rad + turn,
                           airspeed_m_s=nav.airspeed_m_s)
    for law, shape, rotated in (
        (follow_orbit, orbit, Orbit(centre=_rotate(orbit.centre, turn), radius_m=orbit.radius_m,
                                    clockwise=orbit.clockwise)),
        (follow_line, Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=300.0, east_m=40.0)),
         Line(start=PointNE(north_m=0.0, east_m=0.0), end=_rotate(PointNE(north_m=300.0, east_m=40.0), turn))),
    ):
        g, r = law(nav, shape, gains), law(rotated_nav, rotated, gains)
        if _behind(g, nav, gains):
            continue
        assert r.lateral_accel_m_s2 == pytest.approx(g.lateral_accel_m_s2, abs=1e-5)
        assert r.xtrack_m == pytest.approx(g.xtrack_m, abs=1e-5)
    del line


def test_degenerate_cases_give_finite_defined_commands():
    here = PointNE(north_m=10.0, east_m=10.0)
    nav = NavState(position=here, course_rad=0.3, ground_speed_m_s=0.0, heading_rad=0.3, airspeed_m_s=0.0)
    on_point = follow_line(nav, Line(start=here, end=here), DEFAULT)
    assert on_point.yaw_rate_rad_s == 0.0 and on_point.xtrack_m == 0.0
    on_centre = follow_orbit(nav, Orbit(centre=here, radius_m=50.0), DEFAULT)
    assert on_centre.yaw_rate_rad_s == 0.0 and on_centre.xtrack_m == pytest.approx(50.0)
    moving = NavState(position=here, course_rad=0.3, ground_speed_m_s=20.0, heading_rad=0.3, airspeed_m_s=20.0)
    on_waypoint = follow_line(moving, Line(start=PointNE(north_m=0.0, east_m=0.0), end=here), DEFAULT)
    assert _finite(on_waypoint) and on_waypoint.xtrack_m == pytest.approx(0.0, abs=1e-9)


def test_below_the_ground_speed_threshold_the_law_steers_the_heading():
    line = Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=1000.0, east_m=0.0))
    # flying north into a 20 m/s headwind at 21 m/s: ground speed 1 m/s, course unreliable
    nav = NavState(position=PointNE(north_m=0.0, east_m=0.0), course_rad=math.pi, ground_speed_m_s=1.0,
                   heading_rad=0.0, airspeed_m_s=21.0)
    g = follow_line(nav, line, DEFAULT)
    assert abs(g.yaw_rate_rad_s) < 1e-9  # heading already along the track


HEADINGS = [k * math.pi / 4.0 for k in range(8)]
OFFSETS = [-150.0, -20.0, 40.0, 250.0]
BEARINGS = [math.radians(b) for b in (30.0, 120.0, 210.0, 300.0)]  # one line into each quadrant
CONVERGE_WITHIN_S = 60.0


@pytest.mark.parametrize("bearing", BEARINGS, ids=["NE", "SE", "SW", "NW"])
def test_from_8_headings_and_4_offsets_the_default_law_converges_within_60s(bearing):
    line = Line(start=PointNE(north_m=0.0, east_m=0.0),
                end=PointNE(north_m=5000.0 * math.cos(bearing), east_m=5000.0 * math.sin(bearing)))
    worst = 0.0
    for heading in HEADINGS:
        for offset in OFFSETS:
            start_n = 300.0 * math.cos(bearing) - offset * math.sin(bearing)
            start_e = 300.0 * math.sin(bearing) + offset * math.cos(bearing)
            state = AircraftState(north_m=start_n, east_m=start_e, alt_m=100.0, heading_rad=heading,
                                  airspeed_m_s=22.0)
            times, errors, _ = fly(line, DEFAULT, state, seconds=CONVERGE_WITHIN_S + 20.0)
            assert errors[0] == pytest.approx(offset, abs=1e-6)
            settled = settle_time(times, errors, 1.0)
            assert settled is not None and settled <= CONVERGE_WITHIN_S, (heading, offset, settled)
            worst = max(worst, settled)
    assert worst > 5.0  # the set really contains hard cases


@pytest.mark.parametrize("clockwise", [True, False])
@pytest.mark.parametrize("start_radius_m", [20.0, 300.0])
def test_orbits_converge_to_the_radius_both_ways_from_inside_and_outside(clockwise, start_radius_m):
    orbit = Orbit(centre=PointNE(north_m=100.0, east_m=-50.0), radius_m=120.0, clockwise=clockwise)
    state = AircraftState(north_m=100.0 + start_radius_m, east_m=-50.0, alt_m=100.0, heading_rad=2.0,
                          airspeed_m_s=22.0)
    times, errors, final = fly(orbit, DEFAULT, state, seconds=120.0)
    settled = settle_time(times, errors, 1.0)
    assert settled is not None and settled < 60.0
    radius = math.hypot(final.north_m - 100.0, final.east_m + 50.0)
    assert radius == pytest.approx(120.0, abs=1.0)
    assert math.copysign(1.0, final.turn_rate_rad_s) == (1.0 if clockwise else -1.0)


@pytest.mark.parametrize("wind_from_deg", [90.0, 270.0, 45.0])
def test_a_10ms_crosswind_leaves_under_half_a_metre_of_steady_cross_track(wind_from_deg):
    line = Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=10000.0, east_m=0.0))
    state = AircraftState(north_m=0.0, east_m=60.0, alt_m=100.0, heading_rad=0.0, airspeed_m_s=22.0)
    wind = Wind.from_meteo(10.0, math.radians(wind_from_deg))
    times, errors, _ = fly(line, DEFAULT, state, seconds=120.0, wind=wind)
    steady = [abs(e) for t, e in zip(times, errors) if t >= 60.0]
    assert max(steady) < 0.5
    assert abs(errors[0]) == pytest.approx(60.0)


def test_inside_a_loiter_the_exit_tangent_is_where_the_course_leaves_the_circle_and_turns_its_way():
    from carrot_mav.core.orbit_entry import exit_tangent_course, inside_exit_course

    cw = Orbit(centre=PointNE(north_m=0.0, east_m=0.0), radius_m=150.0)
    ccw = Orbit(centre=PointNE(north_m=0.0, east_m=0.0), radius_m=150.0, clockwise=False)
    here, west = PointNE(north_m=0.0, east_m=60.0), math.radians(270.0)
    # flying west from the east side: the course leaves the circle at its west point
    assert exit_tangent_course(here, west, cw) == pytest.approx(0.0, abs=1e-9)  # north there, a right turn
    assert abs(exit_tangent_course(here, west, ccw)) == pytest.approx(math.pi)  # south, a left turn
    assert exit_tangent_course(PointNE(north_m=0.0, east_m=200.0), west, cw) is None  # outside
    # the law's course 150 degrees to the left (against the clockwise orbit) is replaced ...
    against = wrap_pi(west - math.radians(150.0))
    assert inside_exit_course(here, west, cw, against, 0.0, 15.0) == pytest.approx(0.0, abs=1e-9)
    # ... unless that left turn heads into a crosswind from the left (blowing toward the right, north)
    assert inside_exit_course(here, west, cw, against, 6.0, 15.0) == against
    # a course the orbit's way is kept
    assert inside_exit_course(here, west, cw, wrap_pi(west + 1.0), 0.0, 15.0) == wrap_pi(west + 1.0)
