"""`carrot-mav fly --output heading` against the ``arduplane`` fake vehicle over loopback UDP
(both real subprocesses, --speedup): the course commands must not make ArduPlane's own
heading controller weave; at most one overshoot (zero crossing of cross-track) per leg."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from carrot_mav.files.flightlog import read_flight_log
from tests.heading_weave import weave
from tests.sitl_helpers import ROOT, running_sitl
from tests.udp_proxy import free_udp_port

MISSION = ROOT / "tests" / "data" / "e2e" / "box_long.yaml"
BAND_M = 2.0
"""A crossing counts 2 m past the line: on a loaded machine the companion runs late in
simulated time (20x) and a 4-5 m overshoot may come back 1 m past the line; the weave measured
on a real ArduPlane swung 33, 11 and 4 m."""


def _fly_heading(out) -> dict:
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality="arduplane", speedup=20.0,
                      duration_s=1500.0):
        done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect",
                               f"udpin:127.0.0.1:{port}", "--mission", str(MISSION), "--upload", "--take-control",
                               "--exit-on-complete", "--max-flight-s", "120", "--output", "heading", "--out",
                               str(out), "--json"],
                              capture_output=True, text=True, timeout=200, cwd=ROOT, check=False)
    lines = done.stdout.strip().splitlines()
    assert done.returncode == 0 and len(lines) == 1, (done.stdout, done.stderr[-3000:])
    return json.loads(lines[0])


def test_heading_output_overshoots_at_most_once_per_leg(tmp_path):
    summary = _fly_heading(tmp_path)
    assert summary["completed"] is True and summary["profile"] == "heading"
    log = read_flight_log(tmp_path / "flight.csv")
    legs = [k for k in sorted(set(log["leg"].astype(int)))
            if np.all(log["leg_kind"][log["leg"] == k] == "line")]
    assert len(legs) == 5
    report = {}
    for k in legs:
        rows = log["leg"] == k
        w = weave(log["time_s"][rows], log["xtrack_m"][rows], band_m=BAND_M)
        report[k] = (w.crossings, [round(p, 1) for p in w.peaks_m])
    assert all(c <= 1 for c, _ in report.values()), report
