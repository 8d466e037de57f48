"""The compiled sweep kernel (numba, the optional ``fast`` extra) flies what the numpy engine
(the reference) flies: the same path RMS to 1e-9, the same legs and verdicts, the same
trajectories, on several missions, winds, law options and airframes, the law fed the measured and
estimated values (the default) or the truth. Skipped without numba."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

from carrot_mav.core.model import ModelParams, Wind  # noqa: E402
from carrot_mav.files.config import load_config  # noqa: E402
from carrot_mav.files.mission_files import load_mission  # noqa: E402
from carrot_mav.lab.sweep import lanes_from, run_lanes  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SETS = [
    {},  # the defaults
    {"k1": 1.4, "orbit_tangent": False, "wind_rate_correction": False, "turn_anticipation": False},
    {"intercept_limit_rad": math.pi, "curvature_feedforward": False, "reversal_upwind": True, "k2": 0.02},
    {"lookahead_time_s": 0.0, "lookahead_m": 25.0, "orbit_entry_anticipation": False, "loiter_exit_alignment": False},
]
WINDS = [Wind(), Wind.from_meteo(6.0, math.radians(200.0)), Wind.from_meteo(10.0, math.radians(75.0))]
MISSIONS = ["bench/corner_150.yaml", "bench/orbit_outside.yaml", "holdout/do_jump.yaml", "holdout/rtl.yaml",
            "holdout2/loiter_between.yaml", "holdout2/mixed_speeds.yaml", "paper/fig3.yaml"]  # fig3: a fixed duration
SAME = ("completed", "legs_completed", "legs_total", "flight_time_s", "capture_time_s", "wind_hold_at_s")
CLOSE = ("path_rms_m", "path_max_m", "xtrack_rms_m", "xtrack_max_m", "effort")


def airframe_lanes(config, lanes):
    """Every lane once more on a slower-rolling, less efficient airframe at another airspeed."""
    model = ModelParams(bank_limit_rad=math.radians(35.0), bank_tau_s=0.9, turn_efficiency=0.8)
    return lanes + [replace(lane, model=model, cruise_airspeed_m_s=26.0, planning_bank_limit_rad=math.radians(35.0))
                    for lane in lanes]


def assert_engines_agree(numpy_run, numba_run):
    assert numba_run.steps == numpy_run.steps and numba_run.lane_steps == numpy_run.lane_steps
    for key in SAME:
        assert np.array_equal(numba_run.metrics[key], numpy_run.metrics[key], equal_nan=True), key
    for key in CLOSE:
        np.testing.assert_allclose(numba_run.metrics[key], numpy_run.metrics[key], rtol=1e-9, atol=1e-12, err_msg=key)
    gap = np.hypot(numba_run.north_m - numpy_run.north_m, numba_run.east_m - numpy_run.east_m)
    assert np.array_equal(np.isnan(gap), np.isnan(numpy_run.north_m))  # each lane stops at the same step
    assert np.nanmax(gap) < 1e-6


@pytest.mark.parametrize("law_inputs", ["estimated", "truth"])
@pytest.mark.parametrize("mission_name", MISSIONS)
def test_the_numba_kernel_flies_every_lane_as_the_numpy_engine_does(mission_name, law_inputs):
    mission = load_mission(ROOT / "missions" / mission_name)
    config = load_config(None, {"simulation": {"law_inputs": law_inputs}})
    lanes = airframe_lanes(config, lanes_from(config, SETS, WINDS))
    numpy_run = run_lanes(mission, config, lanes, record=True)
    numba_run = run_lanes(mission, config, lanes, record=True, engine="numba", workers=2)
    assert_engines_agree(numpy_run, numba_run)
    assert numpy_run.metrics["legs_completed"].min() > 0  # the lanes really flew the mission


@pytest.mark.parametrize("law_inputs", ["estimated", "truth"])
def test_the_kernel_agrees_with_the_calm_anticipation_rule_and_no_lead(law_inputs):
    overrides = {"sequencer": {"anticipation_wind": False, "anticipation_lead_s": 0.0},
                 "simulation": {"law_inputs": law_inputs}}
    mission, config = load_mission(ROOT / "missions/bench/lawnmower.yaml"), load_config(None, overrides)
    lanes = lanes_from(config, SETS[:2], WINDS)
    assert_engines_agree(run_lanes(mission, config, lanes, record=True),
                         run_lanes(mission, config, lanes, record=True, engine="numba"))


def test_the_kernel_gives_the_same_figures_on_one_thread_or_two_and_without_recording():
    mission, config = load_mission(ROOT / "missions/holdout/loiter_ccw.yaml"), load_config()
    lanes = lanes_from(config, SETS, WINDS)
    one = run_lanes(mission, config, lanes, engine="numba", workers=1)
    two = run_lanes(mission, config, lanes, engine="numba", workers=2, record=True)
    for key, values in one.metrics.items():
        assert np.array_equal(two.metrics[key], values, equal_nan=True), key
    assert one.north_m is None and two.north_m.shape == (two.steps, len(lanes))


def test_kernel_cache_files_older_than_any_kernel_source_are_dropped(tmp_path):
    import os

    from carrot_mav.lab.sweep_numba import _drop_stale_kernel_cache

    cache = tmp_path / "__pycache__"
    cache.mkdir()
    files = {name: cache / name for name in ("sweep_kernel_loop.fly_lanes-1.py311.nbi", "sweep_kernel.wrap-2.nbc",
                                             "sweep_numpy.other-1.nbi")}
    for path in files.values():
        path.write_text("x")
        os.utime(path, (1000.0, 1000.0))
    (tmp_path / "sweep_kernel_loop.py").write_text("x")
    os.utime(tmp_path / "sweep_kernel_loop.py", (500.0, 500.0))
    _drop_stale_kernel_cache(tmp_path)
    assert all(path.exists() for path in files.values())  # the caches are newer than the sources
    (tmp_path / "sweep_kernel.py").write_text("x")  # edited now: the kernel's caches are stale
    _drop_stale_kernel_cache(tmp_path)
    assert [path.exists() for path in files.values()] == [False, False, True]
