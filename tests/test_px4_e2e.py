"""End to end over loopback UDP against ``python -m sitl --personality px4``: ``carrot-mav fly``
(a real subprocess) through PX4's OFFBOARD, PX4 mission numbering through ``upload`` and
``download``, with a pymavlink ground station as the pilot and, where a test must see what
reaches the vehicle, a UDP relay in between. Waits are bounded; what is measured in the
vehicle's time uses its time_boot_ms (or its own log)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.metrics import distance_to_path
from carrot_mav.core.modes import Px4AutoSubMode, Px4MainMode, px4_custom_mode, px4_modes
from carrot_mav.files.flightlog import shapes_from_log
from carrot_mav.files.mission_files import load_mission
from tests.sitl_helpers import ROOT, running_sitl
from tests.udp_proxy import UdpProxy, free_udp_port

PX4_MISSION = ROOT / "carrot_mav" / "app" / "missions" / "demo-px4.plan"
CLI = [sys.executable, "-m", "carrot_mav.app.cli"]
SETPOINT = "SET_POSITION_TARGET_GLOBAL_INT"
MAV_CMD_DO_SET_MODE = 176
OFFBOARD = Px4MainMode.OFFBOARD
AUTO_RTL = px4_custom_mode(Px4MainMode.AUTO, Px4AutoSubMode.RTL)
PATH_RMS_BOUND_M = 8.0
"""Distance to the planned path, RMS over the flight: the course profile flies the PX4 demo
in 2-4 m RMS on the fake (PX4's own mission mode, measured on real PX4 SITL: 5-6 m)."""


def _fly(port: int, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([*CLI, "fly", "--connect", f"udpin:127.0.0.1:{port}", "--mission", str(PX4_MISSION),
                             "--take-control", "--out", str(out), "--json", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)


def _summary(fly: subprocess.Popen, timeout_s: float) -> tuple[int, dict, str]:
    out, err = fly.communicate(timeout=timeout_s)
    lines = out.strip().splitlines()
    assert len(lines) == 1, err[-3000:]
    return fly.returncode, json.loads(lines[0]), err


def _in_offboard(msg) -> bool:
    return msg.get_srcSystem() == 1 and px4_modes(msg.custom_mode)[0] == OFFBOARD


def test_fly_auto_on_px4_picks_course_streams_before_offboard_and_flies_the_px4_demo(px4_demo_flight):
    """The flight is the session's ``px4_demo_flight`` (tests/conftest.py: `fly --upload
    --take-control --exit-on-complete` at speed-up 40), shared with tests/test_px4_vs_auto.py."""
    code, summary, log, vehicle_log = (px4_demo_flight.returncode, px4_demo_flight.summary, px4_demo_flight.log,
                                       px4_demo_flight.vehicle_log)
    assert code == 0 and summary["completed"] is True and summary["profile"] == "course", json.dumps(summary)[:3000]
    assert summary["legs_completed"] == summary["legs_total"]
    # the section 1-6 twice (DO_JUMP to item 1, once), then RTL: file numbering, PX4's is one lower
    assert summary["waypoints_reached"] == [1, 2, 4, 5, 6, 1, 2, 4, 5, 6, 8]
    # the mission ends with NAV_RETURN_TO_LAUNCH: PX4's own AUTO.MISSION flies it in AUTO.RTL
    assert summary["stop_reason"] == "handed-over" and summary["handed_over"] == {
        "seq": 8, "command": "NAV_RETURN_TO_LAUNCH", "reason": "mission end", "mode": "AUTO.RTL"}
    assert set(log["profile"]) == {"course"} and set(log["mode"]) == {"OFFBOARD"}
    path = distance_to_path(log["north_m"], log["east_m"], shapes_from_log(log))
    assert float(np.sqrt(np.mean(path * path))) < PATH_RMS_BOUND_M
    # what the vehicle saw: the stream ran before OFFBOARD, at 10 Hz or more (its own clock)
    entered = re.search(r"OFFBOARD entered at ([\d.]+) s: (\d+) setpoints in the last second, the first "
                        r"([\d.]+) s before", vehicle_log)
    assert entered is not None, vehicle_log[-2000:]
    assert int(entered.group(2)) >= 10 and float(entered.group(3)) >= 1.0
    assert vehicle_log.count("OFFBOARD entered") == 1


def test_killing_the_companion_puts_px4_in_auto_rtl_within_2_s_of_its_time(tmp_path):
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality="px4", speedup=4.0,
                      duration_s=600.0) as (pilot, _):
        fly = _fly(port, tmp_path, "--max-flight-s", "120")
        try:
            pilot.wait("HEARTBEAT", _in_offboard, timeout_s=60.0)
            pilot.run_for(5.0, timeout_s=10.0)  # following for a while
            fly.kill()  # SIGKILL: no hand-back, the setpoints just stop
            fly.wait(timeout=10)
            killed = pilot.sim_time_s
            rtl = pilot.wait("HEARTBEAT", lambda m: m.get_srcSystem() == 1 and m.custom_mode == AUTO_RTL,
                             timeout_s=10.0)
            assert rtl is not None and pilot.sim_time_s - killed <= 2.0
        finally:
            if fly.poll() is None:
                fly.kill()
    assert any("offboard signal lost" in text for text in pilot.texts)


def test_a_pilot_mode_change_stops_the_stream_within_a_control_period(tmp_path):
    control_period_s = 1.0 / 20.0  # the default control rate at speedup 1
    with UdpProxy(max_s=90.0) as proxy, running_sitl("--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}",
                                                     personality="px4", speedup=1.0, duration_s=90.0) as (pilot, _):
        fly = _fly(proxy.companion_port, tmp_path, "--max-flight-s", "60")
        try:
            pilot.wait("HEARTBEAT", _in_offboard, timeout_s=30.0)
            assert proxy.wait_uplink(lambda log: sum(1 for _, name, _ in log if name == SETPOINT) >= 40, 20.0)
            result = pilot.command_long(MAV_CMD_DO_SET_MODE, 1, Px4MainMode.AUTO, Px4AutoSubMode.LOITER)
            switched = time.monotonic()  # the ACK is back: the vehicle is in AUTO.LOITER from here on
            assert result == 0
            pilot.run_for(2.0, timeout_s=10.0)
            late = [t for t, _ in proxy.uplink_messages(SETPOINT) if t > switched + control_period_s + 0.03]
            assert late == [], f"{len(late)} setpoints reached the vehicle after the mode change"
            code, summary, _ = _summary(fly, 20.0)
        finally:
            if fly.poll() is None:
                fly.kill()
    assert summary["stop_reason"] == "pilot took control" and code == 1


def _cli(*args: str, timeout_s: float = 60.0) -> tuple[int, dict, str]:
    done = subprocess.run([*CLI, *args, "--json"], capture_output=True, text=True, timeout=timeout_s, cwd=ROOT,
                          check=False)
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1, (done.stdout, done.stderr[-2000:])
    return done.returncode, json.loads(lines[0]), done.stderr


def test_upload_and_download_keep_px4_numbering_and_a_refusal_is_the_vehicles_text(tmp_path):
    port = free_udp_port()
    sent = load_mission(PX4_MISSION)
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality="px4", speedup=5.0,
                      duration_s=600.0) as (gcs, _):
        code, refused, _ = _cli("upload", "--connect", f"udpin:127.0.0.1:{port}", str(PX4_MISSION))
        assert code == 1 and refused["accepted"] is True and refused["verified"] is True
        assert refused["refused"] == "Mission rejected: Landing waypoint/pattern required."
        gcs.param_set("MIS_TKO_LAND_REQ", 0.0)
        code, ok, _ = _cli("upload", "--connect", f"udpin:127.0.0.1:{port}", str(PX4_MISSION))
        assert code == 0 and ok["ok"] is True and ok["items"] == len(sent.items) - 1 and ok["refused"] is None
        held = gcs.download()  # what PX4 holds: no home item; item 0 is the first waypoint
        out = tmp_path / "back.plan"
        code, down, _ = _cli("download", "--connect", f"udpin:127.0.0.1:{port}", "-o", str(out))
        home = gcs.wait("HOME_POSITION")
    assert [i.command for i in held] == [i.command for i in sent.items[1:]]
    assert held[0].command == 16 and held[0].lat_deg == pytest.approx(sent.items[1].lat_deg, abs=1e-7)
    jump = next(i for i in held if i.command == 177)
    assert jump.param1 == 0.0  # the file's DO_JUMP to item 1 is a jump to PX4's item 0
    assert code == 0 and down["items"] == len(sent.items)
    back = load_mission(out)
    assert back.items[0].lat_deg == pytest.approx(home.latitude * 1e-7, abs=1e-7)  # item 0 = the vehicle's home
    for mine, theirs in zip(sent.items[1:], back.items[1:], strict=True):
        assert mine.matches(theirs, position_tol_deg=1.01e-7, tol=1e-4), (mine, theirs)


def test_output_attitude_on_px4_exits_2_with_the_reason(tmp_path):
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality="px4", speedup=5.0, duration_s=120.0):
        done = subprocess.run([*CLI, "fly", "--connect", f"udpin:127.0.0.1:{port}", "--mission", str(PX4_MISSION),
                               "--upload", "--output", "attitude"], capture_output=True, text=True, timeout=60,
                              cwd=ROOT, check=False)
    assert done.returncode == 2, done.stderr[-2000:]
    last = done.stderr.strip().splitlines()[-1]
    assert "attitude" in last and "thrust" in last and "Traceback" not in done.stderr
    assert "mission of" not in done.stderr  # refused before anything was uploaded


def test_the_demo_with_the_px4_personality_runs_to_completion(tmp_path):
    code, summary, err = _cli("demo", "--personality", "px4", "--speedup", "40", "--out", str(tmp_path),
                              timeout_s=240.0)
    assert code == 0 and summary["completed"] is True and summary["profile"] == "course", err[-2000:]
    assert summary["personality"] == "px4"
    assert summary["path_rms_m"] < PATH_RMS_BOUND_M
    assert "Mission rejected: Landing waypoint/pattern required." in err  # PX4's default refuses it; fly flies on
    for name in ("flight.csv", "flight.tlog", "track.png"):
        assert (tmp_path / name).stat().st_size > 1000
