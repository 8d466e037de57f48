"""Dropouts: the companion dies, the vehicle restarts.

(Telemetry stopping and coming back is tests/test_fly_e2e.py's
``test_when_telemetry_stops_setpoints_stop_within_a_second_and_resume_after``.)

`carrot-mav fly` and `python -m sitl` are real subprocesses joined through the relay of
tests/udp_proxy.py, which records every message the companion sends; a pymavlink ground
station on its own link watches the vehicle (heartbeat mode, STATUSTEXT, position).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest

from carrot_mav.core.geo import GeoPoint, geodetic_to_ne
from carrot_mav.files.mission_files import load_mission
from carrot_mav.mavlink.mission_transfer import compare_missions
from tests.sitl_helpers import FBWA, GUIDED, ROOT, running_sitl, turn_rate_deg_s
from tests.udp_proxy import UdpProxy, free_udp_port

CLI = [sys.executable, "-m", "carrot_mav.app.cli"]
LOOP_JUMP = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"
HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)  # the fake vehicle's default
LONG = """# three corners and home: about 80 s of flight
origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: 500.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 500.0, east_m: 500.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 500.0, alt_m: 100.0}
  - {command: NAV_RETURN_TO_LAUNCH}
"""
SETPOINTS = ("SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET")
MAV_CMD_DO_SET_MODE = 176


def start_fly(port: int, mission: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([*CLI, "fly", "--connect", f"udpin:127.0.0.1:{port}", "--mission", str(mission),
                             "--take-control", "--max-flight-s", "60", "--json", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            stdin=subprocess.DEVNULL)


def setpoints_after(log, after: float) -> int:
    return sum(1 for t, name, _ in log if name in SETPOINTS and t > after)


def wait_setpoints(proxy: UdpProxy, count: int, *, after: float = 0.0, timeout_s: float, what: str) -> None:
    assert proxy.wait_uplink(lambda log: setpoints_after(log, after) >= count, timeout_s), what


def local(msg) -> tuple[float, float]:
    north, east = geodetic_to_ne(msg.lat / 1e7, msg.lon / 1e7, HOME)
    return float(north), float(east)


@pytest.mark.parametrize(("personality", "timeout_text"), [
    ("generic", "Guided: yaw rate setpoint timeout, loitering"),
    ("arduplane", "Guided: attitude setpoint timeout, loitering"),
])
def test_given_the_companion_is_killed_then_the_vehicle_times_out_its_setpoints_and_loiters(
        personality: str, timeout_text: str) -> None:
    """SIGKILL: no hand-back, no goodbye. The vehicle's own setpoint timeout (GUID_TIMEOUT 1 s
    for yaw rate, 3 s for attitude, as ArduPlane) returns it to a clockwise loiter around the
    point where GUIDED was entered, still in GUIDED."""
    with UdpProxy(seed=5, max_s=60.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", personality=personality, speedup=20.0,
            duration_s=1200.0) as (gcs, _):
        fly = start_fly(proxy.companion_port, LOOP_JUMP)
        try:
            gcs.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED, timeout_s=30.0)
            centre = local(gcs.wait("GLOBAL_POSITION_INT", timeout_s=5.0))  # the guided point, give or take
            wait_setpoints(proxy, 40, timeout_s=30.0, what="the companion never started following")
        finally:
            fly.kill()
            fly.communicate(timeout=10)
        killed = time.monotonic()
        text = gcs.wait("STATUSTEXT", lambda m: m.text == timeout_text, timeout_s=10.0)
        timed_out_sim_s = gcs.sim_time_s
        seen = gcs.collect(["HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT"], sim_s=60.0)
    assert fly.returncode == -9
    assert setpoints_after(proxy.uplink_log, killed) == 0
    assert text.text == timeout_text
    assert {m.custom_mode for m in seen if m.get_type() == "HEARTBEAT"} == {GUIDED}
    # the last 30 s: circling clockwise (ArduPlane's guided loiter) around the guided point
    late = [m for m in seen if getattr(m, "time_boot_ms", 0) / 1000.0 > timed_out_sim_s + 30.0]
    rate = turn_rate_deg_s([m for m in late if m.get_type() == "ATTITUDE"])
    assert 8.0 < rate < 25.0, rate  # 22 m/s on the 80 m circle: 15.8 deg/s
    spots = [local(m) for m in late if m.get_type() == "GLOBAL_POSITION_INT"]
    distances = [math.hypot(n - centre[0], e - centre[1]) for n, e in spots]
    assert 20.0 < min(distances) and max(distances) < 160.0, (min(distances), max(distances))


def test_given_the_vehicle_restarts_mid_flight_then_the_companion_resyncs_and_follows_on(tmp_path: Path) -> None:
    """The first vehicle is killed and a new one starts, sending to the same companion port
    from a new address: new boot, empty mission, LOITER. The companion sees the restart (link
    reboots 1), asks for its streams again, uploads its mission again (it had uploaded it),
    takes GUIDED again and flies the rest of the mission to completion. No relay here: the
    companion meets the new vehicle exactly as it would a restarted autopilot."""
    mission_file = tmp_path / "long.yaml"
    mission_file.write_text(LONG)
    mission = load_mission(mission_file)
    port = free_udp_port()
    endpoint = ("--endpoint", f"udpout:127.0.0.1:{port}")
    fly: subprocess.Popen | None = None
    try:
        with running_sitl(*endpoint, speedup=20.0, duration_s=1200.0) as (gcs, first):
            fly = start_fly(port, mission_file, "--upload", "--exit-on-complete")
            gcs.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED, timeout_s=30.0)
            gcs.run_for(5.0)  # following for 5 s of simulated time
            first.proc.kill()
            first.proc.wait(timeout=5)
        with running_sitl(*endpoint, speedup=20.0, duration_s=1200.0) as (gcs, _):
            gcs.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED, timeout_s=20.0)
            switched = "Mode GUIDED" in gcs.texts  # it booted in LOITER: the companion asked again
            held = gcs.download(timeout_s=10.0)
            out, err = fly.communicate(timeout=60)
            seen_after = gcs.collect(["HEARTBEAT"], sim_s=2.0)
    finally:
        if fly is not None and fly.poll() is None:
            fly.kill()
            fly.communicate(timeout=10)
    assert compare_missions(mission.items, held, keeps_home=False) == []
    lines = out.strip().splitlines()
    assert fly.returncode == 0 and len(lines) == 1, err[-3000:]
    summary = json.loads(lines[0])
    assert summary["completed"] and summary["legs_completed"] == summary["legs_total"]
    assert summary["stop_reason"] == "complete"
    assert summary["link"]["reboots"] == 1 and summary["mission_resyncs"] == 1
    assert "the vehicle restarted" in err and "uploaded again and verified" in err
    assert switched
    assert seen_after and {m.custom_mode for m in seen_after} == {GUIDED}  # it never let go


def test_given_a_pilot_takes_another_mode_without_resume_then_setpoints_stop_and_the_flight_ends() -> None:
    """A lost GUIDED stops the setpoints at once; with no restart to explain it (and no
    --resume-after-pilot) the companion ends the flight after its 2 s grace."""
    with UdpProxy(seed=4, max_s=60.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=5.0, duration_s=1200.0) as (pilot, _):
        fly = start_fly(proxy.companion_port, LOOP_JUMP)
        try:
            wait_setpoints(proxy, 20, timeout_s=30.0, what="the companion never started following")
            assert pilot.command_long(MAV_CMD_DO_SET_MODE, 1, FBWA) == 0
            switched = time.monotonic()  # the ACK is back: FBWA from here on
            out, err = fly.communicate(timeout=30)
            ended = time.monotonic()
        finally:
            if fly.poll() is None:
                fly.kill()
                fly.communicate(timeout=10)
    summary = json.loads(out)
    assert fly.returncode == 1 and summary["stop_reason"] == "pilot took control", err[-3000:]
    assert setpoints_after(proxy.uplink_log, switched + 0.1) == 0  # 20 Hz at 5x: a period is 10 ms
    assert ended - switched > 1.9 and ended - switched < 10.0
