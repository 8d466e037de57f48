"""The adaptive carrot law's roll lead on a loiter's entry (pilot.CarrotPilot, orbit_entry.ahead_on_arc):
until the circle is captured the orbit law is flown from where the aircraft will be one roll lag on, so
the S-turn onto the circle reverses its bank in time; flown on the model as the grid flies it."""

from __future__ import annotations

import math
from pathlib import Path

from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import NavState
from carrot_mav.core.orbit_entry import ahead_on_arc
from carrot_mav.lab.grid import Cell
from tests.grid_cells import fly_clean

# a waypoint, then two clockwise turns of 80 m (about the turn radius at 28 m/s and 50 degrees of bank)
# approached nearly at its centre, then a waypoint north of it
LOITER_AHEAD = """\
origin: {lat_deg: -27.274439, lon_deg: 151.290064, alt_m: 0.0}
items:
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 500.0, alt_m: 120.0}
  - {command: LOITER_TURNS, north_m: -60.0, east_m: 1200.0, alt_m: 120.0, turns: 2, radius_m: 80}
  - {command: NAV_WAYPOINT, north_m: 600.0, east_m: 1200.0, alt_m: 120.0}
"""


def test_a_loiter_entered_with_a_1_1_s_roll_lag_stays_within_l1s_loiter_error(tmp_path: Path):
    """The conditions of grid cell 598 (seed 0): 28.4 m/s, bank 50 degrees, roll lag 1.11 s. Without the
    lead the bank reversal of the S-turn came about 2.5 s late and the circle was overshot 50 m
    outward: 1.56 x L1's path RMS in the loiter."""
    mission = tmp_path / "loiter_ahead.yaml"
    mission.write_text(LOITER_AHEAD)
    cell = Cell(index=1, suite="test", mission=str(mission), airspeed_m_s=28.41, bank_deg=49.6, tau_s=1.11,
                efficiency=0.91, wind_m_s=1.22, wind_from_deg=180.0, seed=1)
    record = fly_clean(cell)
    assert record["l1_missed"] == 0
    assert record["law_path_rms_loiters_m"] <= 1.1 * record["l1_path_rms_loiters_m"], record


def _nav(course_deg: float, speed_m_s: float = 20.0) -> NavState:
    return NavState(position=PointNE(north_m=0.0, east_m=0.0), course_rad=math.radians(course_deg),
                    ground_speed_m_s=speed_m_s, heading_rad=math.radians(course_deg), airspeed_m_s=speed_m_s)


def test_ahead_on_arc_is_straight_without_a_turn_and_stays_on_the_turning_circle_with_one():
    straight = ahead_on_arc(_nav(90.0), 0.0, 2.0)
    assert math.isclose(straight.position.east_m, 40.0) and abs(straight.position.north_m) < 1e-9
    assert math.isclose(straight.course_rad, math.radians(90.0))
    # turning right at 0.2 rad/s at 20 m/s: a circle of 100 m whose centre lies 100 m to the right (east)
    ahead = ahead_on_arc(_nav(0.0), 0.2, 2.0)
    assert math.isclose(math.hypot(ahead.position.north_m, ahead.position.east_m - 100.0), 100.0)
    assert ahead.position.east_m > 0.0 and ahead.position.north_m > 0.0
    assert math.isclose(ahead.course_rad, 0.4) and math.isclose(ahead.heading_rad, 0.4)
    # mirror image to the left
    left = ahead_on_arc(_nav(0.0), -0.2, 2.0)
    assert math.isclose(left.position.east_m, -ahead.position.east_m)
    assert math.isclose(left.position.north_m, ahead.position.north_m)
