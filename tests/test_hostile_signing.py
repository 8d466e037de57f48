"""MAVLink 2 signing: `--signing-key-file` on the companion (`carrot-mav fly`) and on the fake
vehicle (`python -m sitl`). The file holds a passphrase; the key is its SHA-256, as
MAVProxy's `signing setup PASSPHRASE` makes it, so the same file works from MAVProxy.

With a key, a vehicle refuses (and counts) unsigned and wrongly signed messages, and a
companion ignores unsigned or wrongly signed telemetry; with the same key on both, a
flight goes as usual; the key is never written anywhere.
"""

from __future__ import annotations

import base64
import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from MAVProxy.modules.mavproxy_signing import SigningModule
from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.files.mission_files import loads_yaml
from carrot_mav.mavlink.endpoints import signing_key_from_file
from carrot_mav.mavlink.mission_transfer import compare_missions
from sitl.__main__ import read_signing_key
from tests.sitl_helpers import GUIDED, LOITER, ROOT, running_sitl, stop_process
from tests.udp_proxy import UdpProxy, free_udp_port

CLI = [sys.executable, "-m", "carrot_mav.app.cli"]
PASSPHRASE = "carrot chasing over a signed link"
SHORT = """origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: 400.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 400.0, east_m: 400.0, alt_m: 100.0}
  - {command: NAV_RETURN_TO_LAUNCH}
"""
OTHER = """origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: -300.0, east_m: 0.0, alt_m: 90.0}
"""
REPLIES = ["COMMAND_ACK", "MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"]


@pytest.fixture
def key_file(tmp_path: Path) -> Path:
    path = tmp_path / "signing.key"
    path.write_text(PASSPHRASE + "\n")  # as `echo PASSPHRASE > signing.key` writes it
    return path


def is_signed(msg) -> bool:
    return bool(msg.get_msgbuf()[2] & M.MAVLINK_IFLAG_SIGNED)


def test_the_key_is_the_sha256_of_the_passphrase_as_mavproxy_makes_it(key_file: Path) -> None:
    mavproxy = SigningModule.passphrase_to_key(None, PASSPHRASE)
    assert signing_key_from_file(key_file) == read_signing_key(key_file) == mavproxy
    assert mavproxy == hashlib.sha256(PASSPHRASE.encode()).digest()


def _send_forbidden(gcs, old_count: int) -> int:
    """A mode change (both ways of asking), a new mission and a clear: what an intruder would send."""
    mav = gcs.conn.mav
    mav.command_long_send(*gcs.target, M.MAV_CMD_DO_SET_MODE, 0, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED,
                          0, 0, 0, 0, 0)
    mav.set_mode_send(gcs.target[0], M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED)
    mav.mission_count_send(*gcs.target, old_count + 3, 0)
    mav.mission_clear_all_send(*gcs.target, 0)
    return 4


def test_given_a_signing_vehicle_then_unsigned_or_wrongly_signed_commands_change_nothing(key_file: Path) -> None:
    key = signing_key_from_file(key_file)
    wrong = hashlib.sha256(b"a guess").digest()
    mission = loads_yaml(OTHER, "other")
    with running_sitl("--signing-key-file", str(key_file), speedup=20.0, duration_s=1200.0) as (gcs, sitl):
        gcs.conn.setup_signing(key, sign_outgoing=True)
        assert gcs.upload(list(mission.items)) == M.MAV_MISSION_ACCEPTED  # signed: accepted
        signing = gcs.conn.mav.signing
        signing.sign_outgoing = False
        refused = _send_forbidden(gcs, len(mission.items))  # unsigned
        signing.sign_outgoing, signing.secret_key = True, wrong
        refused += _send_forbidden(gcs, len(mission.items))  # signed with the wrong key
        signing.secret_key = key
        with pytest.raises(AssertionError):  # 20 s of simulated time, and no answer at all
            gcs.wait(REPLIES, timeout_s=1.0)
        beat = gcs.wait("HEARTBEAT")
        held = gcs.download(timeout_s=10.0)
        status = gcs.wait("SYS_STATUS", lambda m: m.errors_count1 >= refused, timeout_s=5.0)
        # the same request, signed with the key, is obeyed: it was the signature that was refused
        assert gcs.command_long(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, GUIDED) == 0
        assert stop_process(sitl.proc) == 0
        vehicle_log = sitl.log()
        texts = list(gcs.texts)  # every STATUSTEXT the station has read
    assert beat.custom_mode == LOITER
    assert compare_missions(mission.items, held, keeps_home=False) == []
    assert status.errors_count1 == refused and status.errors_comm == 0
    assert f"Link: 0 malformed, {refused} refused (signing)" in texts  # the vehicle says so too
    assert f"refused (signing) {refused}" in vehicle_log.splitlines()[-1]


