"""A hostile link: loss, corruption, duplicates, garbage and a dead link, over real UDP.

`carrot-mav upload` / `fly` (real subprocesses) talk to `python -m sitl` (a real
subprocess) through the fault-injecting relay of tests/udp_proxy.py; a pymavlink ground
station (tests/sitl_helpers.Gcs), on its own clean link to the vehicle, checks what the
vehicle holds and says.

Timing: the mission protocol's timeouts are wall-clock on the companion (the MAVLink
spec's 1.5 s, 0.25 s per download item, 5 resends) and simulated on the vehicle (as
ArduPlane: re-request after 1 s, cancel after 8 s of silence). The lossy upload runs the
vehicle at 4x, so that it re-requests every 0.25 s wall and gives up only after 2 s, longer
than the companion's own 1.5 s resend: both ends' retries are exercised, as they would be
on a real link, while the test stays short.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.files.mission_files import load_mission, loads_yaml
from carrot_mav.mavlink.mission_transfer import compare_missions
from tests.sitl_helpers import ROOT, running_sitl, stop_process
from tests.udp_proxy import UdpProxy

CLI = [sys.executable, "-m", "carrot_mav.app.cli"]
LOOP_JUMP = ROOT / "tests" / "data" / "e2e" / "loop_jump.yaml"
SHORT = """# two corners and home: about 60 s of flight
origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: 400.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 400.0, east_m: 400.0, alt_m: 100.0}
  - {command: NAV_RETURN_TO_LAUNCH}
"""
OLD = """origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: -200.0, east_m: -200.0, alt_m: 80.0}
  - {command: NAV_LOITER_UNLIM, north_m: -300.0, east_m: 0.0, alt_m: 80.0, radius_m: 90.0}
