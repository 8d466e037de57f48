"""A loiter to an altitude round a point (radius 1 m, far below the turn radius) flown on the model as the
grid flies it: the adaptive carrot law flies the line into it to the point and turns from there
(airframe_plan.AirframePlan.tiny, switching.CarrotSwitching), rather than an S-turn onto a circle of R."""

from __future__ import annotations

import math
from pathlib import Path

from carrot_mav.core.airframe_plan import AirframePlan
from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg import Leg
from carrot_mav.core.shapes import Orbit
from carrot_mav.lab.grid import Cell
from tests.grid_cells import fly_clean
from tests.test_adaptive import _adaptive

# PX4's mavsdk_tests fw_mission.plan in local metres: two waypoints, a LOITER_TO_ALT of radius 1 m at the
# altitude already flown (param2 = 1: a clockwise circle of 1 m), then the landing 96 degrees to the right
TINY_LOITER = """\
origin: {lat_deg: 47.3977525, lon_deg: 8.5456078, alt_m: 0.0}
items:
  - {command: NAV_WAYPOINT, north_m: -196.0, east_m: 162.0, alt_m: 30.0}
  - {command: NAV_WAYPOINT, north_m: -196.0, east_m: -260.0, alt_m: 30.0}
  - {command: LOITER_TO_ALT, north_m: -81.0, east_m: -306.0, alt_m: 30.0, heading_required: true, radius_m: 1}
  - {command: NAV_LAND, north_m: -1.0, east_m: -21.0, alt_m: 0.0}
"""


def test_a_1_m_loiter_to_altitude_in_11_m_s_of_wind_is_flown_from_its_point_within_l1s_path_error(tmp_path: Path):
    """Grid cell 501 (seed 0): 15.4 m/s, bank 36 degrees, roll lag 1.02 s, wind 11.7 m/s from the SE.
    Widened to R (about 33 m), the loiter was entered with an S-turn from two radii out that swung
    80 m wide downwind and then went round most of the circle to its exit: 1.31 x L1's path RMS."""
    mission = tmp_path / "tiny_loiter.yaml"
    mission.write_text(TINY_LOITER)
    cell = Cell(index=501, suite="public", mission=str(mission), airspeed_m_s=15.416, bank_deg=35.617,
                tau_s=1.0206, efficiency=0.9954, wind_m_s=11.712, wind_from_deg=135.0, seed=501)
    record = fly_clean(cell)
    assert record["l1_missed"] == 0 and record["l1_completed"]
    assert record["law_path_rms_m"] <= 0.9 * record["l1_path_rms_m"], record
    loiters = record["law_path_rms_loiters_m"]
    assert loiters is None or loiters <= record["l1_path_rms_loiters_m"], record


def test_only_an_orbit_widened_from_below_a_quarter_of_its_flown_radius_is_tiny():
    plan = AirframePlan(_adaptive(), bank_limit_rad=math.radians(35.0), cruise_speed_m_s=15.0)
    radius = plan.turn_radius_m(15.0)
    centre = PointNE(north_m=0.0, east_m=0.0)

    def flown(planned_m: float) -> Leg:
        leg = Leg(index=1, kind="orbit", item_seq=4, alt_m=30.0, orbit=Orbit(centre=centre, radius_m=planned_m),
                  exit="alt", exit_value=30.0)
        return plan.feasible(leg)[0]

    widened = flown(1.0)
    assert plan.tiny(widened)
    assert widened.orbit is not None and widened.orbit.radius_m == plan.settings.orbit_margin * radius
    assert not plan.tiny(flown(0.5 * radius))  # widened, but half of it was planned
    assert not plan.tiny(flown(2.0 * radius))  # not widened at all