@pytest.mark.parametrize("vehicle_key", ["none", "another"])
def test_given_a_signing_companion_and_a_vehicle_without_its_key_then_it_never_commands_and_exits_1(
        vehicle_key: str, key_file: Path, tmp_path: Path) -> None:
    config = tmp_path / "quick.yaml"
    config.write_text("companion:\n  heartbeat_timeout_s: 2.0\n")
    mission = tmp_path / "short.yaml"
    mission.write_text(SHORT)
    extra: tuple[str, ...] = ()
    if vehicle_key == "another":
        other = tmp_path / "other.key"
        other.write_text("somebody else's passphrase\n")
        extra = ("--signing-key-file", str(other))
    with UdpProxy(seed=2, max_s=60.0) as proxy, running_sitl(
            "--endpoint", f"udpout:127.0.0.1:{proxy.vehicle_port}", *extra, speedup=20.0,
            duration_s=1200.0) as (gcs, _):
        url = f"udpin:127.0.0.1:{proxy.companion_port}"
        done = subprocess.run([*CLI, "fly", "--connect", url, "--mission", str(mission), "--upload", "--take-control",
                               "--signing-key-file", str(key_file), "--config", str(config)],
                              capture_output=True, text=True, timeout=60, cwd=ROOT, check=False,
                              stdin=subprocess.DEVNULL)
        beat = gcs.wait("HEARTBEAT")
    assert done.returncode == 1, done.stderr[-3000:]
    assert "Traceback" not in done.stderr
    last = done.stderr.splitlines()[-1]
    match = re.fullmatch(r"carrot-mav fly: error: no autopilot heartbeat on \S+ within 2 s "
                         r"\((\d+) packets dropped: unsigned or wrongly signed\)", last)
    assert match and int(match.group(1)) > 0, last
    sent = [m for _, _, m in proxy.uplink_log]
    assert sent and {m.get_type() for m in sent} == {"HEARTBEAT"} and all(is_signed(m) for m in sent)
    assert beat.custom_mode == LOITER  # nothing was asked of it


def test_given_the_same_key_on_both_then_the_flight_completes_and_the_key_is_never_written(
        key_file: Path, tmp_path: Path) -> None:
    key = signing_key_from_file(key_file)
    secrets = [key, key.hex().encode(), key.hex().upper().encode(), base64.b64encode(key), PASSPHRASE.encode()]
    mission = tmp_path / "short.yaml"
    mission.write_text(SHORT)
    out_dir = tmp_path / "out"
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", "--signing-key-file", str(key_file), speedup=40.0,
                      duration_s=1200.0) as (_, sitl):
        done = subprocess.run([*CLI, "-v", "fly", "--connect", f"udpin:127.0.0.1:{port}", "--mission", str(mission),
                               "--upload", "--take-control", "--exit-on-complete", "--max-flight-s", "60",
                               "--signing-key-file", str(key_file), "--out", str(out_dir), "--json"],
                              capture_output=True, timeout=90, cwd=ROOT, check=False, stdin=subprocess.DEVNULL)
        assert stop_process(sitl.proc) == 0
        vehicle_log = sitl.log().encode()
    stdout, stderr = done.stdout, done.stderr
    assert done.returncode == 0, stderr[-3000:].decode()
    summary = json.loads(stdout)
    assert summary["completed"] and summary["link"]["bad_signature"] == 0
    assert b"(signed)" in stderr and b"signing on" in vehicle_log
    files = sorted(out_dir.iterdir())
    assert {f.name for f in files} >= {"flight.csv", "flight.tlog", "track.png"}
    for name, blob in [("stdout", stdout), ("stderr", stderr), ("sitl log", vehicle_log),
                       *((f.name, f.read_bytes()) for f in files)]:
        for secret in secrets:
            assert secret not in blob, f"the key or passphrase is in {name}"
    # the tlog holds the signed packets as they went (a signature is not the key)
    tlog = (out_dir / "flight.tlog").read_bytes()
    assert tlog.count(b"\xfd") > 100 and _signed_share(tlog) > 0.99


def _signed_share(tlog: bytes) -> float:
    """Share of the tlog's MAVLink 2 frames that carry a signature (8-byte time stamp, frame)."""
    parser = M.MAVLink(None)
    parser.robust_parsing = True
    frames = signed = 0
    at = 0
    while at + 8 + 12 <= len(tlog):
        frame_start = at + 8
        length = tlog[frame_start + 1]
        is_signed = tlog[frame_start + 2] & M.MAVLINK_IFLAG_SIGNED
        frame_len = 12 + length + (13 if is_signed else 0)
        frames += 1
        signed += bool(is_signed)
        at = frame_start + frame_len
    return signed / max(frames, 1)
