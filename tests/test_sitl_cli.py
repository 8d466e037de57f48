"""``python -m sitl`` as a command: flags, --home with a negative latitude, bad input
(exit 2, one line), --duration-s, clean exit on SIGINT / SIGTERM, a TCP endpoint."""

import signal
import socket
import subprocess
import sys
import time

import pytest

from sitl.__main__ import build_parser, main, preprocess_argv
from tests.sitl_helpers import ROOT, mavutil, running_sitl, stop_process

FLAGS = ["--endpoint", "--home", "--heading-deg", "--airspeed-m-s", "--speedup", "--wind-speed-m-s",
         "--wind-from-deg", "--personality", "--sysid", "--param", "--seed", "--signing-key-file", "--duration-s"]


def _run(*args, timeout_s=20.0):
    return subprocess.run([sys.executable, "-m", "sitl", *args], check=False, cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout_s, stdin=subprocess.DEVNULL)


def test_help_documents_every_flag():
    result = _run("--help")
    assert result.returncode == 0
    for flag in FLAGS:
        assert flag in result.stdout


@pytest.mark.parametrize("argv", [["--home", "-35.36,149.16,584"], ["--home=-35.36,149.16,584"]])
def test_given_a_negative_latitude_after_home_then_it_is_read_as_the_home(argv):
    args = build_parser().parse_args(preprocess_argv(argv))
    assert (args.home.lat_deg, args.home.lon_deg, args.home.alt_m) == (-35.36, 149.16, 584.0)


@pytest.mark.parametrize("argv", [["--home", "-95,149,0"], ["--home", "a,b"], ["--param", "NOPE=1"],
                                  ["--param", "ROLL_LIMIT_DEG=500"], ["--personality", "inav"],
                                  ["--speedup", "0"], ["--speedup", "nan"]])
def test_given_bad_flags_then_exit_2(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "Traceback" not in "\n".join(err)


def test_given_an_empty_signing_key_file_then_exit_2(tmp_path):
    empty = tmp_path / "key"
    empty.write_text("\n")
    result = _run("--signing-key-file", str(empty), "--duration-s", "1")
    assert result.returncode == 2 and "empty" in result.stderr and "Traceback" not in result.stderr


def test_given_duration_then_it_stops_by_itself_after_that_simulated_time():
    started = time.monotonic()
    result = _run("--endpoint", "udpout:127.0.0.1:9", "--speedup", "50", "--duration-s", "20")
    assert result.returncode == 0 and time.monotonic() - started < 10.0
    assert "stopped at 20.0 s simulated" in result.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_given_a_signal_then_it_exits_cleanly(sig):
    with running_sitl("--home", "-35.36,149.16,584", speedup=5.0) as (gcs, proc):
        home = gcs.wait("HOME_POSITION")
        assert home.latitude == round(-35.36e7) and home.altitude == 584000
        proc.proc.send_signal(sig)
        assert proc.proc.wait(5.0) == 0
        assert "stopped at" in proc.log()


def test_given_a_tcp_endpoint_then_a_tcp_client_gets_telemetry():
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-m", "sitl", "--endpoint", f"tcpin:127.0.0.1:{port}",
                             "--duration-s", "60", "--speedup", "5", "--sysid", "7"], cwd=ROOT,
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 10.0
        conn = None
        while conn is None:
            try:
                conn = mavutil.mavlink_connection(f"tcp:127.0.0.1:{port}", source_system=255, retries=0)
            except OSError:
                assert time.monotonic() < deadline
                time.sleep(0.1)
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=5.0)
        assert hb is not None and hb.get_srcSystem() == 7
        conn.close()
    finally:
        stop_process(proc)
