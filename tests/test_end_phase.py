"""The end of a mission flown by the adaptive carrot law against the faithful L1, on the model as the grid
flies it: the RTL line home that reverses the last leg (carrot_mav.core.reversal_bulb)."""

from __future__ import annotations

import math
from pathlib import Path

from carrot_mav.core.geo import PointNE
from carrot_mav.core.reversal_bulb import BULB_CENTRE_R, bulb_done, bulb_orbit, reverses
from carrot_mav.core.shapes import Line
from carrot_mav.lab.grid import Cell
from tests.grid_cells import fly_clean

RECTANGLE = Path(__file__).resolve().parent.parent / "missions" / "bench" / "rectangle.yaml"


def test_the_rtl_line_that_reverses_the_last_leg_costs_no_more_than_l1s():
    """Grid cell 730 (seed 0): the rectangle's last leg runs 700 m north from home, the RTL line back
    down it; turn radius about 132 m. The plain reversal, begun 300 m early, swung a loop 2 R beside
    the line (end phase 1.34 x L1's path RMS, the flight 1.22 x); the bulb turn stays within about R."""
    cell = Cell(index=730, suite="bench", mission=str(RECTANGLE), airspeed_m_s=25.1815, bank_deg=27.506,
                tau_s=1.1287, efficiency=0.9387, wind_m_s=1.7058, wind_from_deg=180.0, seed=730)
    record = fly_clean(cell)
    assert record["l1_completed"]
    assert record["law_path_rms_end_m"] <= record["l1_path_rms_end_m"]
    assert record["law_path_rms_m"] <= 1.0 * record["l1_path_rms_m"]


def _line(start: tuple[float, float], end: tuple[float, float]) -> Line:
    return Line(start=PointNE(north_m=start[0], east_m=start[1]), end=PointNE(north_m=end[0], east_m=end[1]))


def test_the_bulb_is_centred_on_the_line_ahead_and_only_where_it_has_room():
    out, back = _line((0.0, 0.0), (700.0, 0.0)), _line((700.0, 0.0), (0.0, 0.0))
    assert reverses(out, back)
    assert not reverses(out, _line((700.0, 0.0), (700.0, 450.0)))
    assert not reverses(out, _line((710.0, 0.0), (0.0, 0.0)))  # not joined
    radius = 100.0
    # the reversal begins 400 m up the 700 m leg: the centre sqrt(3) R farther up, on the line
    orbit = bulb_orbit(PointNE(north_m=400.0, east_m=3.0), back, radius, 1.0)
    assert orbit is not None and orbit.clockwise and orbit.radius_m == radius
    assert math.isclose(orbit.centre.north_m, 400.0 + BULB_CENTRE_R * radius)
    assert abs(orbit.centre.east_m) < 1e-9
    # begun 100 m before the waypoint the bulb would reach far past it: no bulb
    assert bulb_orbit(PointNE(north_m=600.0, east_m=0.0), back, radius, -1.0) is None
    # a centre that would lie only 0.2 R before the waypoint: the flown circle, wider than R, would
    # run well past it: no bulb; 0.4 R before it: a bulb
    assert bulb_orbit(PointNE(north_m=700.0 - (BULB_CENTRE_R + 0.2) * radius, east_m=0.0), back, radius, 1.0) is None
    near = bulb_orbit(PointNE(north_m=700.0 - (BULB_CENTRE_R + 0.4) * radius, east_m=0.0), back, radius, 1.0)
    assert near is not None and math.isclose(near.centre.north_m, 700.0 - 0.4 * radius)
    # round it: past the centre, heading down the line
    assert not bulb_done(PointNE(north_m=400.0, east_m=0.0), 0.0, back, orbit)  # still heading away
    assert bulb_done(PointNE(north_m=500.0, east_m=-90.0), math.pi + 0.5, back, orbit)
    assert not bulb_done(PointNE(north_m=650.0, east_m=-90.0), math.pi, back, orbit)  # not past the centre
    assert bulb_done(PointNE(north_m=2000.0, east_m=0.0), 0.0, back, orbit)  # lost: given up