"""


def run_cli(*argv: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *argv], capture_output=True, text=True, timeout=timeout_s, cwd=ROOT,
                          check=False, stdin=subprocess.DEVNULL)


def one_json(done: subprocess.CompletedProcess) -> dict:
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1, (done.stdout, done.stderr[-3000:])
    return json.loads(lines[0])


def lossy(proxy: UdpProxy, *, drop: float, corrupt: float, duplicate: float, garbage: float,
          reorder: float = 0.0) -> None:
    for way in (proxy.up, proxy.down):
        f = way.faults
        f.drop, f.corrupt, f.duplicate, f.garbage, f.reorder = drop, corrupt, duplicate, garbage, reorder


def fault_counts(proxy: UdpProxy) -> dict[str, dict[str, int]]:
    return {name: {"dropped": way.dropped, "corrupted": way.corrupted, "garbage": way.injected,
                   "duplicated": way.duplicated, "reordered": way.reordered, "passed": way.passed}
            for name, way in (("up", proxy.up), ("down", proxy.down))}


def test_given_30pct_loss_corruption_duplicates_and_garbage_when_uploading_then_it_completes_verified():
    """ArduPlane-like vehicle (legacy MISSION_REQUEST, item 0 = its own home)."""
    mission = load_mission(LOOP_JUMP)
    with UdpProxy(seed=7, max_s=70.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", personality="arduplane", speedup=4.0,
            duration_s=600.0) as (gcs, _):
        lossy(proxy, drop=0.3, corrupt=0.05, duplicate=0.05, garbage=0.05, reorder=0.02)
        done = run_cli("upload", "--connect", f"udpin:127.0.0.1:{proxy.companion_port}", "--timeout-s", "45",
                       "--json", str(LOOP_JUMP))
        summary = one_json(done)
        faults = fault_counts(proxy)
        held = gcs.download(timeout_s=10.0)  # over the Gcs's own clean link
    assert done.returncode == 0, done.stderr[-3000:]
    assert summary["ok"] and summary["accepted"] and summary["verified"] and summary["mismatches"] == []
    assert compare_missions(mission.items, held, keeps_home=True) == []
    # the faults really happened: losses both ways, and bad datagrams (5 % + 5 % of the ~150
    # that pass; the ~30 going up may by chance carry none of them)
    assert faults["up"]["dropped"] > 0 and faults["down"]["dropped"] > 0, faults
    assert sum(faults[way]["corrupted"] + faults[way]["garbage"] for way in faults) > 0, faults
    assert summary["link"]["bad_data"] > 0  # and the companion saw (and dropped) the bad ones
    print("lossy upload faults:", faults, "companion link:", summary["link"])


def test_given_a_link_that_dies_half_way_through_an_upload_then_it_fails_cleanly_and_nothing_is_lost(tmp_path):
    """Exit 1 with one JSON object and one error line; the companion tells the vehicle it
    gave up; the vehicle times out by itself, keeps its old mission and takes a new upload."""
    old = loads_yaml(OLD, "old")
    new_file = tmp_path / "new.yaml"
    new_file.write_text(SHORT)
    new = load_mission(new_file)
    with UdpProxy(seed=3, max_s=70.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=10.0, duration_s=1200.0) as (gcs, sitl):
        assert gcs.upload(list(old.items)) == M.MAV_MISSION_ACCEPTED
        proxy.cut_when(lambda name, msg: name == "MISSION_ITEM_INT" and msg.seq == 2)
        url = f"udpin:127.0.0.1:{proxy.companion_port}"
        dead = run_cli("upload", "--connect", url, "--timeout-s", "3", "--json", str(new_file))
        sent_after_cut = [m for t, m in proxy.uplink_messages("MISSION_ACK") if t >= (proxy.cut_at or 0.0)]
        held_after_failure = gcs.download(timeout_s=10.0)
        # heal the link: both ends must be idle and ready for a fresh upload
        lossy(proxy, drop=0.0, corrupt=0.0, duplicate=0.0, garbage=0.0)
        fresh = run_cli("upload", "--connect", url, "--timeout-s", "20", "--json", str(new_file))
        held_after_fresh = gcs.download(timeout_s=10.0)
        stop_process(sitl.proc)
        vehicle_log = sitl.log()
    assert proxy.cut_at is not None, "the upload never reached item 2"
    assert dead.returncode == 1, dead.stderr[-3000:]
    failure = one_json(dead)
    assert failure["ok"] is False and "mission upload" in failure["error"]
    assert "Traceback" not in dead.stderr
    assert dead.stderr.splitlines()[-1].startswith("carrot-mav upload: error: mission upload")
    assert [m.type for m in sent_after_cut] == [M.MAV_MISSION_OPERATION_CANCELLED]
    assert re.search(r"mission upload from \(255, 191\) timed out at item 2 of 4", vehicle_log), vehicle_log[-2000:]
    assert compare_missions(old.items, held_after_failure, keeps_home=False) == []
    assert fresh.returncode == 0 and one_json(fresh)["verified"], fresh.stderr[-3000:]
    assert compare_missions(new.items, held_after_fresh, keeps_home=False) == []


def test_given_garbage_and_corrupted_frames_both_ways_when_flying_then_both_ends_keep_going_and_count_them(
        tmp_path):
    mission = tmp_path / "short.yaml"
    mission.write_text(SHORT)
    with UdpProxy(seed=11, max_s=80.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", speedup=20.0, duration_s=1200.0) as (gcs, sitl):
        lossy(proxy, drop=0.0, corrupt=0.1, duplicate=0.0, garbage=0.1)
        done = run_cli("fly", "--connect", f"udpin:127.0.0.1:{proxy.companion_port}", "--mission", str(mission),
                       "--upload", "--take-control", "--exit-on-complete", "--max-flight-s", "60", "--json",
                       timeout_s=90.0)
        down_bad = proxy.down.injected + proxy.down.corrupted  # at least what reached the companion
        up_bad = proxy.up.injected + proxy.up.corrupted  # everything: the companion has stopped
        alive = sitl.proc.poll() is None
        # SYS_STATUS: errors_comm = malformed datagrams, errors_count2 = frames of an unknown
        # message id (a corrupted id byte: no CRC extra to check them against)
        status = gcs.wait("SYS_STATUS", lambda m: m.errors_comm + m.errors_count2 >= up_bad, timeout_s=5.0)
        text = gcs.wait("STATUSTEXT", lambda m: m.text.startswith("Link: "), timeout_s=10.0)
        assert stop_process(sitl.proc) == 0
        vehicle_log = sitl.log()
    summary = one_json(done)
    assert done.returncode == 0 and summary["completed"], done.stderr[-3000:]
    assert summary["legs_completed"] == summary["legs_total"]
    assert alive, "the vehicle died under garbage"
    assert "Traceback" not in done.stderr and "Traceback" not in vehicle_log
    # companion: every bad datagram is dropped and counted (garbage counts once per bad byte run)
    assert summary["link"]["bad_data"] >= 0.5 * down_bad > 0
    # vehicle: one count per bad datagram, no more (a duplicated corrupt one counts twice)
    counted = status.errors_comm + status.errors_count2
    assert up_bad <= counted <= up_bad + proxy.up.corrupted, (up_bad, counted)
    malformed = int(re.search(r"malformed (\d+)", vehicle_log.splitlines()[-1]).group(1))
    assert 0 < status.errors_comm <= malformed and "malformed" in text.text
    print("garbage flight faults:", fault_counts(proxy), "companion link:", summary["link"],
          "vehicle malformed/unknown:", status.errors_comm, status.errors_count2)
