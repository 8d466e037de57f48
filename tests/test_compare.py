"""`carrot-mav compare`: JSON shape, the corner metrics, and the pass/fail bar on the
held-out missions (missions/holdout/, never used for tuning)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.model import Wind
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import run_law

ROOT = Path(__file__).resolve().parents[1]
SUMMARY_KEYS = {"completed", "legs_total", "legs_completed", "flight_time_s", "xtrack_rms_m", "xtrack_max_m",
                "final_xtrack_m", "path_rms_m", "path_max_m", "waypoints_reached"}


def _cli(*args: str) -> tuple[int, dict]:
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "compare", *args, "--json"],
                          capture_output=True, text=True, timeout=120, check=False)
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1, done.stderr
    return done.returncode, json.loads(lines[0])


def test_compare_json_on_a_mission_has_every_law_with_summary_corner_and_effort_keys():
    code, out = _cli(str(ROOT / "missions/bench/corner_090.yaml"), "--wind-speed-m-s", "5", "--wind-from-deg", "90")
    assert code == 0
    assert out["mission"].endswith("corner_090.yaml")
    assert out["wind"]["speed_m_s"] == pytest.approx(5.0) and out["wind"]["from_deg"] == pytest.approx(90.0)
    assert [r["law"] for r in out["results"]] == ["carrot", "carrot-paper", "l1"]
    for row in out["results"]:
        assert SUMMARY_KEYS <= set(row) and row["completed"]
        assert len(row["corner_peaks_m"]) == 1 and row["effort"] > 0
        assert row["corners"][0]["turn_deg"] == pytest.approx(90.0, abs=0.01)


def test_compare_on_a_suite_directory_gives_one_object_per_mission_and_a_summary(tmp_path):
    for name in ("corner_030.yaml", "orbit_inside.yaml"):
        (tmp_path / name).write_text((ROOT / "missions/bench" / name).read_text())
    code, out = _cli(str(tmp_path), "--laws", "carrot,l1")
    assert code == 0 and out["laws"] == ["carrot", "l1"]
    assert [Path(m["mission"]).name for m in out["missions"]] == ["corner_030.yaml", "orbit_inside.yaml"]
    assert set(out["summary"]) == {"carrot", "l1"}
    assert out["summary"]["carrot"]["path_rms_ratio_to_l1_max"] is not None


def test_an_unknown_law_is_bad_input():
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "compare", str(ROOT / "missions/bench/corner_030.yaml"),
                           "--laws", "carrot,pid"], capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2 and "pid" in done.stderr


def test_the_corner_peak_of_the_default_law_stays_near_the_fillet_bound_in_calm_air():
    row, _ = run_law(load_mission(ROOT / "missions/bench/corner_090.yaml"), "carrot", Wind())
    corner = row["corners"][0]
    assert corner["bound_m"] == pytest.approx(22.0 ** 2 / 9.80665 * (1 - math.cos(math.radians(45))), rel=0.05)
    assert corner["ratio"] < 1.5


HOLDOUT = sorted((ROOT / "missions/holdout").glob("*.yaml"))
WINDS = [(0.0, 0.0)] + [(8.0, d) for d in (0.0, 90.0, 180.0, 270.0)]
PASS_MARK = 1.0  # the pass mark (the goal is 0.8; the held-out worst today is 0.75, README "Tuning")


@pytest.mark.parametrize("path", HOLDOUT, ids=[p.stem for p in HOLDOUT])
def test_on_held_out_missions_default_carrot_path_rms_is_no_worse_than_l1(path):
    mission = load_mission(path)
    failures = []
    for speed, direction in WINDS:
        wind = Wind.from_meteo(speed, math.radians(direction))
        carrot = run_law(mission, "carrot", wind)[0]
        l1 = run_law(mission, "l1", wind)[0]
        assert carrot["completed"] and l1["completed"]
        ratio = carrot["path_rms_m"] / l1["path_rms_m"]
        if ratio > PASS_MARK:
            failures.append((speed, direction, round(ratio, 3)))
    assert not failures, f"carrot / L1 path RMS above {PASS_MARK}: {failures}"


@pytest.mark.parametrize("turn_deg", [30.0, 90.0, 150.0, -120.0])
def test_wind_aware_anticipation_is_r_tan_half_turn_in_calm_air_and_longer_with_a_tailwind(turn_deg):
    from carrot_mav.core.leg_geometry import wind_turn_anticipation_m

    accel = 9.80665  # 45-degree bank
    turn = math.radians(turn_deg)
    calm = wind_turn_anticipation_m(0.0, turn, 22.0, accel, 0.0, 0.0)
    assert calm == pytest.approx(22.0 ** 2 / accel * math.tan(abs(turn) / 2.0), rel=1e-9)
    tail = wind_turn_anticipation_m(0.0, turn, 22.0, accel, 8.0, 0.0)  # blowing north, along leg 1
    head = wind_turn_anticipation_m(0.0, turn, 22.0, accel, -8.0, 0.0)
    assert tail > calm > head


def test_loiter_exit_alignment_leaves_the_circle_where_the_next_line_leaves_it():
    row, sim = run_law(load_mission(ROOT / "missions/bench/orbit_outside.yaml"), "carrot", Wind())
    assert row["completed"]
    orbit_leg = next(leg for leg in sim.legs if leg.orbit is not None and not leg.endless)
    after = next(leg for leg in sim.legs if leg.index == orbit_leg.index + 1)
    first = int(np.argmax(sim.trace["leg"] == after.index))
    centre = orbit_leg.orbit.centre
    bearing = math.atan2(sim.trace["east_m"][first] - centre.east_m, sim.trace["north_m"][first] - centre.north_m)
    # within rho / r (about 0.45 rad here) short of the exit point, never past it
    ahead = math.remainder(orbit_leg.orbit.direction * (after.line.bearing_rad - bearing), 2 * math.pi)
    assert 0.0 <= ahead <= 0.6
