"""``carrot-mav upload`` and ``download`` end to end over loopback UDP.

Against the real fake vehicle (``python -m sitl`` subprocess, both personalities) and,
for the failures a healthy vehicle never shows (rejection, a vehicle that alters the
mission), against the small in-process peer of test_link.py with the fake vehicle's
own MissionServer. Every wait is bounded; the CLI runs in-process through cli.main.
"""

from __future__ import annotations

import contextlib
import json
import socket
import subprocess
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import pytest

from carrot_mav.app.cli import main
from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import Mission, MissionItem
from carrot_mav.files.mission_files import load_mission, save_mission
from carrot_mav.mavlink.mission_transfer import compare_missions
from tests.corpus import CONFORMANCE_LIKE
from tests.test_link import Peer
from tests.test_mission_client_pair import demo_items

ROOT = Path(__file__).resolve().parents[1]
server_mod = pytest.importorskip("sitl.mission_server")
personality_mod = pytest.importorskip("sitl.personality")


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@contextlib.contextmanager
def fake_vehicle(personality: str, *extra: str):
    """``python -m sitl`` sending to a free loopback port; yields the companion's URL."""
    port = free_udp_port()
    cmd = [sys.executable, "-m", "sitl", "--endpoint", f"udpout:127.0.0.1:{port}", "--speedup", "10",
           "--duration-s", "1200", "--personality", personality, *extra]
    with tempfile.TemporaryFile() as log:  # a file, not a pipe: a full pipe would stall the vehicle
        proc = subprocess.Popen(cmd, cwd=ROOT, stdin=subprocess.DEVNULL, stdout=log, stderr=log)
        try:
            yield f"udpin:127.0.0.1:{port}"
        finally:
            proc.terminate()
            try:
                proc.wait(5.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5.0)


@pytest.fixture(scope="module", params=["generic", "arduplane"])
def vehicle(request):
    with fake_vehicle(request.param) as url:
        yield request.param, url


