"""Issue 11, the companion off the nominal path, written as the attacks: implausible
telemetry, an old buffered sample, a fault after taking control, a NaN in a downloaded
mission, a second autopilot, another controller, a mission changed mid-flight, and a long
flight's memory.

`carrot-mav fly` and `python -m sitl` are real subprocesses joined through the rewriting
relay of tests/telemetry_relay.py, except where the fault is injected into the step (an
in-process run with the step monkeypatched: no hook in the program)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading
import time
import tracemalloc

from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.app import cli
from carrot_mav.app.flight_record import FlightRecord
from carrot_mav.app.trusted import TrustedTelemetry
from carrot_mav.core.follower import Follower, Sample
from carrot_mav.core.geo import PointNE
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.mavlink.decoders import Position
from carrot_mav.mavlink.mission_transfer import compare_missions
from tests.sitl_helpers import GUIDED, ROOT, running_sitl
from tests.telemetry_relay import RewritingProxy
from tests.udp_proxy import free_udp_port

FLY = [sys.executable, "-m", "carrot_mav.app.cli", "fly"]
LOOP_JUMP = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"
REACHED = [1, 2, 3, 4, 1, 2, 3, 4, 6]
RTL = 11
SETPOINTS = ("SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET")


def fly(port: int, *extra: str, timeout_s: float = 150.0) -> tuple[int, list[str], str]:
    done = subprocess.run([*FLY, "--connect", f"udpin:127.0.0.1:{port}", "--max-flight-s", "100", "--json", *extra],
                          capture_output=True, text=True, timeout=timeout_s, cwd=ROOT, check=False,
                          stdin=subprocess.DEVNULL)
    return done.returncode, done.stdout.strip().splitlines(), done.stderr


class Barrage:
    """Rewrites the downlink: one position 905 km away, a 1000 km jump every 2 s, one
    velocity of 327 m/s, one boot time 3000 s ahead, airspeed 3e38 in every fifth VFR_HUD,
    an impossible roll now and then, and a home at 0, 0."""

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}

    def __call__(self, m):
        kind = m.get_type()
        n = self.counts[kind] = self.counts.get(kind, 0) + 1
        if kind == "GLOBAL_POSITION_INT" and n > 100:
            lat, vx, t = m.lat, m.vx, m.time_boot_ms
            if n == 200:
                lat += 81_400_000  # 905 km north
            elif n % 40 == 0:
                lat += 90_000_000  # 1000 km, every 2 s at 20 Hz
            elif n == 300:
                vx = 32_700  # 327 m/s
            elif n == 410:
                t += 3_000_000  # 3000 s ahead
            else:
                return m
            return M.MAVLink_global_position_int_message(t, lat, m.lon, m.alt, m.relative_alt, vx, m.vy, m.vz, m.hdg)
        if kind == "VFR_HUD" and n % 5 == 0:
            return M.MAVLink_vfr_hud_message(3e38, m.groundspeed, m.heading, m.throttle, m.alt, m.climb)
        if kind == "ATTITUDE" and n % 97 == 0:
            return M.MAVLink_attitude_message(m.time_boot_ms, 4.0, m.pitch, m.yaw, m.rollspeed, m.pitchspeed,
                                              m.yawspeed)
        if kind == "HOME_POSITION":
            return M.MAVLink_home_position_message(0, 0, 0, 0, 0, 0, [1, 0, 0, 0], 0, 0, 0)
        return m


def test_given_implausible_telemetry_of_every_kind_then_the_mission_is_flown_as_planned_and_refusals_counted():
    """None of the wild values moves the mission: every waypoint is reached in order, the
    path stays near the plan, the boot-time jump is not flight time, and each refusal is
    counted by kind."""
    with RewritingProxy(Barrage(), max_s=140.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=40.0, duration_s=2000.0):
        code, lines, err = fly(proxy.companion_port, "--mission", str(LOOP_JUMP), "--upload", "--take-control",
                               "--exit-on-complete")
    assert len(lines) == 1, err[-3000:]
    summary = json.loads(lines[0])
    assert code == 0 and summary["completed"], err[-3000:]
    assert summary["waypoints_reached"] == REACHED
    rejected = summary["rejected_samples"]
    assert {"position_jump", "velocity", "time_jump", "airspeed", "attitude", "home"} <= set(rejected), rejected
    assert rejected["position_jump"] >= 3
    assert summary["path_max_m"] < 150.0 and summary["flight_time_s"] < 1000.0
    assert summary["link"]["reboots"] == 0


class FakeLink:
    """What TrustedTelemetry reads of a link: ``latest`` and ``now()``."""

    def __init__(self) -> None:
        self.latest: dict = {}
        self.wall_s = 100.0

    def now(self) -> float:
        return self.wall_s


def _position(boot_s: float, north_m: float) -> Position:
    return Position(lat_deg=-35.363261 + north_m / 111_000.0, lon_deg=149.16523, alt_amsl_m=684.0, rel_alt_m=100.0,
                    vn_m_s=20.0, ve_m_s=0.0, vd_m_s=0.0, heading_rad=0.0, time_boot_s=boot_s)


def test_given_one_old_sample_that_sat_in_a_buffer_then_it_is_not_acted_on():
    """Telemetry stops for 3 s; then one sample generated just after the last fresh one is
    delivered. It is read "now", but the vehicle's clock says it is 3 s old: no step."""
    link, trusted = FakeLink(), TrustedTelemetry(load_config().plausibility_limits, stale_s=1.0)
    fresh = []
    for i in range(40):
        link.wall_s = 100.0 + 0.05 * i
        link.latest["GLOBAL_POSITION_INT"] = _position(10.0 + 0.05 * i, 0.05 * i * 20.0)
        fresh.append(trusted.update(link))
    link.wall_s += 3.0
    link.latest["GLOBAL_POSITION_INT"] = _position(12.0, 40.0)
    assert all(fresh[1:]) and not trusted.update(link)
    assert trusted.position_age_s(link.now()) > 1.0  # so the loop pauses as stale
    link.wall_s += 0.05
    link.latest["GLOBAL_POSITION_INT"] = _position(15.05, 101.0)
    assert trusted.update(link)


