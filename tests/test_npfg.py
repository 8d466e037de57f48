"""The NPFG-like law (carrot_mav.core.npfg): its geometry, its limits, and closed loops on the
point-mass model, where it must track as tightly as PX4's own mission mode was measured to
(steady legs under a metre)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import NavState
from carrot_mav.core.legs import Leg
from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.core.npfg import NpfgParams, NpfgSwitching, follow_leg, guide, line_path
from carrot_mav.core.shapes import Line, Orbit

PARAMS = NpfgParams()
NORTH = Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=2000.0, east_m=0.0))


def nav(north, east, course_deg, speed=15.0, heading_deg=None, airspeed=None):
    heading = math.radians(course_deg if heading_deg is None else heading_deg)
    return NavState(position=PointNE(north_m=north, east_m=east), course_rad=math.radians(course_deg),
                    ground_speed_m_s=speed, heading_rad=heading, airspeed_m_s=airspeed or speed)


def test_given_on_the_line_flying_along_it_then_no_turn_and_the_desired_course_is_the_track():
    g = guide(nav(100.0, 0.0, 0.0), line_path(PointNE(north_m=100.0, east_m=0.0), NORTH), PARAMS)
    assert g.lateral_accel_m_s2 == pytest.approx(0.0, abs=1e-9)
    assert g.desired_course_rad == pytest.approx(0.0, abs=1e-9)
    assert g.xtrack_m == 0.0


def test_given_far_right_of_the_track_then_it_heads_straight_back_at_the_bank_limit():
    g = guide(nav(100.0, 500.0, 0.0), line_path(PointNE(north_m=100.0, east_m=500.0), NORTH), PARAMS)
    assert g.xtrack_m == pytest.approx(500.0)
    assert math.degrees(g.desired_course_rad) == pytest.approx(-90.0)
    assert g.lateral_accel_m_s2 < 0.0  # left, toward the track
    assert abs(g.lateral_accel_m_s2) == pytest.approx(9.80665 * math.tan(PARAMS.bank_limit_rad))


@given(east=st.floats(-300.0, 300.0), course=st.floats(-170.0, 170.0))
def test_mirror_symmetry_about_the_track(east, course):
    here, there = PointNE(north_m=50.0, east_m=east), PointNE(north_m=50.0, east_m=-east)
    a = guide(nav(50.0, east, course), line_path(here, NORTH), PARAMS)
    b = guide(nav(50.0, -east, -course), line_path(there, NORTH), PARAMS)
    assert a.lateral_accel_m_s2 == pytest.approx(-b.lateral_accel_m_s2, abs=1e-6)
    assert a.xtrack_m == pytest.approx(-b.xtrack_m, abs=1e-9)


def _fly(leg: Leg, state: AircraftState, wind: Wind, seconds: float) -> list[tuple[float, float]]:
    params = ModelParams(bank_limit_rad=PARAMS.bank_limit_rad)
    out = []
    for _ in range(round(seconds / 0.05)):
        vn, ve = state.ground_velocity(wind)
        n = NavState(position=PointNE(north_m=state.north_m, east_m=state.east_m),
                     course_rad=math.atan2(ve, vn), ground_speed_m_s=math.hypot(vn, ve),
                     heading_rad=state.heading_rad, airspeed_m_s=state.airspeed_m_s)
        g = follow_leg(n, leg, PARAMS)
        state = step(state, Command(turn_rate_rad_s=g.yaw_rate_rad_s), params, wind, 0.05)
        out.append((state.north_m, state.east_m, g.xtrack_m))
    return out


@pytest.mark.parametrize("wind", [Wind(), Wind.from_meteo(6.0, math.radians(90.0))])
def test_closed_loop_a_line_is_captured_from_100_m_and_held_within_a_metre(wind):
    leg = Leg(index=0, kind="line", item_seq=1, alt_m=100.0, line=Line(
        start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=5000.0, east_m=0.0)))
    start = AircraftState(north_m=0.0, east_m=100.0, alt_m=100.0, heading_rad=math.radians(30.0), airspeed_m_s=15.0)
    trace = _fly(leg, start, wind, 120.0)
    settled = [abs(e) for _, _, e in trace[-800:]]
    assert max(settled) < 1.0


def test_closed_loop_an_orbit_is_held_within_a_metre_of_its_radius():
    orbit = Orbit(centre=PointNE(north_m=0.0, east_m=0.0), radius_m=80.0, clockwise=False)
    leg = Leg(index=0, kind="orbit", item_seq=1, alt_m=100.0, orbit=orbit, exit="never")
    start = AircraftState(north_m=200.0, east_m=0.0, alt_m=100.0, heading_rad=0.0, airspeed_m_s=15.0)
    trace = _fly(leg, start, Wind(), 150.0)
    assert max(abs(math.hypot(n, e) - 80.0) for n, e, _ in trace[-600:]) < 1.0


def test_switching_a_waypoint_is_reached_at_the_switch_distance_or_past_its_perpendicular():
    leg = Leg(index=0, kind="line", item_seq=1, alt_m=100.0, line=NORTH, acceptance_radius_m=10.0)
    switch = 0.32 * 15.0 * PARAMS.time_constant_s  # 33.6 m at 15 m/s
    rule = NpfgSwitching(PARAMS)
    assert rule.line_done(leg, PointNE(north_m=2000.0 - switch + 0.5, east_m=0.0), 15.0, lambda: None, None)
    assert not rule.line_done(leg, PointNE(north_m=2000.0 - switch - 0.5, east_m=0.0), 15.0, lambda: None, None)
    assert rule.line_done(leg, PointNE(north_m=2001.0, east_m=300.0), 15.0, lambda: None, None)
