"""``carrot-mav demo``: the whole loop in one command.

Starts the bundled fake vehicle (``python -m sitl``, its own process) on loopback,
uploads the mission, takes control, flies it to the end with the carrot chaser, writes
``flight.csv``, ``flight.tlog`` and ``track.png``, and prints the summary.
"""

from __future__ import annotations

import argparse
import logging
import socket
import subprocess
import sys
from pathlib import Path

from carrot_mav.app.commands._common import UsageError, add_wind_args, wind_from_args
from carrot_mav.app.commands._notes import summary_with_notes
from carrot_mav.app.commands.fly import add_flight_args, announce_notes, flight_config, fly_session, report
from carrot_mav.app.commands.missions import BUNDLED_MISSIONS_DIR
from carrot_mav.app.session import FlyOptions
from carrot_mav.files.mission_files import load_mission

log = logging.getLogger("carrot_mav.demo")

DEFAULT_MISSION = BUNDLED_MISSIONS_DIR / "demo.plan"
PX4_MISSION = BUNDLED_MISSIONS_DIR / "demo-px4.plan"
"""The demo mission in PX4's terms: no take-off item, a timed loiter for the loiter turn (PX4
has no NAV_LOITER_TURNS), 18 m/s within FW_AIRSPD_MAX, the jump target renumbered."""
_SIM_LIMIT_S = 3600.0  # the fake vehicle stops by itself after this much simulated time


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    parser = subparsers.add_parser("demo", help="fly a mission against the bundled fake vehicle, end to end")
    parser.add_argument("--mission", default=None, metavar="F",
                        help="mission file (default: the bundled demo.plan; demo-px4.plan with --personality px4)")
    parser.add_argument("--speedup", type=float, default=20.0, metavar="X",
                        help="simulated seconds per wall second (default 20)")
    parser.add_argument("--personality", choices=("generic", "arduplane", "px4"), default="generic",
                        help="fake vehicle personality (default generic)")
    add_wind_args(parser)
    add_flight_args(parser)
    parser.set_defaults(func=run, out="demo-out")


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that is free now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def start_fake_vehicle(port: int, *, speedup: float, personality: str, wind_speed_m_s: float,
                       wind_from_deg: float, log_path: Path, extra: tuple[str, ...] = ()) -> subprocess.Popen:
    """``python -m sitl`` sending to 127.0.0.1:port, stopping by itself after an hour simulated."""
    command = [sys.executable, "-m", "sitl", "--endpoint", f"udpout:127.0.0.1:{port}", "--speedup", str(speedup),
               "--personality", personality, "--wind-speed-m-s", str(wind_speed_m_s),
               "--wind-from-deg", str(wind_from_deg), "--duration-s", str(_SIM_LIMIT_S), *extra]
    handle = log_path.open("w", encoding="utf-8")
    try:
        return subprocess.Popen(command, stdout=handle, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    finally:
        handle.close()


def run(args: argparse.Namespace) -> int:
    """Start the fake vehicle, fly the mission against it, stop it, report; 0 when completed."""
    if not 0.1 <= args.speedup <= 100.0:
        raise UsageError(f"--speedup must be in [0.1, 100], got {args.speedup}")
    speed, from_rad = wind_from_args(args)
    if args.mission is None:
        args.mission = str(PX4_MISSION if args.personality == "px4" else DEFAULT_MISSION)
    mission = load_mission(args.mission)
    if args.max_jump_repeats is None:
        args.max_jump_repeats = 1
    config = flight_config(args, mission)
    notes = announce_notes(args.mission, mission, config)
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    port = free_udp_port()
    vehicle = start_fake_vehicle(port, speedup=args.speedup, personality=args.personality,
                                 wind_speed_m_s=speed, wind_from_deg=args.wind_from_deg,
                                 log_path=out_dir / "sitl.log")
    log.info("fake vehicle (%s) started on udp 127.0.0.1:%d at %gx", args.personality, port, args.speedup)
    options = FlyOptions(output=config.companion.output, take_control=True, exit_on_complete=True,
                         on_exit=config.companion.on_exit, max_flight_s=args.max_flight_s or 600.0,
                         out_dir=out_dir, status_line=sys.stderr.isatty() and not args.json)
    try:
        summary = fly_session(f"udpin:127.0.0.1:{port}", mission, config, options, upload=True)
    finally:
        vehicle.terminate()
        try:
            vehicle.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            vehicle.kill()
            vehicle.wait(timeout=5.0)
    summary_with_notes(summary, notes)
    summary["personality"] = args.personality
    summary["wind"] = {"speed_m_s": speed, "from_deg": args.wind_from_deg}
    del from_rad
    code = report(summary, args.json_out if args.json else None, out_dir, args.mission)
    if not args.json:
        sys.stdout.write(f"  files: {out_dir / 'flight.csv'}, {out_dir / 'flight.tlog'}, {out_dir / 'track.png'}\n")
    return code