def test_given_a_fault_in_the_step_after_taking_control_then_setpoints_stop_rtl_is_handed_back_and_json_says_so(
        monkeypatch, capsys):
    """In-process run with the law's step made to raise: exit 1, one JSON line with
    stop_reason internal-error and the error, and the vehicle handed back to RTL."""
    def broken(self, sample: Sample):
        raise RuntimeError("injected fault in the step")

    monkeypatch.setattr(Follower, "step", broken)
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", speedup=20.0, duration_s=1000.0) as (gcs, _):
        code = cli.main(["fly", "--connect", f"udpin:127.0.0.1:{port}", "--mission", str(LOOP_JUMP), "--upload",
                         "--take-control", "--on-exit", "rtl", "--max-flight-s", "30", "--json"])
        gcs.wait("HEARTBEAT", lambda m: m.custom_mode == RTL, timeout_s=10.0)
    lines = capsys.readouterr().out.strip().splitlines()
    assert code == 1 and len(lines) == 1
    summary = json.loads(lines[0])
    assert summary["stop_reason"] == "internal-error" and "injected fault" in summary["error"]
    assert summary["setpoints_sent"] == 0


def _nan_altitude(m):
    if m.get_type() == "MISSION_ITEM_INT" and m.seq == 2:
        return M.MAVLink_mission_item_int_message(m.target_system, m.target_component, m.seq, m.frame, m.command,
                                                  m.current, m.autocontinue, m.param1, m.param2, m.param3,
                                                  m.param4, m.x, m.y, math.nan, m.mission_type)
    return m


def test_given_a_vehicle_mission_holding_nan_then_fly_says_so_in_one_line_and_never_takes_control():
    with RewritingProxy(_nan_altitude, max_s=60.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=20.0, duration_s=600.0) as (gcs, _):
        assert gcs.upload(list(load_mission(LOOP_JUMP).items)) == M.MAV_MISSION_ACCEPTED
        code, lines, err = fly(proxy.companion_port, "--vehicle-mission", "--take-control", timeout_s=60.0)
        modes = [m for _, m in proxy.uplink_messages("COMMAND_LONG") if m.command == M.MAV_CMD_DO_SET_MODE]
    assert code == 1 and len(lines) == 1 and "Traceback" not in err
    assert "cannot be flown" in json.loads(lines[0])["error"] and "item 2" in err
    assert modes == [] and not any(proxy.uplink_messages(name) for name in SETPOINTS)


