"""The vectorised sweep engine flies the same trajectories as the scalar simulator, and
`carrot-mav sweep` reports the best settings."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.model import Wind
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.simulate import simulate
from carrot_mav.lab.sweep import Lane, run_lanes

ROOT = Path(__file__).resolve().parents[1]
CASES = [
    {},  # the defaults
    {"guidance": {"orbit_tangent": False, "wind_rate_correction": False, "k1": 1.3, "lookahead_time_s": 0.0},
     "sequencer": {"turn_anticipation": False, "orbit_entry_anticipation": False, "loiter_exit_alignment": False}},
    {"guidance": {"intercept_limit_deg": 180.0, "curvature_feedforward": False, "k2": 0.01}},
]


@pytest.mark.parametrize("mission_name", ["holdout/loiter_ccw.yaml", "holdout/do_jump.yaml"])
def test_every_lane_flies_the_scalar_trajectory_within_a_micrometre(mission_name):
    mission = load_mission(ROOT / "missions" / mission_name)
    winds = [Wind(), Wind.from_meteo(8.0, math.radians(200.0))]
    lanes, scalar = [], []
    for overrides in CASES:
        config = load_config(None, overrides)
        for wind in winds:
            lanes.append(Lane(gains=config.gains, turn_anticipation=config.sequencer_settings.turn_anticipation,
                              orbit_entry_anticipation=config.sequencer_settings.orbit_entry_anticipation,
                              loiter_exit_alignment=config.sequencer_settings.loiter_exit_alignment, wind=wind))
            scalar.append(simulate(mission, config, wind))
    result = run_lanes(mission, load_config(), lanes, record=True)
    for i, sim in enumerate(scalar):
        n, e = sim.trace["north_m"], sim.trace["east_m"]
        assert np.max(np.hypot(result.north_m[: len(n), i] - n, result.east_m[: len(n), i] - e)) < 1e-6
        assert np.all(np.isnan(result.north_m[len(n):, i]))  # and it stopped when the scalar loop did
        for key in ("path_rms_m", "xtrack_rms_m", "path_max_m", "effort", "flight_time_s"):
            assert result.metrics[key][i] == pytest.approx(sim.summary[key], rel=1e-9), key
        assert bool(result.metrics["completed"][i]) == sim.summary["completed"]
        assert int(result.metrics["legs_completed"][i]) == sim.summary["legs_completed"]


def test_sweep_cli_prints_the_best_settings_as_json_with_progress_on_stderr(tmp_path):
    plot = tmp_path / "heat.png"
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "sweep", str(ROOT / "missions/bench/corner_060.yaml"),
                           "--param", "k1=0.4:1.6:3", "--param", "lookahead_m=10,30", "--winds", "0@0,8@90",
                           "--plot", str(plot), "--json"], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["lanes"] == 12 and len(out["results"]) == 6
    best = out["best"]
    assert best["path_rms_m_mean"] == min(r["path_rms_m_mean"] for r in out["results"])
    assert set(best["settings"]) == {"guidance.k1", "guidance.lookahead_m"}
    assert "sweep [" in done.stderr and plot.stat().st_size > 1000


def test_a_setting_that_cannot_be_swept_is_bad_input():
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "sweep", str(ROOT / "missions/bench/corner_060.yaml"),
                           "--param", "model.bank_tau_s=0:1:3"], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2 and "model.bank_tau_s" in done.stderr
