"""The vectorised sweep engine flies the same trajectories as the scalar simulator (each lane
with its own gains, wind and airframe; numpy in one process or several, and the numba kernel
when numba is installed), its law fed the truth or, by default, the measured and estimated values
(the same sensor draws as simulate's); runs without numba, refuses a lane its law would hold in
the wind, and `carrot-mav sweep` reports the best settings."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.errors import ConfigError
from carrot_mav.core.model import Wind
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab import simulate as simulate_module
from carrot_mav.lab.sensors import SensorNoise
from carrot_mav.lab.simulate import model_params, simulate
from carrot_mav.lab.sweep import Lane, lanes_from, numba_available, run_lanes

ROOT = Path(__file__).resolve().parents[1]
CASES = [  # the sweep engine flies the fixed plan: the adaptive law off
    {"adaptive": {"enabled": False}},  # the defaults
    {"guidance": {"orbit_tangent": False, "wind_rate_correction": False, "k1": 1.3, "lookahead_time_s": 0.0},
     "sequencer": {"turn_anticipation": False, "orbit_entry_anticipation": False, "loiter_exit_alignment": False},
     "adaptive": {"enabled": False}},
    {"guidance": {"intercept_limit_deg": 180.0, "curvature_feedforward": False, "k2": 0.01, "reversal_upwind": True},
     "adaptive": {"enabled": False}},  # with anticipation_wind (the default) and the upwind reversal
]
LAW_INPUTS = ["estimated", "truth"]


ENGINES = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(not numba_available(), reason="numba not installed"))]


def assert_lanes_fly_the_scalar_flights(result, scalar):
    """Every lane's trajectory within 1e-6 m of its scalar flight, stopped when it stopped, and
    the same summary figures."""
    for i, sim in enumerate(scalar):
        n, e = sim.trace["north_m"], sim.trace["east_m"]
        assert np.max(np.hypot(result.north_m[: len(n), i] - n, result.east_m[: len(n), i] - e)) < 1e-6
        assert np.all(np.isnan(result.north_m[len(n):, i]))  # and it stopped when the scalar loop did
        for key in ("path_rms_m", "xtrack_rms_m", "path_max_m", "effort", "flight_time_s"):
            assert result.metrics[key][i] == pytest.approx(sim.summary[key], rel=1e-9), key
        assert bool(result.metrics["completed"][i]) == sim.summary["completed"]
        assert int(result.metrics["legs_completed"][i]) == sim.summary["legs_completed"]


def lane_of(config, wind: Wind) -> Lane:
    """The lane that flies ``config``'s gains and switches in ``wind``."""
    seq = config.sequencer_settings
    return Lane(gains=config.gains, turn_anticipation=seq.turn_anticipation,
                orbit_entry_anticipation=seq.orbit_entry_anticipation,
                loiter_exit_alignment=seq.loiter_exit_alignment, wind=wind)


def inputs(law_inputs: str) -> dict:
    return {"simulation": {"law_inputs": law_inputs}}


@pytest.mark.parametrize("law_inputs", LAW_INPUTS)
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("mission_name", ["holdout/loiter_ccw.yaml", "holdout/do_jump.yaml",
                                          "holdout2/jump_box.yaml"])  # jump_box: upwind reversals
def test_every_lane_flies_the_scalar_trajectory_within_a_micrometre(mission_name, engine, law_inputs):
    mission = load_mission(ROOT / "missions" / mission_name)
    winds = [Wind(), Wind.from_meteo(8.0, math.radians(200.0)), Wind.from_meteo(12.0, math.radians(70.0))]
    lanes, scalar = [], []
    for overrides in CASES:
        config = load_config(None, {**overrides, **inputs(law_inputs)})
        for wind in winds:
            lanes.append(lane_of(config, wind))
            scalar.append(simulate(mission, config, wind))
    result = run_lanes(mission, load_config(None, inputs(law_inputs)), lanes, record=True, engine=engine)
    assert_lanes_fly_the_scalar_flights(result, scalar)
    assert np.all(np.isnan(result.metrics["wind_hold_at_s"]))


