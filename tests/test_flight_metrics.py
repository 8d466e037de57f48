"""Flat-memory flight metrics (carrot_mav.core.flight_metrics) give the figures the
whole-trace metrics give, and a DO_JUMP-forever mission's outline stays bounded."""

from __future__ import annotations

import numpy as np
import pytest

from carrot_mav.core.flight_metrics import RunningTracking, bounded, plan_outline
from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.metrics import distance_to_path, tracking_summary
from carrot_mav.core.shapes import Line, Orbit
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import loads_mission

ORIGIN = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
FOREVER = """origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: 300.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 300.0, east_m: 300.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 300.0, alt_m: 100.0}
  - {command: DO_JUMP, target: 1, repeat: -1}
"""


def test_given_any_trace_then_the_running_figures_equal_the_whole_trace_figures():
    rng = np.random.default_rng(3)
    shapes = [Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=500.0, east_m=0.0)),
              Orbit(centre=PointNE(north_m=600.0, east_m=100.0), radius_m=80.0, clockwise=True)]
    xtrack = np.concatenate([np.linspace(40.0, 6.0, 30), rng.normal(0.0, 3.0, 500)])
    north, east = rng.uniform(-100, 700, xtrack.size), rng.uniform(-100, 200, xtrack.size)
    running = RunningTracking(shapes)
    for x, n, e in zip(xtrack, north, east):
        running.add(float(x), float(n), float(e))
    whole = tracking_summary(xtrack, distance_to_path(north, east, shapes))
    assert running.capture_step == whole.pop("capture_step")
    assert running.summary() == pytest.approx(whole)


def test_given_no_capture_then_only_the_final_error_is_known():
    running = RunningTracking([])
    running.add(50.0, 0.0, 0.0)
    assert running.summary() == {"final_xtrack_m": 50.0, "xtrack_rms_m": None, "xtrack_max_m": None,
                                 "path_rms_m": None, "path_max_m": None}


def test_given_a_jump_repeating_forever_then_the_outline_is_bounded_and_holds_one_lap_of_shapes():
    mission = loads_mission(FOREVER, "forever.yaml")
    settings = load_config(None, {"sequencer": {"max_jump_repeats": None}}).sequencer_settings
    outline = plan_outline(mission, ORIGIN, settings, PointNE(north_m=0.0, east_m=0.0), 100.0, max_legs=300)
    assert outline.bounded and outline.legs_total == 300 and len(outline.shapes) == 4


def test_a_long_list_is_cut_to_its_first_entries_and_its_length():
    assert bounded(list(range(85801)), 500) == (list(range(500)), 85801)
