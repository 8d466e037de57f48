"""The offline lab ends every mission as ArduPlane's AUTO does (RTL home and its loiter),
configurably, and compare reports the phases (legs, loiters, the end) as well as the whole."""

import math
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import NavState
from carrot_mav.core.l1 import L1Controller, L1Params
from carrot_mav.core.l1_pilot import L1Pilot
from carrot_mav.core.model import Wind
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import law_config, run_law
from carrot_mav.lab.phases import PHASES
from carrot_mav.lab.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
CORNER = ROOT / "missions/bench/corner_090.yaml"


def test_by_default_a_simulated_mission_ends_with_rtl_home_and_its_loiter():
    mission = load_mission(CORNER)
    result = simulate(mission, law_config(mission, "carrot"))
    *_, home_line, home_orbit = result.legs
    assert home_line.end and home_line.line is not None and home_orbit.end and home_orbit.endless
    assert home_line.line.end == PointNE(north_m=0.0, east_m=0.0) == home_orbit.orbit.centre
    assert home_line.item_seq == home_orbit.item_seq == len(mission.items)
    assert result.summary["completed"] and result.summary["waypoints_reached"] == [1, 2]
    assert int(result.trace["leg"][-1]) == home_orbit.index


def test_the_old_end_an_orbit_round_the_last_point_is_still_there_by_config():
    mission = load_mission(CORNER)
    result = simulate(mission, law_config(mission, "carrot", extra={"simulation": {"end_of_mission": "orbit"}}))
    last = result.legs[-1]
    assert not last.end and last.endless and last.orbit.centre == result.legs[-2].line.end


def test_compare_rows_report_each_phase_and_keep_the_whole():
    mission = load_mission(ROOT / "missions/holdout/loiter_ccw.yaml")
    row, result = run_law(mission, "l1", Wind.from_meteo(8.0, math.radians(90.0)))
    assert {"path_rms_m", "path_max_m", "corner_ratio_max", "effort"} <= set(row)
    assert set(row["phases"]) == set(PHASES)
    for phase in PHASES:
        assert row[f"path_rms_{phase}_m"] == row["phases"][phase]["path_rms_m"] is not None
    total_time = sum(p["time_s"] for p in row["phases"].values())
    assert total_time == pytest.approx(len(result.trace["time_s"]) * 0.05)
    assert sum(p["sq_share"] for p in row["phases"].values()) == pytest.approx(1.0)
    # the whole is the phases together
    whole = math.sqrt(sum(p["path_rms_m"] ** 2 * p["time_s"] for p in row["phases"].values()) / total_time)
    assert whole == pytest.approx(row["path_rms_m"], rel=1e-6)


def test_l1_flies_the_end_of_mission_home_with_the_loiter_law_all_the_way():
    # ArduPlane's RTL mode calls update_loiter without the AUTO-only waypoint-law approach
    params = L1Params(period_s=17.0, damping=0.75, xtrack_i_gain=0.02, wp_radius_m=90.0,
                      bank_limit_rad=math.radians(45.0))
    mission = load_mission(CORNER)
    result = simulate(mission, law_config(mission, "l1"))
    *_, home_line, home_orbit = result.legs
    c = math.radians(0.0)
    nav = NavState(position=PointNE(north_m=1500.0, east_m=300.0), course_rad=c, ground_speed_m_s=22.0,
                   heading_rad=c, airspeed_m_s=22.0)
    g = L1Pilot(params).guide(nav, home_line, home_orbit, 0.0)
    loiter = L1Controller(params).follow_orbit(nav, home_orbit.orbit, 0.0)
    assert g.lateral_accel_m_s2 == pytest.approx(loiter.lateral_accel_m_s2)


def test_a_mission_that_ends_at_home_leads_its_last_line_straight_into_the_home_loiter():
    """No zero-length RTL line at home: with one, the last line ended at the waypoint's acceptance
    radius and the loiter began near its centre (slow_square in a 9 m/s wind: the aircraft turned
    back into the wind there and crawled out to the circle at 3 m/s)."""
    mission = load_mission(ROOT / "missions/bench/slow_square.yaml")
    result = simulate(mission, law_config(mission, "carrot"), Wind.from_meteo(8.9, math.radians(180.0)))
    *_, last_line, home_orbit = result.legs
    assert last_line.line is not None and last_line.reaches_item and not last_line.end
    assert home_orbit.end and home_orbit.endless and home_orbit.orbit.centre == PointNE(north_m=0.0, east_m=0.0)
    assert result.summary["completed"] and result.summary["waypoints_reached"] == [2, 3, 4, 5]
    trace = result.trace
    orbit = trace["leg"] == home_orbit.index
    dist = np.hypot(trace["north_m"][orbit], trace["east_m"][orbit])
    assert dist[0] > home_orbit.orbit.radius_m  # entered from outside the circle, not at its centre
    assert float(np.sqrt(np.mean((dist - home_orbit.orbit.radius_m) ** 2))) < 15.0
