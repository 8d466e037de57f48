"""The offline commands end to end (in-process): check, simulate, plot; the conformance-like
missions (and the public corpus, when CARROT_MAV_CONFORMANCE_DIR names it) simulate to
completion; exit codes and --json follow DESIGN.md."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from carrot_mav.app.cli import main
from carrot_mav.files.config import load_config
from carrot_mav.files.flightlog import read_flight_log
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.simulate import simulate
from tests.corpus import CONFORMANCE_LIKE, own_files, own_name

ROOT = Path(__file__).resolve().parents[1]
JUMPS_FOREVER = {"turns_then_jump_forever.txt", "CMAC-turns.txt"}  # DO_JUMP repeat -1


def _json(capsys) -> dict:
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    return json.loads(out[0])


def _assert_simulates_to_completion(path: Path) -> None:
    mission = load_mission(path)
    result = simulate(mission, load_config())
    s = result.summary
    assert s["completed"] and s["legs_completed"] == s["legs_total"]
    assert s["path_rms_m"] is not None and s["path_rms_m"] < 40.0
    if path.name in JUMPS_FOREVER:  # DO_JUMP repeat -1: stopped by the cap, and said so
        assert s["jump_capped"] is True and any("capped" in n for n in s["notes"])
    else:
        assert s["jump_capped"] is False


@pytest.mark.parametrize("path", own_files(), ids=own_name)
def test_every_conformance_like_mission_simulates_to_completion(path):
    _assert_simulates_to_completion(path)


def test_every_public_mission_simulates_to_completion(public_mission):
    _assert_simulates_to_completion(public_mission)


def test_check_lists_items_legs_and_notes(capsys):
    path = CONFORMANCE_LIKE / "ardupilot/turns_then_jump_forever.txt"
    assert main(["check", str(path), "--json"]) == 0
    report = _json(capsys)
    assert report["valid"] and len(report["items"]) == len(load_mission(path).items)
    kinds = [leg["kind"] for leg in report["legs"]]
    assert kinds[-1] == "orbit" and "line" in kinds
    assert any("NAV_TAKEOFF" in note for note in report["notes"])


def test_simulate_writes_a_log_that_plot_reads_back(tmp_path, capsys):
    csv, png = tmp_path / "f.csv", tmp_path / "f.png"
    assert main(["simulate", str(ROOT / "carrot_mav/app/missions/demo.plan"), "--csv", str(csv), "--json"]) == 0
    summary = _json(capsys)
    log = read_flight_log(csv)
    assert len(log["time_s"]) == round(summary["flight_time_s"] / 0.05) + 1
    assert set(log["leg_kind"]) == {"line", "orbit"}
    assert main(["plot", str(csv), "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_simulate_exit_1_when_the_mission_cannot_be_completed_in_time(tmp_path, capsys):
    config = tmp_path / "short.yaml"
    config.write_text("simulation:\n  max_time_s: 20\n")
    assert main(["simulate", str(ROOT / "carrot_mav/app/missions/demo.plan"), "--config", str(config), "--json"]) == 1
    assert _json(capsys)["completed"] is False


@pytest.mark.parametrize("argv", [
    ["simulate", "missing.plan"],
    ["simulate", "carrot_mav/app/missions/demo.plan", "--wind-speed-m-s", "-3"],
    ["simulate", "carrot_mav/app/missions/demo.plan", "--max-jump-repeats", "-2"],
    ["simulate", "carrot_mav/app/missions/demo.plan", "--law", "rocket"],
    ["check", "tests/data/e2e/loop_jump.yaml", "--config", "carrot_mav/app/missions/demo.plan"],
])
def test_bad_input_exits_2_with_one_line_and_no_traceback(argv, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusal of a bad choice
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]


def test_in_8ms_wind_the_demo_completes_and_its_final_orbit_holds_within_5m():
    mission = load_mission(ROOT / "carrot_mav/app/missions/demo.plan")
    from carrot_mav.core.model import Wind

    calm = simulate(mission, load_config()).summary
    windy = simulate(mission, load_config(), Wind.from_meteo(8.0, 1.0)).summary
    assert windy["completed"] and windy["path_rms_m"] > calm["path_rms_m"]
    assert abs(windy["final_xtrack_m"]) < 5.0  # ground speed varies round the circle in wind


def test_a_failed_flight_still_answers_json_with_exit_1(tmp_path, capsys):
    from tests.udp_proxy import free_udp_port

    config = tmp_path / "quick.yaml"
    config.write_text("companion:\n  heartbeat_timeout_s: 0.5\n")
    code = main(["fly", "--connect", f"udpin:127.0.0.1:{free_udp_port()}", "--mission",
                 str(ROOT / "carrot_mav/app/missions/demo.plan"), "--config", str(config), "--json"])
    assert code == 1
    answer = _json(capsys)
    assert answer["ok"] is False and answer["completed"] is False and "heartbeat" in answer["error"]


def test_given_no_mission_when_fly_session_is_asked_to_upload_then_it_refuses_before_connecting(tmp_path):
    """``run`` refuses --upload without --mission; ``fly_session`` itself does too, before any link
    or output folder exists (it used to fail inside the upload, after connecting)."""
    from carrot_mav.app.commands.fly import fly_session
    from carrot_mav.app.session import FlyOptions

    out = tmp_path / "out"
    with pytest.raises(ValueError, match="upload needs a mission"):
        fly_session("udpin:127.0.0.1:9", None, load_config(), FlyOptions(out_dir=out), upload=True)
    assert not out.exists()
