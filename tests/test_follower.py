"""The companion's per-step brain: the follower and the bank-angle turn-rate loop,
closed around the point-mass model in simulated time."""

import math

import pytest

from carrot_mav.core.follower import Follower, Sample, TurnRateLoop
from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance import follow_line
from carrot_mav.core.mission import Cmd
from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.files.config import law_choice, load_config
from tests.mission_builders import HOME, mission

DT = 0.05


def _fly_rate(efficiency: float, rate_cmd: float, seconds: float, *, gain: float = 0.5, with_roll: bool = False):
    loop = TurnRateLoop(gain_per_s=gain, trim_limit=0.6, bank_limit_rad=math.radians(45.0))
    params = ModelParams(turn_efficiency=efficiency, bank_tau_s=0.5)
    state = AircraftState(north_m=0.0, east_m=0.0, alt_m=100.0, heading_rad=0.0, airspeed_m_s=22.0)
    rates = []
    for k in range(int(seconds / DT)):
        t = k * DT
        if with_roll:
            loop.observe(t, state.heading_rad, roll_rad=state.bank_rad, airspeed_m_s=state.airspeed_m_s)
        else:
            loop.observe(t, state.heading_rad)
        bank = loop.bank_for(rate_cmd, state.airspeed_m_s)
        state = step(state, Command(bank_rad=bank), params, Wind(), DT)
        rates.append(state.turn_rate_rad_s)
    return loop, rates


def test_at_74_percent_turn_efficiency_the_trim_restores_the_commanded_rate():
    loop, rates = _fly_rate(0.74, 0.2, 40.0)
    assert loop.trim == pytest.approx(1.0 / 0.74 - 1.0, abs=0.03)
    assert sum(rates[-100:]) / 100 == pytest.approx(0.2, rel=0.02)
    # open loop the same bank would give only 74 %
    _, open_rates = _fly_rate(0.74, 0.2, 40.0, gain=0.0)
    assert sum(open_rates[-100:]) / 100 == pytest.approx(0.74 * 0.2, rel=0.02)


def test_with_the_measured_roll_the_trim_learns_the_efficiency_in_seconds_even_at_the_bank_limit():
    loop, rates = _fly_rate(0.74, 0.2, 6.0, with_roll=True)
    assert loop.trim == pytest.approx(1.0 / 0.74 - 1.0, abs=0.02)
    assert sum(rates[-20:]) / 20 == pytest.approx(0.2, rel=0.03)
    saturated, _ = _fly_rate(0.74, 1.0, 6.0, with_roll=True)  # pinned at 45 degrees throughout
    assert saturated.trim == pytest.approx(1.0 / 0.74 - 1.0, abs=0.02)


def test_an_ideal_airframe_needs_no_trim_and_straight_flight_does_not_wind_it_up():
    loop, _ = _fly_rate(1.0, 0.2, 30.0)
    assert abs(loop.trim) < 0.02
    straight, _ = _fly_rate(0.74, 0.0, 30.0)
    assert straight.trim == 0.0


def test_the_bank_never_exceeds_the_limit_and_saturation_does_not_wind_up_the_trim():
    loop, rates = _fly_rate(0.74, 1.0, 20.0)  # far beyond what 45 degrees can give
    assert max(abs(r) for r in rates) <= 0.74 * 9.80665 * math.tan(math.radians(45.0)) / 22.0 + 1e-9
    assert loop.trim == 0.0


def test_a_repeated_or_late_sample_resets_the_rate_estimate_instead_of_dividing_by_zero():
    loop = TurnRateLoop(gain_per_s=0.5, trim_limit=0.6, bank_limit_rad=0.7)
    loop.observe(1.0, 0.0)
    loop.observe(1.0, 0.5)  # same timestamp
    loop.observe(5.0, 1.0)  # a 4 s gap
    assert loop.measured_rate_rad_s == 0.0 and math.isfinite(loop.bank_for(0.1, 20.0))


def test_the_follower_runs_the_law_for_the_active_leg():
    config = load_config()
    m = mission((Cmd.NAV_WAYPOINT, 500, 0), (Cmd.NAV_WAYPOINT, 500, 500))
    start = PointNE(north_m=0.0, east_m=0.0)
    follower = Follower(m, HOME, law_choice(config), start=start, start_alt_m=100.0)
    sample = Sample(time_s=1.0, position=PointNE(north_m=100.0, east_m=30.0), alt_m=100.0, course_rad=0.2,
                    ground_speed_m_s=22.0, heading_rad=0.2, airspeed_m_s=22.0)
    out = follower.step(sample)
    assert out.leg.index == 0 and out.alt_m == 100.0 and not out.complete
    from carrot_mav.core.guidance import NavState

    nav = NavState(position=sample.position, course_rad=0.2, ground_speed_m_s=22.0, heading_rad=0.2,
                   airspeed_m_s=22.0)
    assert out.guidance == follow_line(nav, out.leg.line, config.gains)
    assert out.guidance.xtrack_m == pytest.approx(30.0, abs=1e-6)


def test_the_follower_flies_l1_when_the_config_says_so_and_estimates_the_wind():
    config = load_config(None, {"guidance": {"law": "l1"}})
    m = mission((Cmd.NAV_WAYPOINT, 500, 0), (Cmd.NAV_WAYPOINT, 500, 500))
    follower = Follower(m, HOME, law_choice(config), start=PointNE(north_m=0.0, east_m=0.0), start_alt_m=100.0)
    sample = Sample(time_s=1.0, position=PointNE(north_m=100.0, east_m=30.0), alt_m=100.0, course_rad=0.0,
                    ground_speed_m_s=22.0, heading_rad=-0.2, airspeed_m_s=22.0)
    out = follower.step(sample)
    assert type(follower.sequencer).__name__ == "L1Sequencer"
    assert out.guidance.lateral_accel_m_s2 < 0.0  # 30 m right of the track: turn left
    wind_n, wind_e = sample.wind_estimate()
    assert wind_e == pytest.approx(22.0 * math.sin(0.2), abs=1e-9)  # crabbing left into a wind from the left
    assert wind_n == pytest.approx(22.0 - 22.0 * math.cos(0.2), abs=1e-9)
