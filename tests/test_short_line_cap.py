"""The U-turn at a lawnmower's pass end: two 90-degree corners joined by a line shorter than the turn's
diameter (carrot_mav.core.corner_turns.short_line_cap_m), flown on the model as the grid flies it."""

from __future__ import annotations

import math
from pathlib import Path

from carrot_mav.core.airframe_plan import AirframePlan
from carrot_mav.core.corner_turns import SHORT_LINE_PASS_D, short_line_cap_m
from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg import Leg
from carrot_mav.core.shapes import Line
from carrot_mav.lab.grid import Cell
from tests.grid_cells import fly_clean
from tests.test_adaptive import _adaptive

LAWNMOWER = Path(__file__).resolve().parent.parent / "missions" / "bench" / "lawnmower.yaml"


def test_a_lawnmower_at_23_m_s_and_bank_27_reaches_every_waypoint_within_l1s_path_error():
    """Grid cell 538 (seed 0): 900 m passes 130 m apart, turn radius about 105 m. With the cap at half
    the 130 m line the first corner of each U began late, the U swung about 60 m wide and skipped
    its second corner (waypoints 3, 5, 7, 9, 11), 1.06 x L1's path RMS."""
    cell = Cell(index=538, suite="bench", mission=str(LAWNMOWER), airspeed_m_s=22.59, bank_deg=26.86,
                tau_s=0.844, efficiency=0.960, wind_m_s=0.0, wind_from_deg=135.0, seed=538)
    record = fly_clean(cell)
    assert record["l1_missed"] == 0 and record["l1_completed"]
    assert record["law_path_rms_m"] <= 1.1 * record["l1_path_rms_m"]


def _line(start: tuple[float, float], end: tuple[float, float], index: int) -> Leg:
    seg = Line(start=PointNE(north_m=start[0], east_m=start[1]), end=PointNE(north_m=end[0], east_m=end[1]))
    return Leg(index=index, kind="line", item_seq=index + 1, alt_m=100.0, line=seg, acceptance_radius_m=10.0)


def test_the_raised_cap_stops_where_the_turn_still_passes_the_waypoint_and_only_before_a_short_line():
    plan = AirframePlan(_adaptive(), bank_limit_rad=math.radians(27.0), cruise_speed_m_s=23.0)
    radius = plan.turn_radius_m(23.0)
    assert 90.0 < radius < 110.0
    pass_end, short = _line((0.0, 0.0), (900.0, 0.0), 0), _line((900.0, 0.0), (900.0, 130.0), 1)
    cap = short_line_cap_m(pass_end, short, radius, 65.0)
    # a turn of radius R begun ``cap`` before the corner passes it at sqrt(cap^2 + R^2) - R
    assert 65.0 < cap <= 130.0
    assert math.hypot(cap, radius) - radius <= SHORT_LINE_PASS_D * 50.0 + 1e-9
    # a line as long as the turn's diameter is flown as a line: the cap stays
    long = _line((900.0, 0.0), (900.0, 2.0 * radius + 1.0), 1)
    assert short_line_cap_m(pass_end, long, radius, 65.0) == 65.0
    # a hairpin (150 degrees) is not anticipated farther: the turn begun early swings past
    hairpin = _line((900.0, 0.0), (900.0 - 130.0 * math.cos(math.radians(30.0)), 65.0), 1)
    assert short_line_cap_m(pass_end, hairpin, radius, 65.0) == 65.0
