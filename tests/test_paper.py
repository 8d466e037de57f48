"""The paper's four cases, run as the acceptance asks (the CLI's --json), and the facts
missions/paper/README.md states about its claims."""

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.simulate import simulate

PAPER = Path(__file__).resolve().parents[1] / "missions" / "paper"


def _cli_summary(name: str) -> dict:
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "simulate", str(PAPER / f"{name}.yaml"),
                           "--json"], capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1
    return json.loads(lines[0])


def _run(name: str, **overrides):
    mission = load_mission(PAPER / f"{name}.yaml")
    merged = copy.deepcopy(mission.config_overrides)
    for section, values in overrides.items():
        merged.setdefault(section, {}).update(values)
    result = simulate(mission, load_config(None, merged))
    tail = np.abs(result.trace["xtrack_m"][result.trace["time_s"] >= 50.0])
    return result.summary, float(tail.max())


@pytest.mark.parametrize("name", ["fig1", "fig2"])
def test_fig1_and_fig2_converge_to_the_line_through_the_cli(name):
    summary = _cli_summary(name)
    assert summary["completed"] is True
    assert abs(summary["final_xtrack_m"]) < 0.2
    assert summary["flight_time_s"] == pytest.approx(60.0)


def test_fig3_the_basic_law_converges_under_45_degrees_line_of_sight():
    summary, tail = _run("fig3")
    assert summary["xtrack_max_m"] > 10.0  # it starts 13 m off and overshoots
    assert tail < 0.01


def test_fig4_k2_35_saturates_the_bank_limit_and_weaves_but_small_k2_converges():
    summary, tail = _run("fig4")
    assert 15.0 < tail < 40.0
    _, tail_small = _run("fig4", guidance={"k2": 0.05})
    assert tail_small < 0.01


def test_large_k_is_not_unstable_under_the_instant_model_but_a_bank_lag_breaks_delta_5():
    _, tail_k100 = _run("fig3", guidance={"k1": 100.0}, simulation={"dt_s": 0.01})
    assert tail_k100 < 0.01
    _, tail_lag = _run("fig3", model={"bank_tau_s": 0.5})
    assert tail_lag > 10.0
    _, tail_lag_long_delta = _run("fig3", model={"bank_tau_s": 0.5}, guidance={"lookahead_m": 50.0})
    assert tail_lag_long_delta < 0.05


def test_a_tiny_lookahead_chatters_and_a_long_one_is_slow():
    _, tail_1m = _run("fig3", guidance={"lookahead_m": 1.0})
    assert tail_1m > 1.0
    fast, _ = _run("fig3", guidance={"lookahead_m": 20.0})
    slow, _ = _run("fig3", guidance={"lookahead_m": 100.0})
    assert fast["xtrack_rms_m"] < slow["xtrack_rms_m"]