def test_the_estimated_law_inputs_reach_the_law_and_follow_the_sensor_seed():
    """Fed the noisy measurements and the estimated wind, every lane flies another track than fed
    the truth (so the noise really reaches the law), and another seed gives other draws."""
    mission = load_mission(ROOT / "missions/holdout/do_jump.yaml")
    lanes = lanes_from(load_config(), [{}, {"reversal_upwind": True, "k1": 1.2}],
                       [Wind(), Wind.from_meteo(9.0, math.radians(240.0))])
    runs = {}
    for key, sim in (("estimated", {"law_inputs": "estimated"}), ("truth", {"law_inputs": "truth"}),
                     ("seed 5", {"law_inputs": "estimated", "sensor_seed": 5})):
        runs[key] = run_lanes(mission, load_config(None, {"simulation": sim}), lanes, record=True)
    for other in ("truth", "seed 5"):
        steps = min(runs[other].steps, runs["estimated"].steps)
        gap = np.hypot(runs[other].north_m[:steps] - runs["estimated"].north_m[:steps],
                       runs[other].east_m[:steps] - runs["estimated"].east_m[:steps])
        assert np.all(np.nanmax(gap, axis=0) > 0.05), other  # every lane, by more than 5 cm somewhere
        assert np.all(runs[other].metrics["path_rms_m"] != runs["estimated"].metrics["path_rms_m"]), other
    assert runs["estimated"].metrics["completed"].all() and runs["truth"].metrics["completed"].all()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_lane_whose_estimated_wind_reaches_its_measured_airspeed_is_refused_as_simulate_would_hold(
        monkeypatch, engine):
    """Seed 34 reads the airspeed 2.98 m/s low (bias bound 3 m/s): in 19 m/s of wind at 22 m/s,
    which the engine would fly fed the truth, the estimate reaches the measured airspeed and
    simulate's carrot law begins its strong-wind hold; the sweep refuses the lane, naming it and
    the time the scalar hold began."""
    mission = load_mission(ROOT / "missions/bench/rectangle.yaml")
    noise = SensorNoise(airspeed_bias_max_m_s=3.0)
    config = load_config(None, {"adaptive": {"enabled": False}, "simulation": {"sensor_seed": 34}})
    wind = Wind.from_meteo(19.0, math.radians(30.0))
    began, original = [], simulate_module.wind_hold_of

    def watch(steer):  # the scalar law's WindHold, noting when it first flies headings
        hold = original(steer)
        apply = hold.apply

        def watched(nav, guidance, time_s, target=None):
            out = apply(nav, guidance, time_s, target)
            if hold.active and not began:
                began.append(time_s)
            return out

        hold.apply = watched
        return hold

    monkeypatch.setattr(simulate_module, "wind_hold_of", watch)
    simulate(mission, config, wind, noise=noise)
    assert began, "the scalar law never held: the case does not test the refusal"
    lanes = [lane_of(config, Wind()), lane_of(config, wind)]
    with pytest.raises(ConfigError, match=rf"winds: lane 1 \(19 m/s\).* at {began[0]:g} s.*\(1 lane"):
        run_lanes(mission, config, lanes, noise=noise, engine=engine)
    truth = run_lanes(mission, load_config(None, {"adaptive": {"enabled": False}, **inputs("truth")}), lanes,
                      engine=engine)
    assert np.all(np.isnan(truth.metrics["wind_hold_at_s"]))  # fed the truth, the same lanes fly


OFF = {"adaptive": {"enabled": False}}  # the sweep flies the fixed plan
AIRFRAMES = [  # config overrides the scalar simulator flies; the sweep flies them as lane airframes
    {"model": {"cruise_airspeed_m_s": 30.0, "bank_tau_s": 1.0, "turn_efficiency": 0.74}, **OFF},
    {"model": {"cruise_airspeed_m_s": 16.0, "bank_tau_s": 0.2}, "guidance": {"bank_limit_deg": 30.0}, **OFF},
    {"model": {"bank_tau_s": 0.0, "turn_efficiency": 0.85}, "guidance": {"bank_limit_deg": 50.0}, **OFF},
]


@pytest.mark.parametrize("law_inputs", LAW_INPUTS)
@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("mission_name", ["holdout/rtl.yaml", "holdout2/mixed_speeds.yaml"])
def test_lanes_with_their_own_airframe_fly_what_simulate_flies_with_that_config(mission_name, engine, law_inputs):
    mission = load_mission(ROOT / "missions" / mission_name)
    lanes, scalar = [], []
    for overrides in AIRFRAMES:
        config = load_config(None, {**overrides, **inputs(law_inputs)})
        seq = config.sequencer_settings
        for wind in (Wind(), Wind.from_meteo(7.0, math.radians(120.0))):
            lanes.append(Lane(gains=config.gains, turn_anticipation=seq.turn_anticipation,
                              orbit_entry_anticipation=seq.orbit_entry_anticipation,
                              loiter_exit_alignment=seq.loiter_exit_alignment, wind=wind,
                              model=model_params(config), cruise_airspeed_m_s=config.model.cruise_airspeed_m_s,
                              planning_bank_limit_rad=config.bank_limit_rad))
            scalar.append(simulate(mission, config, wind))
    result = run_lanes(mission, load_config(None, inputs(law_inputs)), lanes, record=True,
                       engine=engine)  # the base config's airframe
    assert_lanes_fly_the_scalar_flights(result, scalar)
    rms = result.metrics["path_rms_m"]
    assert len({round(float(v), 6) for v in rms}) == len(rms)  # the airframes really differ


