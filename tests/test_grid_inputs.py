"""The law in a simulated flight works from what a companion would have: the wind estimated
from noisy measurements (carrot_mav.core.wind_estimate on carrot_mav.lab.sensors), and only the
config's limits, never the model's true airframe."""

import math

import numpy as np
import pytest

from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.core.wind_estimate import WIND_TIME_CONSTANT_S, LowPassWind, WindEstimator
from carrot_mav.files.config import law_choice, load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab import simulate as simulate_module
from carrot_mav.lab.compare import law_config
from carrot_mav.lab.sensors import SensorNoise, Sensors
from carrot_mav.lab.simulate import simulate
from tests.test_sweep import ROOT

CORNER = ROOT / "missions" / "bench" / "corner_090.yaml"
DT_S = 0.05


def _estimate_errors(noise: SensorNoise, seed: int, wind: Wind, turn_rate_rad_s: float, seconds: float = 60.0):
    """Fly the model (22 m/s, a steady turn or straight) and run the estimator on its measured
    values: the estimate's error [m/s] at every step after 5 time constants, and the sensors."""
    sensors, estimator = Sensors(noise, seed), WindEstimator()
    params = ModelParams(bank_limit_rad=math.radians(45.0), bank_tau_s=0.5)
    state = AircraftState(north_m=0.0, east_m=0.0, alt_m=100.0, heading_rad=0.3, airspeed_m_s=22.0)
    errors = []
    for k in range(int(seconds / DT_S)):
        m = sensors.measure(state, wind)
        est = estimator.update(k * DT_S, m.ground_north_m_s, m.ground_east_m_s, m.airspeed_m_s, m.heading_rad)
        if k * DT_S >= 5.0 * WIND_TIME_CONSTANT_S:
            errors.append(math.hypot(est[0] - wind.north_m_s, est[1] - wind.east_m_s))
        state = step(state, Command(turn_rate_rad_s=turn_rate_rad_s), params, wind, DT_S)
    return np.array(errors), sensors


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("turn_rate_rad_s", [0.0, 0.15])
def test_without_biases_the_estimate_is_within_0_3_m_s_of_the_true_wind(seed, turn_rate_rad_s):
    """GPS velocity noise 0.2 m/s per axis, airspeed 0.5 m/s, yaw 0.3 degree, all white at 20 Hz,
    no bias: after 5 time constants the estimate is within 0.3 m/s, straight or turning."""
    noise = SensorNoise(airspeed_bias_max_m_s=0.0, heading_bias_max_rad=0.0)
    wind = Wind.from_meteo(4.0 + 3.0 * seed, math.radians(70.0 * seed))
    errors, _ = _estimate_errors(noise, seed, wind, turn_rate_rad_s)
    assert errors.max() < 0.3, errors.max()


@pytest.mark.parametrize("seed", range(6))
def test_with_the_default_noise_the_error_stays_within_what_the_biases_explain(seed):
    """The default noise (plus a per-flight airspeed bias within 1 m/s and yaw bias within 3
    degrees): on a straight leg the error stays within |airspeed bias| + V_air |sin(yaw bias)|
    + 0.3 m/s; that bound is at most 1 + 22 sin(3 deg) + 0.3 = 2.45 m/s."""
    wind = Wind.from_meteo(10.0, math.radians(45.0 * seed))
    errors, sensors = _estimate_errors(SensorNoise(), seed, wind, 0.0)
    bound = abs(sensors.airspeed_bias_m_s) + 22.0 * abs(math.sin(sensors.heading_bias_rad)) + 0.3
    assert errors.max() <= bound, (errors.max(), bound)
    assert bound <= 2.45


def test_the_filter_starts_on_the_first_sample_restarts_after_a_gap_and_clears_without_airspeed():
    f = LowPassWind(2.0)
    assert f.update(0.0, (3.0, -1.0)) == (3.0, -1.0)  # a constant wind is exact from the start
    assert f.update(0.1, (3.0, -1.0)) == pytest.approx((3.0, -1.0))
    moved = f.update(0.2, (5.0, -1.0))
    assert 3.0 < moved[0] < 3.2  # dt / (tau + dt) = 0.048 of the step
    assert f.update(10.0, (7.0, 2.0)) == (7.0, 2.0)  # after a 9.8 s gap: starts again
    assert f.update(10.1, None) is None and f.wind is None
    assert f.update(10.2, (math.nan, 0.0)) is None
    with pytest.raises(ValueError):
        LowPassWind(0.0)


def _flight_seen_by_the_law(monkeypatch, law_inputs: str):
    """Simulate the 90-degree corner in 8 m/s of wind, recording every NavState the law gets."""
    seen = []
    real = simulate_module.make_pilot

    def spying(*args, **kwargs):
        sequencer, law = real(*args, **kwargs)

        def steer(nav, leg, t):
            seen.append(nav)
            return law(nav, leg, t)
        return sequencer, steer

    monkeypatch.setattr(simulate_module, "make_pilot", spying)
    m = load_mission(CORNER)
    wind = Wind.from_meteo(8.0, math.radians(200.0))
    result = simulate(m, law_config(m, "carrot", extra={"simulation": {"law_inputs": law_inputs}}), wind)
    return seen, result, wind


def test_the_law_in_simulate_never_gets_the_exact_wind_or_state(monkeypatch):
    seen, result, wind = _flight_seen_by_the_law(monkeypatch, "estimated")
    tr = result.trace
    assert len(seen) == len(tr["time_s"])
    wind_error = np.array([math.hypot(n.wind_m_s[0] - wind.north_m_s, n.wind_m_s[1] - wind.east_m_s)
                           for n in seen])
    course_error = np.abs([math.remainder(n.course_rad - c, 2 * math.pi) for n, c in zip(seen, tr["course_rad"])])
    assert np.all(wind_error > 1e-6) and wind_error.mean() > 0.05  # an estimate, not the truth ...
    assert wind_error[200:].max() < 2.5  # ... but a good one (the bias bound above)
    assert np.all(course_error > 0.0) and course_error.max() < math.radians(10.0)
    assert result.summary["law_inputs"] == "estimated" and result.summary["sensors"]["airspeed_bias_max_m_s"] == 1.0
    assert 0.0 < result.summary["wind_estimate_error_rms_m_s"] < 2.5


def test_truth_is_fed_only_when_asked_for(monkeypatch):
    seen, result, wind = _flight_seen_by_the_law(monkeypatch, "truth")
    assert all(n.wind_m_s == pytest.approx((wind.north_m_s, wind.east_m_s), abs=1e-9) for n in seen)
    assert result.summary["law_inputs"] == "truth" and result.summary["sensors"] is None
    assert load_config().simulation.law_inputs == "estimated"  # the default


def test_the_law_is_not_told_the_models_roll_lag_or_turn_efficiency():
    """The law's settings come from the guidance, sequencer and l1 sections only; a config whose
    model is a sluggish, inefficient airframe gives the same law."""
    nominal = law_choice(load_config())
    truth = law_choice(load_config(None, {"model": {"bank_tau_s": 1.2, "turn_efficiency": 0.7}}))
    assert truth == nominal


def test_the_airframe_flown_is_the_one_given_not_the_configs():
    m = load_mission(CORNER)
    config = law_config(m, "carrot")
    sluggish = ModelParams(bank_limit_rad=config.bank_limit_rad, bank_tau_s=1.2, turn_efficiency=0.7)
    nominal = simulate(m, config).summary
    flown = simulate(m, config, airframe=sluggish).summary
    assert flown["path_rms_m"] > nominal["path_rms_m"] * 1.2  # it turns wider: the law did not know
