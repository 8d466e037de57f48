"""The first corner before the airframe is learnt (issue 13, legs2): in a wind near the airspeed the
adaptive carrot law plans a corner's roll lead hedging what is still the starting guess of the roll
time constant (carrot_mav.core.airframe_plan.corner_caution)."""

import math
from pathlib import Path

from carrot_mav.core.airframe_plan import (
    UNLEARNT_ROLL_TAU_S,
    AdaptiveSettings,
    AirframePlan,
)
from carrot_mav.lab import grid

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
SETTINGS = AdaptiveSettings(enabled=True, roll_tau_s=0.5, turn_efficiency=1.0, efficiency_learn_s=5.0,
                            roll_window_s=30.0, lead_per_tau=1.0, lookahead_per_tau=3.6, capture_m=10.0,
                            orbit_margin=1.0, reversal_upwind=True, fly_back=False, slow_wind_heading=True)


def _plan() -> AirframePlan:
    return AirframePlan(SETTINGS, bank_limit_rad=math.radians(45.0), cruise_speed_m_s=12.0)


def test_the_hedge_grows_with_the_wind_and_ends_when_the_roll_is_learnt():
    plan = _plan()
    assert plan.corner_caution(None, 12.0) == 0.0
    assert plan.corner_caution((5.0, 0.0), 12.0) == 0.0  # 0.42 x the airspeed: the starting guess
    assert plan.corner_caution((0.0, -10.0), 12.0) == 1.0  # 0.83 x
    assert math.isclose(plan.corner_caution((7.8, 0.0), 12.0), 0.5)  # 0.65 x: half way
    assert plan.corner_lead_m(20.0, 0.0) == plan.lead_m(20.0)
    assert math.isclose(plan.corner_lead_m(20.0, 1.0), UNLEARNT_ROLL_TAU_S * 20.0)
    # a turn at 30 degrees of bank, 1 s in every 2, rolling 0.5 s behind its command: the roll fit moves
    est, roll, heading = plan.estimator, 0.0, 0.0
    for k in range(1200):
        time = 0.05 * k
        command = math.radians(30.0) if (k // 40) % 2 == 0 else math.radians(-30.0)
        plan.command_bank(command)
        roll += (command - roll) * (1.0 - math.exp(-0.05 / 0.5))
        heading += 0.0 if k == 0 else 0.05 * 9.80665 * math.tan(roll) / 12.0
        plan.observe(time, heading, roll, 12.0)
    assert est.roll_fitted
    assert math.isclose(plan.corner_lead_m(20.0, 1.0), plan.lead_m(20.0))


def test_the_first_corner_out_of_a_tailwind_is_turned_in_time():
    """Grid seed-2 cell 107: slow_square (12 m/s) in 10.7 m/s from the south, bank 46 degrees, tau 0.92 s,
    efficiency 0.70. The first corner, out of the tailwind, comes before any turn has been seen; planned
    with the starting 0.5 s and 1.0 it began late and swung 27.7 m past the line (legs 3.96 m RMS, 2.29 x
    L1's path RMS; L1 18.5 m). Its roll lead hedged in this wind: 20.9 m, legs 3.01 m RMS, 1.75 x."""
    cell = grid.Cell(index=107, suite="bench", mission=str(MISSIONS / "bench" / "slow_square.yaml"),
                     airspeed_m_s=14.444, bank_deg=46.126, tau_s=0.9216, efficiency=0.7013, wind_m_s=10.688,
                     wind_from_deg=180.0, seed=2000113)
    record = grid.fly_cell(cell)
    assert record["law_completed"] and record["law_missed"] == 0 and not record["law_diverged"]
    assert record["law_path_max_m"] < 24.0, record["law_path_max_m"]
    assert record["law_path_rms_legs_m"] < 3.4, record["law_path_rms_legs_m"]
    assert record["ratio"] < 2.0, record["ratio"]