def run_cli(capsys, *argv: str) -> tuple[int, dict | None, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    lines = [line for line in out.splitlines() if line.strip()]
    summary = json.loads(lines[-1]) if "--json" in argv and lines else None
    if "--json" in argv:
        assert len(lines) == 1, out  # exactly one JSON object on stdout
    return code, summary, err


def write(items: list[MissionItem], path: Path) -> Path:
    save_mission(Mission(items=tuple(items)), path)
    return path


# -- against python -m sitl ---------------------------------------------------------------


@pytest.mark.parametrize("ext", [".plan", ".waypoints", ".yaml"])
def test_upload_then_download_returns_the_same_items(vehicle, ext, tmp_path, capsys):
    """Given the fake vehicle in either personality, when a mission file is uploaded and
    then downloaded to a file, then upload exits 0 (ACCEPTED and read back identical) and
    the downloaded file holds the same items (item 0 excepted on ArduPlane)."""
    name, url = vehicle
    source = write(demo_items(), tmp_path / f"demo{ext}")
    code, summary, err = run_cli(capsys, "upload", "--connect", url, str(source), "--json", "--timeout-s", "30")
    assert code == 0, err
    assert summary["ok"] and summary["accepted"] and summary["verified"] and summary["items"] == 7
    assert summary["vehicle"]["autopilot"] == ("ardupilot" if name == "arduplane" else "generic")
    out = tmp_path / f"back{ext}"
    code, summary, err = run_cli(capsys, "download", "--connect", url, "-o", str(out), "--json")
    assert code == 0, err
    assert summary["ok"] and summary["items"] == 7
    back = load_mission(out)
    assert compare_missions(load_mission(source).items, back.items, keeps_home=name == "arduplane") == []


@pytest.mark.parametrize("rel", [
    "ardupilot/turns_then_jump_forever.txt",
    "qgroundcontrol/arduplane_altitude_modes.plan",
])
def test_conformance_like_mission_files_upload_and_verify(vehicle, rel, capsys):
    path = CONFORMANCE_LIKE / rel
    assert path.exists(), f"{path}: a conformance-like mission of tests/data is missing"
    code, summary, err = run_cli(capsys, "upload", "--connect", vehicle[1], str(path), "--json")
    assert code == 0, err
    assert summary["verified"]


def test_human_output_when_not_json(vehicle, tmp_path, capsys):
    source = write(demo_items()[:3], tmp_path / "short.waypoints")
    code, _, _ = run_cli(capsys, "upload", "--connect", vehicle[1], str(source))
    assert code == 0


def test_signed_vehicle_accepts_a_signed_upload_and_refuses_an_unsigned_one(tmp_path, capsys):
    key = tmp_path / "key.txt"
    key.write_text("a passphrase for the test\n")
    source = write(demo_items(), tmp_path / "demo.plan")
    with fake_vehicle("generic", "--signing-key-file", str(key)) as url:
        code, summary, err = run_cli(capsys, "upload", "--connect", url, str(source), "--json",
                                     "--signing-key-file", str(key))
        assert code == 0, err
        code, summary, err = run_cli(capsys, "upload", "--connect", url, str(source), "--json",
                                     "--timeout-s", "3")
        assert code == 1 and not summary["ok"] and "upload" in err
    assert "a passphrase" not in err


# -- failures -----------------------------------------------------------------------------


def peer_with_server(port: int, server, **kw) -> Peer:
    return Peer(port, autopilot=3 if server.personality.home_is_item0 else 0, mission_server=server, **kw)


HOME = GeoPoint(lat_deg=-35.3632621, lon_deg=149.1652374, alt_m=584.0)


def test_rejected_upload_exits_1_naming_the_result(tmp_path, capsys):
    server = server_mod.MissionServer(personality=personality_mod.GENERIC, home=HOME, capacity=3)
    port = free_udp_port()
    source = write(demo_items(), tmp_path / "demo.plan")
    with peer_with_server(port, server):
        code, summary, err = run_cli(capsys, "upload", "--connect", f"udpin:127.0.0.1:{port}", str(source),
                                     "--json", "--timeout-s", "10")
    assert code == 1 and summary["ok"] is False
    assert "MAV_MISSION_NO_SPACE" in summary["error"] and "MAV_MISSION_NO_SPACE" in err


class AlteringServer(server_mod.MissionServer):
    """A vehicle that ACKs the mission but stores item 2 a little moved."""

    def _store(self, items):
        items = [replace(i, lat_deg=i.lat_deg + 1e-5) if i.seq == 2 else i for i in items]
        super()._store(items)


def test_read_back_that_differs_exits_1_and_says_where(tmp_path, capsys):
    server = AlteringServer(personality=personality_mod.GENERIC, home=HOME)
    port = free_udp_port()
    source = write(demo_items(), tmp_path / "demo.plan")
    with peer_with_server(port, server):
        code, summary, _ = run_cli(capsys, "upload", "--connect", f"udpin:127.0.0.1:{port}", str(source),
                                   "--json", "--timeout-s", "10")
    assert code == 1 and summary["accepted"] and not summary["verified"]
    assert len(summary["mismatches"]) == 1 and summary["mismatches"][0].startswith("item 2:")


def test_nobody_there_is_a_link_timeout_exit_1(tmp_path, capsys):
    source = write(demo_items(), tmp_path / "demo.plan")
    port = free_udp_port()
    code, summary, err = run_cli(capsys, "upload", "--connect", f"udpin:127.0.0.1:{port}", str(source),
                                 "--json", "--timeout-s", "0.5")
    assert code == 1 and summary["ok"] is False and "heartbeat" in summary["error"]
    assert len(err.strip().splitlines()) == 1


def test_bad_mission_file_exits_2_with_one_line_and_no_connection(tmp_path, capsys):
    bad = tmp_path / "bad.waypoints"
    bad.write_text("QGC WPL 110\n0\t0\t0\t16\tnot-a-number\n")
    code, _, err = run_cli(capsys, "upload", "--connect", "udpin:127.0.0.1:9", str(bad))
    assert code == 2 and "bad.waypoints" in err and len(err.strip().splitlines()) == 1
    assert "Traceback" not in err


def test_download_of_an_empty_vehicle_mission_exits_1_and_writes_nothing(tmp_path, capsys):
    server = server_mod.MissionServer(personality=personality_mod.GENERIC, home=HOME)
    port = free_udp_port()
    out = tmp_path / "empty.plan"
    with peer_with_server(port, server):
        code, summary, err = run_cli(capsys, "download", "--connect", f"udpin:127.0.0.1:{port}", "-o", str(out),
                                     "--json", "--timeout-s", "10")
    assert code == 1 and summary["ok"] is False and summary["items"] == 0
    assert "no mission" in err and not out.exists()


def test_download_to_an_unknown_extension_exits_2(tmp_path, capsys):
    code, _, err = run_cli(capsys, "download", "--connect", "udpin:127.0.0.1:9", "-o", str(tmp_path / "x.csv"))
    assert code == 2 and "extension" in err


def test_bad_connection_string_exits_2(tmp_path, capsys):
    source = write(demo_items(), tmp_path / "demo.plan")
    code, _, err = run_cli(capsys, "upload", "--connect", "bogus", str(source))
    assert code == 2 and "connection string" in err
