"""The L1 baseline (carrot_mav/core/l1.py): ArduPilot's branches, one by one, and closed loops."""

import math

import pytest

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import NavState
from carrot_mav.core.l1 import L1Controller, L1Params
from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.core.shapes import Line, Orbit

P = L1Params(period_s=17.0, damping=0.75, xtrack_i_gain=0.02, wp_radius_m=90.0,  # ArduPlane's
             bank_limit_rad=math.radians(45.0))
NORTH = Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=2000.0, east_m=0.0))


def _nav(n, e, course_deg, speed=22.0, heading_deg=None):
    c = math.radians(course_deg)
    return NavState(position=PointNE(north_m=n, east_m=e), course_rad=c, ground_speed_m_s=speed,
                    heading_rad=c if heading_deg is None else math.radians(heading_deg), airspeed_m_s=speed)


def test_l1_distance_is_damping_times_period_times_speed_over_pi_and_turn_distance_is_capped():
    assert P.l1_distance_m(22.0) == pytest.approx(0.75 * 17.0 * 22.0 / math.pi)
    assert P.turn_distance_m(22.0, math.radians(120)) == pytest.approx(min(90.0, P.l1_distance_m(22.0)))
    assert P.turn_distance_m(30.0, None) == 90.0  # WP_RADIUS caps it
    assert P.turn_distance_m(22.0, math.radians(45)) == pytest.approx(P.l1_distance_m(22.0) / 2)


def test_on_the_track_flying_along_it_the_command_is_zero():
    g = L1Controller(P).follow_line(_nav(100.0, 0.0, 0.0), NORTH, 0.0)
    assert g.lateral_accel_m_s2 == pytest.approx(0.0, abs=1e-9) and g.xtrack_m == pytest.approx(0.0)


def test_far_off_track_the_capture_angle_is_clamped_at_45_degrees():
    g = L1Controller(P).follow_line(_nav(100.0, 400.0, 0.0), NORTH, 0.0)
    assert g.xtrack_m == pytest.approx(400.0)
    assert math.degrees(g.desired_course_rad) == pytest.approx(-45.0, abs=0.01)
    # eta = -45 deg: u = 4 zeta^2 V^2 sin(eta) / L1, to the left
    expected = 4 * 0.75 ** 2 * 22.0 ** 2 * math.sin(math.radians(-45.0)) / P.l1_distance_m(22.0)
    assert g.lateral_accel_m_s2 == pytest.approx(expected, rel=1e-3)


def test_far_behind_a_it_flies_straight_to_a():
    g = L1Controller(P).follow_line(_nav(-500.0, 100.0, 0.0), NORTH, 0.0)
    assert math.degrees(g.desired_course_rad) == pytest.approx(math.degrees(math.atan2(-100.0, 500.0)), abs=0.01)


def test_past_b_by_more_than_3_seconds_it_flies_straight_back_to_b():
    g = L1Controller(P).follow_line(_nav(2200.0, 50.0, 0.0), NORTH, 0.0)
    assert abs(math.degrees(g.desired_course_rad)) > 150.0


def test_indecision_prevention_keeps_the_previous_turn_when_the_target_is_behind():
    ctl = L1Controller(P)
    first = ctl.follow_line(_nav(2200.0, 1.0, 0.0), NORTH, 0.0)
    second = ctl.follow_line(_nav(2200.0, -1.0, 0.0), NORTH, 0.05)  # eta changes sign behind
    assert math.copysign(1.0, first.lateral_accel_m_s2) == math.copysign(1.0, second.lateral_accel_m_s2)


def test_the_cross_track_integrator_builds_up_near_the_track_and_is_clamped():
    ctl = L1Controller(P)
    for k in range(3000):  # 4 m right of the track: eta1 = -2.6 deg, inside the 5-degree band
        ctl.follow_line(_nav(100.0, 4.0, 0.0), NORTH, k * 0.05)
    assert ctl.xtrack_i == pytest.approx(-0.1)
    far = L1Controller(P)
    far.follow_line(_nav(100.0, 200.0, 0.0), NORTH, 0.0)
    far.follow_line(_nav(100.0, 200.0, 0.0), NORTH, 0.05)
    assert far.xtrack_i == 0.0  # outside 5 degrees of eta1 it does not integrate


def _fly(shape, state, seconds, wind=None):
    wind = wind or Wind()
    ctl, params, errors = L1Controller(P), ModelParams(), []
    for k in range(int(seconds / 0.05)):
        vn, ve = state.ground_velocity(wind)
        nav = NavState(position=PointNE(north_m=state.north_m, east_m=state.east_m), course_rad=math.atan2(ve, vn),
                       ground_speed_m_s=math.hypot(vn, ve), heading_rad=state.heading_rad,
                       airspeed_m_s=state.airspeed_m_s)
        law = ctl.follow_line if isinstance(shape, Line) else ctl.follow_orbit
        g = law(nav, shape, k * 0.05)
        errors.append(g.xtrack_m)
        state = step(state, Command(turn_rate_rad_s=g.yaw_rate_rad_s), params, wind, 0.05)
    return errors, state


@pytest.mark.parametrize("clockwise", [True, False])
def test_the_loiter_law_settles_on_the_circle_in_the_commanded_direction(clockwise):
    orbit = Orbit(centre=PointNE(north_m=0.0, east_m=0.0), radius_m=120.0, clockwise=clockwise)
    errors, final = _fly(orbit, AircraftState(north_m=-600.0, east_m=50.0, alt_m=100.0, heading_rad=0.3,
                                              airspeed_m_s=22.0), 150.0)
    assert max(abs(e) for e in errors[-400:]) < 2.0
    assert math.copysign(1.0, final.turn_rate_rad_s) == (1.0 if clockwise else -1.0)


def test_a_crosswind_line_is_held_by_the_integrator_and_course_steering():
    errors, _ = _fly(NORTH, AircraftState(north_m=0.0, east_m=80.0, alt_m=100.0, heading_rad=0.0,
                                          airspeed_m_s=22.0), 80.0, wind=Wind.from_meteo(10.0, math.radians(90.0)))
    assert max(abs(e) for e in errors[-200:]) < 0.5


def test_moving_backwards_the_law_uses_the_real_ground_velocity_not_the_nose():
    # ArduPilot falls back to a 0.1 m/s vector along the nose only below 0.1 m/s of ground
    # speed: blown backwards at 5 m/s (course 180 deg off the heading) it steers on the
    # real ground velocity, with L1 from 5 m/s, and commands a full turn (eta clamped at 90 deg)
    g = L1Controller(P).follow_line(_nav(100.0, 0.0, 180.0, speed=5.0, heading_deg=0.0), NORTH, 0.0)
    l1 = P.l1_distance_m(5.0)
    assert abs(g.lateral_accel_m_s2) == pytest.approx(4 * 0.75 ** 2 * 5.0 ** 2 / l1, rel=1e-6)
    assert math.hypot(g.vtp.north_m - 100.0, g.vtp.east_m) == pytest.approx(l1)


def test_below_a_tenth_of_a_metre_per_second_the_nose_direction_is_used():
    g = L1Controller(P).follow_line(_nav(100.0, 0.0, 180.0, speed=0.05, heading_deg=0.0), NORTH, 0.0)
    assert g.lateral_accel_m_s2 == pytest.approx(0.0, abs=1e-9)
    assert math.hypot(g.vtp.north_m - 100.0, g.vtp.east_m) == pytest.approx(P.l1_distance_m(0.1))
