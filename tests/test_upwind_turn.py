"""The end orbit in a wind too strong for its downwind arc (carrot_mav.core.upwind_turn): the adaptive
carrot law turns into the wind before it is carried past the circle; on the model as the grid flies it,
the home loiter of ArduPilot's gripper test mission."""

from __future__ import annotations

import math
from pathlib import Path

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance_values import Guidance, NavState
from carrot_mav.core.shapes import Orbit
from carrot_mav.core.upwind_turn import UpwindTurn
from carrot_mav.lab.grid import Cell
from tests.grid_cells import fly_clean

# ArduPilot's gripper test mission (Tools/autotest/ArduPlane_Tests/RangeFinder/plane-gripper-mission.txt):
# its last line runs north into home, and the end is the loiter round home.
GRIPPER = """\
QGC WPL 110
0\t0\t0\t16\t0\t0\t0\t0\t-35.362045\t149.165878\t584.280029\t1
1\t0\t3\t22\t0\t0\t0\t0\t-35.362125\t149.165039\t10\t1
2\t0\t3\t16\t0\t0\t0\t0\t-35.364845\t149.163452\t10\t1
3\t0\t0\t211\t0\t1\t0\t0\t0\t0\t0\t1
4\t0\t0\t211\t0\t0\t0\t0\t0\t0\t0\t1
5\t0\t3\t16\t0\t0\t0\t0\t-35.365002\t149.165665\t10\t1
6\t0\t3\t189\t0\t0\t0\t0\t-35.364429\t149.165558\t10\t1
7\t0\t3\t16\t0\t0\t0\t0\t-35.362869\t149.165161\t5\t1
8\t0\t3\t21\t0\t0\t0\t1\t0\t0\t0\t1
"""

ORBIT = Orbit(centre=PointNE(north_m=0.0, east_m=0.0), radius_m=80.0, clockwise=True)
AHEAD = Guidance(yaw_rate_rad_s=-0.1, lateral_accel_m_s2=-2.0, desired_course_rad=-0.5,
                 vtp=PointNE(north_m=0.0, east_m=0.0), xtrack_m=0.0, along_track_m=0.0)


def _nav(north_m: float, course_deg: float, wind_north_m_s: float) -> NavState:
    return NavState(position=PointNE(north_m=north_m, east_m=0.0), course_rad=math.radians(course_deg),
                    ground_speed_m_s=29.0, heading_rad=math.radians(course_deg), airspeed_m_s=16.0,
                    wind_m_s=(wind_north_m_s, 0.0))


def test_the_turn_is_the_orbits_way_downwind_near_the_circle_in_strong_wind_only():
    # 13 m/s from the south on a 16 m/s airframe (a = 5.5 m/s^2: half a turn drifts 119 m)
    turned = UpwindTurn().apply(_nav(-120.0, 10.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5)
    assert turned.lateral_accel_m_s2 == 7.75 and turned.yaw_rate_rad_s > 0.0  # clockwise: right
    assert UpwindTurn().apply(_nav(-120.0, 10.0, 9.0), ORBIT, 3, AHEAD, 7.75, 5.5) == AHEAD  # wind 0.56 V
    assert UpwindTurn().apply(_nav(-120.0, 170.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5) == AHEAD  # upwind
    assert UpwindTurn().apply(_nav(-250.0, 10.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5) == AHEAD  # far upwind
    assert UpwindTurn().apply(_nav(-120.0, 45.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5) == AHEAD  # 45 degrees off
    assert UpwindTurn().apply(_nav(40.0, 10.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5) == AHEAD  # past the centre
    # begun, it is held until the course is more than 120 degrees from downwind, once per leg
    turn = UpwindTurn()
    turn.apply(_nav(-120.0, 10.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5)
    assert turn.apply(_nav(-60.0, 100.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5).lateral_accel_m_s2 == 7.75
    assert turn.apply(_nav(-40.0, 130.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5) == AHEAD
    assert turn.apply(_nav(-40.0, 10.0, 13.0), ORBIT, 3, AHEAD, 7.75, 5.5) == AHEAD


def test_the_home_loiter_in_a_wind_of_0_8_x_the_airspeed_is_joined_on_its_upwind_side(tmp_path: Path):
    """Grid cell 668 (seed 0): 15.9 m/s, bank limit 38 degrees, turn efficiency 0.71, 13.1 m/s from the
    south. The line home runs north, downwind; the law crossed the home circle downwind and was carried
    140 m past its centre before it had turned round, then crawled back at 2.8 m/s (the end phase 51 m
    path RMS against L1's 12 m, 4.3 x; the flight 1.72 x). Turned into the wind near the circle: 1.05 x."""
    mission = tmp_path / "gripper.txt"
    mission.write_text(GRIPPER)
    cell = Cell(index=668, suite="public", mission=str(mission), airspeed_m_s=15.909198, bank_deg=38.302314,
                tau_s=0.329069, efficiency=0.714848, wind_m_s=13.148066, wind_from_deg=180.0, seed=668)
    record = fly_clean(cell)
    assert record["law_path_rms_end_m"] <= 3.0 * record["l1_path_rms_end_m"]
    assert record["law_path_rms_m"] <= 1.2 * record["l1_path_rms_m"]
