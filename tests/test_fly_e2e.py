"""End to end over loopback UDP: `carrot-mav fly` (a real subprocess) against
`python -m sitl` (a real subprocess), with a pymavlink ground station as the pilot and,
where a test must see what reaches the vehicle, a UDP relay in between."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.metrics import distance_to_path
from carrot_mav.files.flightlog import read_flight_log, shapes_from_log
from tests.sitl_helpers import FBWA, GUIDED, ROOT, running_sitl
from tests.udp_proxy import UdpProxy, free_udp_port

MAV_CMD_DO_SET_MODE = 176
MISSION = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"
FLY = [sys.executable, "-m", "carrot_mav.app.cli", "fly"]


def _fly(port: int, out: Path, *extra: str, timeout_s: float = 120.0) -> tuple[int, dict]:
    done = subprocess.run([*FLY, "--connect", f"udpin:127.0.0.1:{port}", "--mission", str(MISSION), "--upload",
                           "--take-control", "--exit-on-complete", "--max-flight-s", "90", "--out", str(out),
                           "--json", *extra],
                          capture_output=True, text=True, timeout=timeout_s, cwd=ROOT, check=False)
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1, (done.stdout, done.stderr[-3000:])
    return done.returncode, json.loads(lines[0])


def _rms_after_capture(xtrack: np.ndarray) -> float:
    captured = np.flatnonzero(np.abs(xtrack) < 5.0)[0]
    tail = xtrack[captured:]
    return float(np.sqrt(np.mean(tail * tail)))


@pytest.mark.parametrize(("personality", "profile", "rms_bound_m"), [
    ("generic", "yaw-rate", 25.0),
    ("arduplane", "attitude", 30.0),
])
def test_a_mission_with_a_loiter_and_a_jump_is_flown_to_completion(tmp_path, personality, profile, rms_bound_m):
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality=personality, speedup=40.0,
                      duration_s=1500.0):
        code, summary = _fly(port, tmp_path)
    assert code == 0 and summary["completed"] is True
    assert summary["profile"] == profile
    assert summary["legs_completed"] == summary["legs_total"] == 12
    # the section 1-4 is flown twice (DO_JUMP repeat 1), then RTL (item 6)
    assert summary["waypoints_reached"] == [1, 2, 3, 4, 1, 2, 3, 4, 6]
    log = read_flight_log(tmp_path / "flight.csv")
    assert set(log["profile"]) == {profile} and set(log["mode"]) == {"GUIDED"}
    assert {3, 6} <= set(log["item_seq"].astype(int))  # the loiter and the RTL were flown
    rms = _rms_after_capture(log["xtrack_m"])
    assert rms == pytest.approx(summary["xtrack_rms_m"], rel=1e-6)
    assert rms < 2.0 * rms_bound_m  # to the active leg: it jumps at every corner
    path = distance_to_path(log["north_m"], log["east_m"], shapes_from_log(log))
    assert float(np.sqrt(np.mean(path * path))) < rms_bound_m  # to the planned path, as a map shows it
    if profile == "attitude":
        banks = log["bank_cmd_deg"]
        assert np.all(np.isfinite(banks)) and np.max(np.abs(banks)) <= 45.0 + 1e-6
    # the loiter item is counter-clockwise: its orbit rows turn left
    orbit = (log["leg_kind"] == "orbit") & (log["item_seq"] == 3)
    assert np.all(log["leg_radius_m"][orbit] < 0) and np.median(log["yaw_rate_cmd_rad_s"][orbit]) < 0
    for name in ("flight.csv", "flight.tlog", "track.png"):
        assert (tmp_path / name).stat().st_size > 1000
    counts = _tlog_counts(tmp_path / "flight.tlog")
    setpoint = "SET_POSITION_TARGET_LOCAL_NED" if profile == "yaw-rate" else "SET_ATTITUDE_TARGET"
    assert counts[(setpoint, 191)] == summary["setpoints_sent"]  # both directions are in the session log
    assert counts[("GLOBAL_POSITION_INT", 1)] >= len(log["time_s"])


def _tlog_counts(path: Path) -> Counter:
    """(message, source component) counts, read back as MAVExplorer reads a .tlog."""
    from pymavlink import mavutil

    reader = mavutil.mavlink_connection(str(path))
    counts: Counter = Counter()
    for _ in range(1_000_000):
        msg = reader.recv_match()
        if msg is None:
            break
        counts[(msg.get_type(), msg.get_srcComponent())] += 1
    reader.close()
    return counts


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _start_fly(port: int, out: Path, *extra: str) -> subprocess.Popen:
    """`carrot-mav fly` started as a script's background job is (SIGINT inherited ignored): ``_finish``'s
    SIGINT must still stop it (fly sets its own handler)."""
    return subprocess.Popen([*FLY, "--connect", f"udpin:127.0.0.1:{port}", "--mission", str(MISSION),
                             "--take-control", "--max-flight-s", "60", "--out", str(out), "--json", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            preexec_fn=_ignore_sigint)


SETPOINT = "SET_POSITION_TARGET_LOCAL_NED"


def _setpoints(proxy: UdpProxy) -> list[float]:
    return [t for t, _ in proxy.uplink_messages(SETPOINT)]


def _wait_setpoints(proxy: UdpProxy, *, after: float = 0.0, count: int = 1, timeout_s: float, what: str) -> None:
    def enough(log) -> bool:
        return sum(1 for t, name, _ in log if name == SETPOINT and t > after) >= count

    assert proxy.wait_uplink(enough, timeout_s), what


def _finish(fly: subprocess.Popen) -> dict:
    fly.send_signal(signal.SIGINT)
    out, err = fly.communicate(timeout=20)
    lines = out.strip().splitlines()
    assert len(lines) == 1, err[-3000:]
    return json.loads(lines[0])


def test_a_pilot_mode_change_stops_setpoints_within_a_period_and_guided_resumes(tmp_path):
    control_period_s = 1.0 / 20.0  # the default control rate at speedup 1
    with UdpProxy(max_s=90.0) as proxy, running_sitl("--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}",
                                                     speedup=1.0, duration_s=90.0) as (pilot, _):
        fly = _start_fly(proxy.companion_port, tmp_path, "--resume-after-pilot")
        try:
            _wait_setpoints(proxy, count=20, timeout_s=30.0, what="the companion never started following")
            result = pilot.command_long(MAV_CMD_DO_SET_MODE, 1, FBWA)
            switched = time.monotonic()  # the ACK is back: the vehicle is in FBWA from here on
            assert result == 0
            pilot.run_for(2.0, timeout_s=10.0)
            late = [t for t in _setpoints(proxy) if t > switched + control_period_s + 0.03]
            assert late == [], f"{len(late)} setpoints reached the vehicle after the mode change"
            pilot.set_mode(GUIDED)
            back = time.monotonic()
            _wait_setpoints(proxy, after=back, timeout_s=10.0, what="following did not resume")
        finally:
            summary = _finish(fly)
    assert summary["paused_s"] > 1.0
    assert summary["stop_reason"] == "interrupted"


def test_when_telemetry_stops_setpoints_stop_within_a_second_and_resume_after(tmp_path):
    with UdpProxy(max_s=90.0) as proxy, running_sitl("--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}",
                                                     speedup=2.0, duration_s=180.0):
        fly = _start_fly(proxy.companion_port, tmp_path)
        try:
            _wait_setpoints(proxy, count=20, timeout_s=30.0, what="the companion never started following")
            cut = time.monotonic()
            resumed = cut + 2.0  # a two-second telemetry outage (wall time: staleness is judged on it)
            proxy.down.faults.paused_until = resumed
            _wait_setpoints(proxy, after=resumed, timeout_s=15.0, what="setpoints did not resume")
            during = [t for t in _setpoints(proxy) if cut + 1.0 < t < resumed]
            assert during == []
        finally:
            summary = _finish(fly)
    assert summary["paused_s"] > 0.5  # the 2 s outage less the 1 s before telemetry counts as stale
    assert math.isfinite(summary["xtrack_rms_m"])


def test_the_demo_runs_to_completion_and_writes_its_three_files(tmp_path):
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "demo", "--speedup", "40", "--out",
                           str(tmp_path), "--json"], capture_output=True, text=True, timeout=180, cwd=ROOT,
                          check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["completed"] is True and summary["profile"] == "yaw-rate"
    assert summary["legs_completed"] == summary["legs_total"]
    for name in ("flight.csv", "flight.tlog", "track.png"):
        assert (tmp_path / name).stat().st_size > 1000
    log = read_flight_log(tmp_path / "flight.csv")
    assert len(log["time_s"]) == summary["setpoints_sent"]



def test_fly_vehicle_mission_flies_what_the_vehicle_holds(tmp_path):
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality="arduplane", speedup=40.0,
                      duration_s=1500.0):
        up = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "upload", "--connect", f"udpin:127.0.0.1:{port}",
                             str(MISSION), "--json"], capture_output=True, text=True, timeout=60, cwd=ROOT,
                            check=False)
        assert up.returncode == 0 and json.loads(up.stdout)["verified"] is True
        done = subprocess.run([*FLY, "--connect", f"udpin:127.0.0.1:{port}", "--vehicle-mission", "--take-control",
                               "--exit-on-complete", "--max-flight-s", "90", "--json"],
                              capture_output=True, text=True, timeout=120, cwd=ROOT, check=False)
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert done.returncode == 0 and summary["completed"] is True
    # the vehicle's copy (its own home as item 0) gives the same legs as the file
    assert summary["waypoints_reached"] == [1, 2, 3, 4, 1, 2, 3, 4, 6]


def test_after_a_burst_of_late_telemetry_the_companion_acts_once_on_the_newest_position(tmp_path):
    with UdpProxy(max_s=90.0, record_downlink=True) as proxy, \
            running_sitl("--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=1.0, duration_s=90.0):
        fly = _start_fly(proxy.companion_port, tmp_path)
        try:
            _wait_setpoints(proxy, count=20, timeout_s=30.0, what="the companion never started following")
            held = time.monotonic()
            released = held + 0.8  # a radio that buffers 0.8 s of telemetry, then delivers it at once
            proxy.down.faults.held_until = released
            _wait_setpoints(proxy, after=released, timeout_s=10.0, what="following did not go on")
            burst = [t for t, name, _ in proxy.downlink_log if name == "GLOBAL_POSITION_INT" and held < t < released]
            assert len(burst) >= 10
            # one step for the whole burst, not one per old sample: over the next 0.3 s, the
            # steps of the fresh 20 Hz samples (about 6) and one for the burst
            proxy.wait_uplink(lambda log: any(t > released + 0.3 for t, _, _ in log), 5.0)
            after = [t for t in _setpoints(proxy) if released <= t < released + 0.3]
            assert len(after) >= 1 and len(after) <= 9 < len(burst)
        finally:
            summary = _finish(fly)
    assert summary["skipped_samples"] >= len(burst) - 3
