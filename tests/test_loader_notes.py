"""The loader's notes (what ``check`` shows) reach the user of every command that loads a
file: on stderr as warnings, and in the ``--json`` summary only as its ``notes`` list.

``gappy.waypoints`` has rows not numbered consecutively: the loader renumbers them (as
pymavlink's mavwp does) and says so.
"""

from __future__ import annotations

import json
import subprocess
import sys

from tests.sitl_helpers import ROOT, running_sitl
from tests.udp_proxy import free_udp_port

GAPPY = ROOT / "tests" / "data" / "ecosystem" / "gappy.waypoints"
NOTE = "rows are not numbered consecutively"


def _cli(*args: str, timeout_s: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", *args], capture_output=True, text=True,
                          timeout=timeout_s, cwd=ROOT, check=False)


def _one_json_line(stdout: str) -> dict:
    lines = stdout.strip().splitlines()
    assert len(lines) == 1, stdout[-2000:]
    return json.loads(lines[0])


def _warned(stderr: str) -> bool:
    return any(line.startswith("WARNING") and f"{GAPPY}: {NOTE}" in line for line in stderr.splitlines())


def test_given_a_renumbered_file_when_simulated_then_the_note_is_a_warning_and_in_the_summary_notes():
    done = _cli("simulate", str(GAPPY), "--json")
    assert done.returncode == 0, done.stderr[-2000:]
    summary = _one_json_line(done.stdout)
    assert _warned(done.stderr)
    assert summary["notes"][0].startswith(NOTE)


def test_given_a_renumbered_file_when_compared_then_the_note_is_a_warning_not_on_stdout():
    done = _cli("compare", str(GAPPY), "--laws", "carrot", "--json")
    assert done.returncode == 0, done.stderr[-2000:]
    _one_json_line(done.stdout)
    assert _warned(done.stderr) and NOTE not in done.stdout


def test_given_a_renumbered_file_when_flown_and_uploaded_then_fly_and_upload_warn_and_list_the_note():
    """Given the fake vehicle over UDP, when ``upload`` and then ``fly --upload`` load the
    file, then each warns of the renumbering on stderr and its one JSON line lists it in
    ``notes``."""
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", speedup=40.0, duration_s=1500.0):
        uploaded = _cli("upload", str(GAPPY), "--connect", f"udpin:127.0.0.1:{port}", "--json", timeout_s=90.0)
        flown = _cli("fly", "--connect", f"udpin:127.0.0.1:{port}", "--mission", str(GAPPY), "--upload",
                     "--take-control", "--exit-on-complete", "--max-flight-s", "4", "--json", timeout_s=150.0)
    assert uploaded.returncode == 0, uploaded.stderr[-2000:]
    assert _warned(uploaded.stderr) and _one_json_line(uploaded.stdout)["notes"][0].startswith(NOTE)
    assert flown.returncode in (0, 1), flown.stderr[-2000:]
    summary = _one_json_line(flown.stdout)
    assert _warned(flown.stderr)
    assert summary["notes"][0].startswith(NOTE) and summary["notes_count"] >= 1