def test_the_numpy_engine_over_two_processes_gives_every_lane_bit_for_bit_what_one_gives():
    mission, config = load_mission(ROOT / "missions/holdout/loiter_ccw.yaml"), load_config()
    lanes = lanes_from(config, [{"k1": 0.7}, {"k1": 1.2, "orbit_tangent": False}, {"lookahead_time_s": 2.5}],
                       [Wind(), Wind.from_meteo(6.0, 1.0), Wind.from_meteo(9.0, 3.5)])
    one = run_lanes(mission, config, lanes, record=True)
    two = run_lanes(mission, config, lanes, record=True, workers=2)
    assert two.steps == one.steps and two.lane_steps == one.lane_steps
    assert np.array_equal(two.north_m, one.north_m, equal_nan=True)
    assert np.array_equal(two.east_m, one.east_m, equal_nan=True)
    for key, values in one.metrics.items():
        assert np.array_equal(two.metrics[key], values, equal_nan=True), key


def test_without_numba_the_sweep_runs_on_numpy_and_asking_for_numba_says_how_to_get_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba now raises ImportError
    mission, config = load_mission(ROOT / "missions/bench/corner_060.yaml"), load_config()
    lanes = lanes_from(config, [{}], [Wind(), Wind.from_meteo(5.0, 1.0)])
    assert not numba_available()
    auto = run_lanes(mission, config, lanes, engine="auto")
    assert np.array_equal(auto.metrics["path_rms_m"], run_lanes(mission, config, lanes).metrics["path_rms_m"])
    assert auto.metrics["completed"].all()
    with pytest.raises(RuntimeError, match=r"pip install 'carrot-mav\[fast\]'"):
        run_lanes(mission, config, lanes, engine="numba")
    with pytest.raises(ValueError, match="engine"):
        run_lanes(mission, config, lanes, engine="cuda")


def test_sweep_cli_prints_the_best_settings_as_json_with_progress_on_stderr(tmp_path):
    plot = tmp_path / "heat.png"
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "sweep", str(ROOT / "missions/bench/corner_060.yaml"),
                           "--param", "k1=0.4:1.6:3", "--param", "lookahead_m=10,30", "--winds", "0@0,8@90",
                           "--plot", str(plot), "--json"], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["lanes"] == 12 and len(out["results"]) == 6 and out["law_inputs"] == ["estimated"]
    best = out["best"]
    assert best["path_rms_m_mean"] == min(r["path_rms_m_mean"] for r in out["results"])
    assert set(best["settings"]) == {"guidance.k1", "guidance.lookahead_m"}
    assert "sweep [" in done.stderr and plot.stat().st_size > 1000


def test_a_setting_that_cannot_be_swept_is_bad_input():
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "sweep", str(ROOT / "missions/bench/corner_060.yaml"),
                           "--param", "model.bank_tau_s=0:1:3"], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2 and "model.bank_tau_s" in done.stderr


def test_sweep_cli_engines_and_workers_give_the_same_results(tmp_path):
    base = [sys.executable, "-m", "carrot_mav.app.cli", "sweep", str(ROOT / "missions/bench/corner_060.yaml"),
            "--param", "k1=0.4:1.6:3", "--winds", "0@0,8@90", "--json"]
    runs = {}
    for extra in (["--engine", "numpy"], ["--engine", "numpy", "--workers", "2"], ["--engine", "auto"]):
        done = subprocess.run(base + extra, capture_output=True, text=True, timeout=180, check=False)
        assert done.returncode == 0, done.stderr
        runs[" ".join(extra)] = [r["path_rms_m_mean"] for r in json.loads(done.stdout)["results"]]
    reference = runs["--engine numpy"]
    assert len(reference) == 3 and all(math.isfinite(v) for v in reference)
    for rms in runs.values():
        assert rms == pytest.approx(reference, rel=1e-9)
    truth = tmp_path / "truth.yaml"
    truth.write_text("simulation:\n  law_inputs: truth\n")
    done = subprocess.run(base + ["--engine", "numpy", "--config", str(truth)], capture_output=True, text=True,
                          timeout=180, check=False)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["law_inputs"] == ["truth"]
    assert [r["path_rms_m_mean"] for r in out["results"]] != pytest.approx(reference, rel=1e-9)
    bad = subprocess.run(base + ["--workers", "0"], capture_output=True, text=True, timeout=60, check=False)
    assert bad.returncode == 2 and "--workers" in bad.stderr and "Traceback" not in bad.stderr
