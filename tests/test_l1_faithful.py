"""The L1 baseline flown as ArduPlane flies mission items (issue 13): the approach to a
loiter, leaving it, the end of a mission."""

import math

import numpy as np
import pytest

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import NavState
from carrot_mav.core.l1 import L1Controller, L1Params
from carrot_mav.core.l1_pilot import LOITER_WAYPOINT_LAW_RADII, L1Pilot
from carrot_mav.core.legs import Leg
from carrot_mav.core.shapes import Line, Orbit

P = L1Params(period_s=17.0, damping=0.75, xtrack_i_gain=0.02, wp_radius_m=90.0, bank_limit_rad=math.radians(45.0))
CENTRE = PointNE(north_m=2000.0, east_m=0.0)
ORBIT = Orbit(centre=CENTRE, radius_m=100.0, clockwise=True)
# the line from the previous waypoint (the origin) to the circle, then the loiter: one item (seq 2)
ENTRY = Leg(index=0, kind="line", item_seq=2, alt_m=100.0,
            line=Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=1900.0, east_m=0.0)),
            reaches_item=False, acceptance_radius_m=1.0)
LOITER = Leg(index=1, kind="orbit", item_seq=2, alt_m=100.0, orbit=ORBIT, exit="turns", exit_value=1.0)


def _nav(n, e, course_deg, speed=22.0):
    c = math.radians(course_deg)
    return NavState(position=PointNE(north_m=n, east_m=e), course_rad=c, ground_speed_m_s=speed, heading_rad=c,
                    airspeed_m_s=speed)


def test_far_from_a_loiter_the_waypoint_law_flies_the_line_from_the_previous_waypoint():
    # 150 m right of the track, 1500 m (15 radii) from the centre, flying parallel to the track:
    # ArduPlane's update_waypoint(prev, centre) steers back to the track (at most 45 degrees)
    nav = _nav(500.0, 150.0, 0.0)
    g = L1Pilot(P).guide(nav, ENTRY, LOITER, 0.0)
    expected = L1Controller(P).follow_line(nav, Line(start=ENTRY.line.start, end=CENTRE), 0.0)
    assert g.lateral_accel_m_s2 == pytest.approx(expected.lateral_accel_m_s2)
    assert g.desired_course_rad == pytest.approx(expected.desired_course_rad)
    # the loiter law would head for the centre instead: a different command
    loiter = L1Controller(P).follow_orbit(nav, ORBIT, 0.0)
    assert abs(loiter.desired_course_rad - g.desired_course_rad) > math.radians(30.0)


def test_within_three_radii_the_loiter_law_takes_over():
    inside = _nav(CENTRE.north_m - (LOITER_WAYPOINT_LAW_RADII * 100.0 - 1.0), 20.0, 0.0)
    g = L1Pilot(P).guide(inside, ENTRY, LOITER, 0.0)
    assert g.lateral_accel_m_s2 == pytest.approx(L1Controller(P).follow_orbit(inside, ORBIT, 0.0).lateral_accel_m_s2)


def _l1_flight(rows):
    from carrot_mav.lab.compare import law_config
    from carrot_mav.lab.simulate import simulate
    from tests.mission_builders import mission

    m = mission(*rows)
    return simulate(m, law_config(m, "l1"))


def test_a_loiter_is_left_only_once_the_course_points_at_the_next_waypoint():
    # one clockwise turn entered from the south (course west there) with the next waypoint far
    # to the east: after the turn the course is ~180 degrees off; ArduPlane flies on round
    from carrot_mav.core.mission import Cmd

    result = _l1_flight([(Cmd.NAV_WAYPOINT, 0.0, 0.0), (Cmd.NAV_LOITER_TURNS, 1000.0, 0.0, {"p1": 1.0, "p3": 100.0}),
                         (Cmd.NAV_WAYPOINT, 900.0, 3000.0)])
    trace, legs = result.trace, result.legs
    orbit = next(leg for leg in legs if leg.kind == "orbit" and leg.exit == "turns")
    after = np.flatnonzero(trace["leg"] > orbit.index)[0]
    bearing = math.atan2(3000.0 - trace["east_m"][after], 900.0 - trace["north_m"][after])
    error = abs(math.remainder(bearing - trace["course_rad"][after], 2.0 * math.pi))
    assert error <= math.radians(10.0) + 1e-6
    on_orbit = trace["time_s"][trace["leg"] == orbit.index]
    assert on_orbit[-1] - on_orbit[0] > 1.2 * 2.0 * math.pi * 100.0 / 22.0  # more than the one turn



def test_the_exit_tolerance_grows_by_10_degrees_per_full_circle_after_the_condition():
    from carrot_mav.core.l1_pilot import ArduPlaneLoiterExit

    rule = ArduPlaneLoiterExit()
    after = Leg(index=2, kind="line", item_seq=3, alt_m=100.0,
                line=Line(start=CENTRE, end=PointNE(north_m=2000.0, east_m=3000.0)))
    here = PointNE(north_m=1900.0, east_m=0.0)  # south point; bearing to the next waypoint ~88 deg
    bearing = math.atan2(3000.0, 100.0)
    off15 = bearing + math.radians(15.0)
    assert rule.loiter_done(LOITER, here, bearing + math.radians(9.0), 0.0, after)
    assert not rule.loiter_done(LOITER, here, off15, 0.0, after)
    assert not rule.loiter_done(LOITER, here, off15, 1.9 * math.pi, after)
    assert rule.loiter_done(LOITER, here, off15, 2.0 * math.pi, after)  # one circle: 20 degrees
    near = Leg(index=2, kind="line", item_seq=3, alt_m=100.0,
               line=Line(start=CENTRE, end=PointNE(north_m=2050.0, east_m=50.0)))
    assert rule.loiter_done(LOITER, here, off15 + 2.0, 0.0, near)  # next waypoint inside 1.05 r: at once
    assert rule.loiter_done(LOITER, here, off15 + 2.0, 0.0, None)  # no next waypoint: at once


def test_a_line_into_another_loiter_is_aimed_at_that_loiter_centre():
    from carrot_mav.core.l1_pilot import ArduPlaneLoiterExit

    next_centre = PointNE(north_m=2000.0, east_m=600.0)  # a loiter of radius 300 m next
    into = Leg(index=2, kind="line", item_seq=3, alt_m=100.0, reaches_item=False,
               line=Line(start=CENTRE, end=PointNE(north_m=2000.0, east_m=300.0)))
    here = PointNE(north_m=1900.0, east_m=0.0)
    to_centre = math.atan2(next_centre.east_m - here.east_m, next_centre.north_m - here.north_m)
    to_entry = math.atan2(300.0, 100.0)
    course = to_centre + math.radians(9.0)  # within 10 degrees of the centre, not of the entry point
    assert abs(course - to_entry) > math.radians(10.0)
    assert ArduPlaneLoiterExit(locate=lambda seq: next_centre).loiter_done(LOITER, here, course, 0.0, into)
    assert not ArduPlaneLoiterExit().loiter_done(LOITER, here, course, 0.0, into)
