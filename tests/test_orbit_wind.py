"""Orbits in wind (issue 13, orbitwind): where the bank limit cannot hold a circle's downwind side,
the adaptive carrot law steers for a circle tightened where the tangent runs with the wind
(carrot_mav.core.airframe_plan.wind_bias_m), so the blown-out arc straddles the loiter circle."""

import math
from pathlib import Path

from carrot_mav.core.airframe_plan import WIND_BIAS_MAX_SHARE, wind_bias_m
from carrot_mav.core.geo import PointNE
from carrot_mav.core.shapes import Orbit
from carrot_mav.lab import grid

MISSIONS = Path(__file__).resolve().parent.parent / "missions"

ORBIT = Orbit(centre=PointNE(north_m=0.0, east_m=0.0), radius_m=80.0, clockwise=True)
"""An 80 m clockwise loiter; at its west point the tangent runs north, at its east point south."""
WEST = PointNE(north_m=0.0, east_m=-80.0)
EAST = PointNE(north_m=0.0, east_m=80.0)
BLOWING_NORTH = (10.0, 0.0)  # a 10 m/s wind from the south [m/s, north/east]
ACCEL = 9.80665 * math.tan(math.radians(39.0)) * 0.72  # the 579 airframe at its bank limit [m/s^2]


def test_the_circle_is_tightened_only_where_its_tangent_runs_with_the_wind():
    downwind = wind_bias_m(ORBIT, WEST, 20.0, BLOWING_NORTH, ACCEL)
    # (20 + 10)^2 / 5.72 = 157 m needed downwind on an 80 m circle: tightened, by at most half the radius
    assert downwind == WIND_BIAS_MAX_SHARE * ORBIT.radius_m
    assert wind_bias_m(ORBIT, EAST, 20.0, BLOWING_NORTH, ACCEL) == 0.0  # tangent into the wind
    across = PointNE(north_m=80.0, east_m=0.0)  # tangent east, across the wind
    assert wind_bias_m(ORBIT, across, 20.0, BLOWING_NORTH, ACCEL) < 1e-9
    assert wind_bias_m(ORBIT, WEST, 20.0, None, ACCEL) == 0.0  # no wind estimate
    assert wind_bias_m(ORBIT, WEST, 20.0, (0.05, 0.0), ACCEL) == 0.0  # calm: the circle is flyable
    assert wind_bias_m(ORBIT, WEST, 20.0, (15.0, 0.0), ACCEL) == 0.0  # a crawl upwind: no bias
    wide = Orbit(centre=ORBIT.centre, radius_m=400.0, clockwise=True)  # 157 m < 400 m: held downwind too
    assert wind_bias_m(wide, PointNE(north_m=0.0, east_m=-400.0), 20.0, BLOWING_NORTH, ACCEL) == 0.0
    # between: the share of the wind along the tangent times the excess
    gentle = wind_bias_m(ORBIT, WEST, 20.0, (3.0, 0.0), ACCEL)
    assert gentle > 0.0 and math.isclose(gentle, 23.0 ** 2 / ACCEL - 80.0, rel_tol=1e-9)
    half = PointNE(north_m=80.0 * math.cos(math.radians(-45.0)), east_m=80.0 * math.sin(math.radians(-45.0)))
    assert math.isclose(wind_bias_m(ORBIT, half, 20.0, (3.0, 0.0), ACCEL), gentle * math.cos(math.radians(45.0)),
                        rel_tol=1e-9)


def _corner_150(index, airspeed_m_s, bank_deg, tau_s, efficiency, wind_m_s):
    cell = grid.Cell(index=index, suite="bench", mission=str(MISSIONS / "bench" / "corner_150.yaml"),
                     airspeed_m_s=airspeed_m_s, bank_deg=bank_deg, tau_s=tau_s, efficiency=efficiency,
                     wind_m_s=wind_m_s, wind_from_deg=90.0, seed=index)
    record = grid.fly_cell(cell)
    assert record["law_completed"] and record["law_missed"] == 0 and not record["law_diverged"]
    return record


def test_the_home_loiter_tighter_than_the_turn_in_wind_is_flown_closer():
    """Grid cells 319 and 758 (corner_150 at 30.7 m/s, bank 29 degrees, 6.8 m/s from the east; and at
    25.5 m/s, bank 30 degrees, 9.2 m/s from the east): the 80 m home loiter is widened to R (149 and 185 m),
    and downwind the bank holds only about 1.5 R. Steered for the plain widened circle the track drifted to
    1.7-2.2 R: flights 1.21 and 1.31 x L1's path RMS, the end 1.69 and 1.42 x (main before the wind bias);
    steered for the circle tightened downwind, 1.03 and 1.21, the end 1.44 and 1.31."""
    fast = _corner_150(319, 30.655, 29.124, 0.599, 0.930, 6.830)
    assert fast["ratio"] < 1.1 and fast["ratio_end"] < 1.55, (fast["ratio"], fast["ratio_end"])
    slow = _corner_150(758, 25.540, 29.982, 0.735, 0.772, 9.241)
    assert slow["ratio"] < 1.26 and slow["ratio_end"] < 1.37, (slow["ratio"], slow["ratio_end"])


def test_the_home_loiter_in_wind_is_flown_at_least_as_close_as_l1():
    """Grid cell 579 (holdout rtl at 19.8 m/s, bank 39 degrees, tau 1.03 s, efficiency 0.72, 10.7 m/s
    from the south): the 80 m home loiter needs 157 m of turn downwind. Steered for the plain circle
    the aircraft was blown out past it (end phase 13.0 m RMS, 1.33 x L1's 9.8 m; the roll lead on a
    loiter's entry, orbit_entry.ahead_on_arc, brought it to 0.42 x); with the tightened circle downwind
    too, the end phase stays closer than L1's (0.48 x), with every waypoint reached."""
    cell = grid.Cell(index=579, suite="holdout", mission=str(MISSIONS / "holdout" / "rtl.yaml"),
                     airspeed_m_s=19.802, bank_deg=39.274, tau_s=1.033, efficiency=0.717, wind_m_s=10.722,
                     wind_from_deg=180.0, seed=579)
    record = grid.fly_cell(cell)
    assert record["law_completed"] and record["law_missed"] == 0 and not record["law_diverged"]
    assert record["ratio_end"] < 1.0, (record["law_path_rms_end_m"], record["l1_path_rms_end_m"])
    assert record["ratio"] < 1.0