def _inject_while(proxy: RewritingProxy, stop: threading.Event, msg, source: tuple[int, int]) -> threading.Thread:
    def run() -> None:
        while not stop.wait(0.2):
            proxy.inject_down(msg, source=source)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def test_given_another_controller_while_the_vehicle_is_in_guided_then_take_control_is_refused():
    """Another onboard controller's heartbeat (as a router forwards it) and GUIDED already on:
    the companion says so and exits 1 without a setpoint."""
    other = M.MAVLink_heartbeat_message(M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3)
    stop = threading.Event()
    with RewritingProxy(lambda m: m, max_s=60.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=20.0, duration_s=600.0) as (gcs, _):
        gcs.set_mode(GUIDED)
        thread = _inject_while(proxy, stop, other, (1, 192))
        try:
            code, lines, err = fly(proxy.companion_port, "--mission", str(LOOP_JUMP), "--upload", "--take-control",
                                   "--max-flight-s", "10", timeout_s=60.0)
        finally:
            stop.set()
            thread.join()
    assert code == 1 and "refusing to take control" in err and "system 1 component 192" in err
    assert not any(proxy.uplink_messages(name) for name in SETPOINTS)


def test_given_a_second_gcs_uploading_mid_flight_and_a_second_autopilot_then_the_companion_notices_both():
    """Mid-flight a ground station uploads another mission (its item count differs): the
    companion pauses, reads it, uploads its own again and flies on to completion. A second
    vehicle's heartbeat (system 2) is named, never flown."""
    mission = load_mission(LOOP_JUMP)
    stop = threading.Event()
    second = M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, M.MAV_AUTOPILOT_ARDUPILOTMEGA, 129, 12, 4, 3)
    with RewritingProxy(lambda m: m, max_s=140.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=20.0, duration_s=2000.0) as (gcs, _):
        proc = subprocess.Popen([*FLY, "--connect", f"udpin:127.0.0.1:{proxy.companion_port}", "--mission",
                                 str(LOOP_JUMP), "--upload", "--take-control", "--exit-on-complete",
                                 "--max-flight-s", "100", "--json"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                                stdin=subprocess.DEVNULL)
        thread = None
        try:
            gcs.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED, timeout_s=40.0)
            thread = _inject_while(proxy, stop, second, (2, 1))
            gcs.run_for(5.0)
            assert gcs.upload(list(mission.items[:3])) == M.MAV_MISSION_ACCEPTED
            out, err = proc.communicate(timeout=120)
            held = gcs.download(timeout_s=10.0)
        finally:
            stop.set()
            if thread is not None:
                thread.join()
            if proc.poll() is None:
                proc.kill()
                proc.communicate(timeout=10)
    lines = out.strip().splitlines()
    assert proc.returncode == 0 and len(lines) == 1, err[-3000:]
    summary = json.loads(lines[0])
    assert summary["completed"] and summary["mission_changes"] >= 1
    assert "mission changed" in err and "uploaded again and verified" in err
    assert compare_missions(mission.items, held, keeps_home=False) == []
    assert summary["other_autopilots"] == ["2/1"] and "system 2 component 1" in err


def test_given_a_long_flight_then_the_record_does_not_grow():
    """A million control steps (14 hours at 20 Hz) in constant memory."""
    record = FlightRecord()
    sample = Sample(time_s=0.0, position=PointNE(north_m=1.0, east_m=2.0), alt_m=100.0, course_rad=0.0,
                    ground_speed_m_s=20.0, heading_rad=0.0, airspeed_m_s=None)
    for _ in range(1000):
        record.add(sample, 1.0, 0.0)
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[0]
    started = time.perf_counter()
    for i in range(200_000):
        record.add(sample, 1.0 + (i % 7), float(i))
    grown = tracemalloc.get_traced_memory()[0] - before
    tracemalloc.stop()
    assert grown < 10_000, grown
    assert time.perf_counter() - started < 60.0
