"""The evaluation grid: cells as asked for, skipped where the wind is too strong, per-flight
records consistent with their own figures and repeatable, and `carrot-mav grid` on a tiny grid."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.lab import grid
from carrot_mav.lab.grid_summary import BUCKETS, bucket_label, summarize

ROOT = Path(__file__).resolve().parents[1]
CORNER = ROOT / "missions" / "bench" / "corner_060.yaml"
SLOW = ROOT / "missions" / "bench" / "slow_square.yaml"


def _cell(index: int, mission: Path, **kw) -> grid.Cell:
    values = {"airspeed_m_s": 22.0, "bank_deg": 40.0, "tau_s": 0.5, "efficiency": 0.9, "wind_m_s": 6.0,
              "wind_from_deg": 90.0, **kw}
    return grid.Cell(index=index, suite="bench", mission=str(mission), seed=index, **values)


def test_the_full_factorial_has_every_level_and_calm_air_once():
    cells = grid.full_cells([("bench", CORNER)])
    levels = grid.LEVELS
    per_airframe = 1 + 8 * (len(levels["wind_m_s"]) - 1)
    assert len(cells) == (len(levels["airspeed_m_s"]) * len(levels["bank_deg"]) * len(levels["tau_s"])
                          * len(levels["efficiency"]) * per_airframe)
    assert sum(c.wind_m_s == 0.0 for c in cells) == len(cells) // per_airframe
    assert [c.index for c in cells] == list(range(len(cells)))


def test_the_sample_is_a_latin_hypercube_repeatable_from_its_seed():
    missions = [("a", Path(f"m{i}.yaml")) for i in range(5)]
    cells = grid.sampled_cells(missions, 40, seed=3)
    assert cells == grid.sampled_cells(missions, 40, seed=3)
    assert cells != grid.sampled_cells(missions, 40, seed=4)
    for name, (lo, hi) in grid.RANGES.items():
        strata = sorted(int((getattr(c, name) - lo) / (hi - lo) * 40) for c in cells)
        assert strata == list(range(40)), name  # one cell in each of the 40 strata
    assert sorted(np.bincount([grid.WIND_FROM_DEG.index(c.wind_from_deg) for c in cells])) == [5] * 8
    assert sorted(np.bincount([int(c.mission[1]) for c in cells])) == [8] * 5


def test_a_tiny_grid_flies_both_laws_skips_strong_wind_and_records_consistent_figures():
    cells = [_cell(0, CORNER), _cell(1, CORNER, wind_m_s=0.0, efficiency=0.7, tau_s=1.1),
             _cell(2, SLOW, wind_m_s=11.0),  # the slow square flies 12 m/s: 11 >= 0.9 x 12, not flown
             _cell(3, CORNER, airspeed_m_s=12.0, wind_m_s=10.0)]  # 10 < 0.9 x 12: flown
    records, skipped = grid.run_cells(cells)
    assert [c.index for c in skipped] == [2]
    assert [r["index"] for r in records] == [0, 1, 3]
    for r in records:
        assert "error" not in r
        assert r["ratio"] == pytest.approx(r["law_path_rms_m"] / r["l1_path_rms_m"], rel=1e-12)
        for phase in ("legs", "end"):
            assert r[f"ratio_{phase}"] == pytest.approx(r[f"law_path_rms_{phase}_m"] / r[f"l1_path_rms_{phase}_m"],
                                                        rel=1e-12)
        assert r["ratio_loiters"] is None  # the corner has no loiter
        for law in ("law", "l1"):
            assert r[f"{law}_completed"] and r[f"{law}_missed"] == 0
            assert r[f"{law}_diverged"] == (r[f"{law}_path_max_m"] > r["divergence_bound_m"])
    assert grid.fly_cell(cells[0]) == records[0]  # repeatable, noise included
    summary = summarize(records, cells=len(cells), skipped=len(skipped))
    assert (summary["cells"], summary["skipped_wind"], summary["flown"], summary["errors"]) == (4, 1, 3, 0)
    ratios = [r["ratio"] for r in records]
    assert summary["overall"]["ratio_mean"] == pytest.approx(np.mean(ratios), abs=1e-4)
    assert summary["overall"]["ratio_max"] == pytest.approx(max(ratios), abs=1e-4)
    assert summary["worst"][0]["index"] == records[int(np.argmax(ratios))]["index"]
    assert sum(g["flights"] for g in summary["by"]["airspeed_m_s"].values()) == 3
    assert summary["by"]["efficiency"]["0.7-0.8"]["flights"] == 1


def test_a_sluggish_inefficient_airframe_is_flown_as_such():
    """The same cell with the roll lag and efficiency changed flies a different track: the
    airframe reaches the model (and the divergence bound widens with the lower efficiency)."""
    a = grid.fly_cell(_cell(0, CORNER, efficiency=1.0, tau_s=0.2))
    b = grid.fly_cell(_cell(0, CORNER, efficiency=0.7, tau_s=1.2))
    assert b["law_path_rms_m"] > a["law_path_rms_m"] and b["l1_path_rms_m"] > a["l1_path_rms_m"]
    assert b["divergence_bound_m"] > a["divergence_bound_m"]


def test_with_the_turn_loop_the_law_learns_the_turn_efficiency_in_flight():
    """An airframe turning at 70 % of the ideal rate: the companion's turn-rate loop, fed the
    measured heading and roll, learns a trim near 1 / 0.7 - 1 = 0.43; without it there is none;
    L1 flies the same either way."""
    cell = _cell(0, CORNER, efficiency=0.7, wind_m_s=0.0)
    looped, plain = grid.fly_cell(cell, turn_loop=True), grid.fly_cell(cell)
    assert looped["law_turn_trim"] == pytest.approx(1.0 / 0.7 - 1.0, abs=0.08)
    assert plain["law_turn_trim"] is None and not plain["turn_loop"]
    assert looped["l1_path_rms_m"] == plain["l1_path_rms_m"]
    assert looped["law_path_rms_m"] != plain["law_path_rms_m"]


def test_an_unreadable_mission_is_an_error_record_not_a_crash(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("items: [\n")
    records, skipped = grid.run_cells([_cell(0, bad)])
    assert skipped == [] and "error" in records[0]
    assert summarize(records, cells=1, skipped=0)["errors"] == 1


def _record(index: int, ratio: float, **kw) -> dict:
    r = {"index": index, "suite": "bench", "mission": "m.yaml", "airspeed_m_s": 20.0, "bank_deg": 30.0, "tau_s": 0.5,
         "efficiency": 0.9, "wind_m_s": 5.0, "wind_from_deg": 0.0, "ratio": ratio, "ratio_legs": ratio,
         "law_path_rms_m": 10.0 * ratio, "l1_path_rms_m": 10.0, "law_path_max_m": 30.0, "l1_path_max_m": 30.0}
    for law in ("law", "l1"):
        r.update({f"{law}_diverged": False, f"{law}_missed": 0, f"{law}_completed": True})
    r.update(kw)
    return r


def test_the_summary_counts_losses_and_judges_the_acceptance(capsys):
    from carrot_mav.app.commands.grid import _print

    good = [_record(0, 0.4), _record(1, 0.5, efficiency=0.75)]
    summary = summarize(good, cells=3, skipped=1)
    assert summary["acceptance"]["met"] and summary["overall"]["ratio_mean"] == pytest.approx(0.45)
    bad = summarize(good + [_record(2, 1.3, law_missed=2, law_completed=False),
                            _record(3, 1.4, ratio_legs=0.9)], cells=4, skipped=0)
    o = bad["overall"]
    assert (o["worse_than_l1"], o["over_1_2"], o["law_missed"], o["law_incomplete"]) == (2, 2, 1, 1)
    assert o["over_1_2_not_on_legs"] == 1
    assert not bad["acceptance"]["met"] and not bad["acceptance"]["no_flight_over_1_2"]
    assert [w["index"] for w in bad["worst"][:2]] == [3, 2]
    _print({"mode": "sample", "seed": 0, "law": "carrot", "baseline": "l1", "law_inputs": "estimated", **bad})
    text = capsys.readouterr().out
    assert "acceptance NOT met" in text and "1.30  m.yaml" in text


def test_buckets_close_their_last_edge():
    assert bucket_label(35.0, BUCKETS["airspeed_m_s"]) == "30-35"
    assert bucket_label(12.0, BUCKETS["airspeed_m_s"]) == "12-18"
    assert bucket_label(0.85, BUCKETS["efficiency"]) == "0.8-0.9"


def test_the_grid_command_prints_one_json_object_and_writes_its_records(tmp_path):
    suite = tmp_path / "suite"
    suite.mkdir()
    shutil.copy(CORNER, suite / CORNER.name)
    records = tmp_path / "records.jsonl"
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "grid", str(suite), "--sample", "3",
                           "--seed", "1", "--jobs", "2", "--records", str(records), "--json"],
                          capture_output=True, text=True, timeout=300, check=False,
                          env={**__import__("os").environ, "CARROT_MAV_CONFORMANCE_DIR": ""})
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1
    out = json.loads(lines[0])
    flown = [json.loads(line) for line in records.read_text().splitlines()]
    assert out["cells"] == 3 and out["flown"] + out["skipped_wind"] == 3 and len(flown) == out["flown"]
    assert out["law_inputs"] == "estimated" and out["noise"]["ground_velocity_sigma_m_s"] == 0.2
    assert out["overall"]["flights"] == out["flown"]
    assert set(out["acceptance"]) >= {"met", "ratio_mean_le_0_6", "no_flight_over_1_2"}


def test_the_grid_command_refuses_bad_flags_with_exit_2():
    for flags in (["--sample", "0"], ["--jobs", "0"], ["/no/such/dir"]):
        done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "grid", *flags, "--json"],
                              capture_output=True, text=True, timeout=60, check=False)
        assert done.returncode == 2, (flags, done.stderr)
        assert "Traceback" not in done.stderr and done.stdout == ""
