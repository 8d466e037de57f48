"""The companion plans with the autopilot's own bank limit: ``fly`` reads ROLL_LIMIT_DEG
(ArduPlane) or FW_R_LIM (PX4) and flies with the smaller of it and the config's limit
(carrot_mav/app/vehicle_limits.py). Real UDP to ``python -m sitl``; the banks are the ones the
companion commanded (flight.csv ``bank_cmd_deg``, what went out in SET_ATTITUDE_TARGET)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.files.flightlog import read_flight_log
from tests.sitl_helpers import ROOT, running_sitl
from tests.telemetry_relay import RewritingProxy
from tests.udp_proxy import free_udp_port

MISSION = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"


def _fly(port: int, out: Path) -> tuple[int, dict, str]:
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect", f"udpin:127.0.0.1:{port}",
                           "--mission", str(MISSION), "--upload", "--take-control", "--exit-on-complete",
                           "--max-flight-s", "90", "--out", str(out), "--json"],
                          capture_output=True, text=True, timeout=150, cwd=ROOT, check=False)
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1, (done.stdout, done.stderr[-3000:])
    return done.returncode, json.loads(lines[0]), done.stderr


@pytest.mark.parametrize(("roll_limit_deg", "flown_deg"), [
    (35.0, 35.0),  # below the config's 45: planned and commanded with 35
    (60.0, 45.0),  # wider: the config's limit stays
])
def test_given_an_arduplanes_roll_limit_then_fly_plans_and_commands_within_the_smaller_limit(
        tmp_path, roll_limit_deg, flown_deg):
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", "--param", f"ROLL_LIMIT_DEG={roll_limit_deg:g}",
                      personality="arduplane", speedup=40.0, duration_s=1500.0):
        code, summary, err = _fly(port, tmp_path)
    assert code == 0 and summary["completed"] is True, err[-3000:]
    assert summary["vehicle_bank_limit_deg"] == pytest.approx(roll_limit_deg)
    assert summary["bank_limit_deg"] == pytest.approx(flown_deg)
    lowered = [note for note in summary["notes"] if "ROLL_LIMIT_DEG is" in note]
    assert len(lowered) == (1 if flown_deg < 45.0 else 0)
    # the orbits are planned with it: at 35 degrees the 70 m loiter is below the turn radius (about
    # 95 m at 22 m/s and the ArduPilot efficiency 0.74) and is widened, at this limit; at 45 degrees
    # (about 67 m) it is flown as it is unless the learnt efficiency says otherwise, and then at 45
    widened = [note for note in summary["notes"] if note.startswith("item 3: orbit radius 70 m")]
    assert all(f"bank limit {flown_deg:g} deg" in note for note in widened), widened
    if flown_deg < 45.0:
        assert widened, summary["notes"]
    banks = read_flight_log(tmp_path / "flight.csv")["bank_cmd_deg"]
    banks = banks[np.isfinite(banks)]
    assert len(banks) > 100
    # the corners of this mission ask for the full limit: the commands reach it and stop there
    assert flown_deg - 1.0 <= float(np.max(np.abs(banks))) <= flown_deg + 1e-6


def _no_param_values(msg):
    return None if msg.get_type() == "PARAM_VALUE" else msg


def test_given_a_vehicle_that_does_not_answer_then_the_configs_limit_is_flown_and_a_note_says_so(tmp_path):
    with RewritingProxy(_no_param_values, max_s=150.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", personality="arduplane", speedup=40.0, duration_s=1500.0):
        code, summary, err = _fly(proxy.companion_port, tmp_path)
    assert code == 0 and summary["completed"] is True, err[-3000:]
    assert summary["vehicle_bank_limit_deg"] is None and summary["bank_limit_deg"] == pytest.approx(45.0)
    assert any("did not give its ROLL_LIMIT_DEG or LIM_ROLL_CD" in note for note in summary["notes"])
