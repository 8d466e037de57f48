"""At a crawl (ground speed below ``min_ground_speed_m_s``) the law steers the heading, since the
course is not to be trusted there; with ``slow_wind_heading`` (the adaptive law's) it steers the
heading that the wind triangle says flies the desired course. Without it a crosswind at a crawl
leaves a standing cross-track offset: the slow square (12 m/s) in 11.2 m/s from the north-east
flew its upwind legs about 19 m beside the line (6 x L1's path RMS). At a crawl it also looks only
``CRAWL_LOOKAHEAD_M`` ahead with an intercept of up to 90 degrees (crabbing across the wind) and turns
round an orbit with the feed-forward of the wind triangle's ground velocity; and it does not fly on
out of a loiter circle (``orbit_entry``'s inside exit) when the wind leaves a crawl into it: the
slow square's home loiter in 11.2 m/s from the north-west was a dash downwind, 52 m off the circle."""

import math
from dataclasses import replace
from pathlib import Path

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import CRAWL_LOOKAHEAD_M, NavState, follow_line
from carrot_mav.core.model import Wind
from carrot_mav.core.shapes import Line
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import run_law

SLOW_SQUARE = Path(__file__).parents[1] / "missions" / "bench" / "slow_square.yaml"
NORTH = Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=1000.0, east_m=0.0))
WIND_FROM_EAST = (0.0, -8.0)  # (north, east) [m/s]: blowing west


def _crawl(heading_rad: float) -> NavState:
    return NavState(position=PointNE(north_m=100.0, east_m=0.0), course_rad=0.0, ground_speed_m_s=1.0,
                    heading_rad=heading_rad, airspeed_m_s=12.0, wind_m_s=WIND_FROM_EAST)


def test_at_a_crawl_on_the_line_the_law_turns_to_the_heading_the_wind_triangle_needs():
    gains = load_config().gains
    assert gains.min_ground_speed_m_s > 1.0 and not gains.slow_wind_heading  # the fixed plan: off
    on = replace(gains, slow_wind_heading=True)
    # on the line, nose north: without the option nothing to correct, with it a turn to the right
    assert abs(follow_line(_crawl(0.0), NORTH, gains).yaw_rate_rad_s) < 1e-9
    assert follow_line(_crawl(0.0), NORTH, on).yaw_rate_rad_s > 0.05
    # the heading whose air velocity cancels the 8 m/s from the east: asin(8 / 12) right of north
    crab = math.asin(8.0 / 12.0)
    assert abs(follow_line(_crawl(crab), NORTH, on).yaw_rate_rad_s) < 1e-9
    # fast enough to steer the course: the option changes nothing
    fast = replace(_crawl(0.3), ground_speed_m_s=gains.min_ground_speed_m_s + 1.0)
    assert follow_line(fast, NORTH, on) == follow_line(fast, NORTH, gains)
    # no wind estimate: the plain heading
    blind = replace(_crawl(0.0), wind_m_s=None)
    assert follow_line(blind, NORTH, on) == follow_line(blind, NORTH, gains)


def test_the_slow_square_in_a_crosswind_at_a_crawl_is_flown_on_its_lines():
    mission = load_mission(SLOW_SQUARE)
    wind = Wind.from_meteo(11.2, math.radians(45.0))  # 0.93 of the airspeed: below the strong-wind hold
    l1, _ = run_law(mission, "l1", wind)
    carrot, _ = run_law(mission, "carrot", wind)
    without, _ = run_law(mission, "carrot", wind, extra={"adaptive": {"slow_wind_heading": False}})
    assert carrot["completed"] and carrot["waypoints_missed"] == [] and carrot["wind_hold_s"] == 0.0
    assert carrot["path_rms_m"] < 1.2 * l1["path_rms_m"], (carrot["path_rms_m"], l1["path_rms_m"])
    assert without["path_rms_m"] > 3.0 * carrot["path_rms_m"], (without["path_rms_m"], carrot["path_rms_m"])


def test_at_a_crawl_beside_the_line_the_carrot_is_close_ahead_and_the_intercept_wide():
    gains = replace(load_config().gains, slow_wind_heading=True)
    beside = replace(_crawl(0.0), position=PointNE(north_m=100.0, east_m=-30.0), wind_m_s=(-11.0, 0.0))
    g = follow_line(beside, NORTH, gains)
    ahead = g.vtp.north_m - beside.position.north_m
    assert ahead == max(CRAWL_LOOKAHEAD_M, gains.lookahead_time_s * beside.ground_speed_m_s)
    assert abs(g.desired_course_rad) > gains.intercept_limit_rad  # wider than the 60-degree cap
    fast = replace(beside, ground_speed_m_s=gains.min_ground_speed_m_s + 1.0)
    assert follow_line(fast, NORTH, gains).vtp.north_m - 100.0 == max(gains.lookahead_m,
                                                                      gains.lookahead_time_s * fast.ground_speed_m_s)


def test_the_slow_square_at_a_crawl_from_eight_directions_stays_within_l1s_path_error():
    mission = load_mission(SLOW_SQUARE)
    for direction in range(0, 360, 45):
        wind = Wind.from_meteo(11.2, math.radians(direction))
        l1, _ = run_law(mission, "l1", wind)
        carrot, _ = run_law(mission, "carrot", wind)
        assert carrot["completed"] and carrot["waypoints_missed"] == [], direction
        assert carrot["path_rms_m"] < l1["path_rms_m"], (direction, carrot["path_rms_m"], l1["path_rms_m"])
        end = carrot["phases"]["end"]
        assert end["path_max_m"] < 35.0, (direction, end)  # no dash downwind out of home's loiter (was 61 m)
