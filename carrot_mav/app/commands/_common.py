"""Flags and helpers shared by several subcommands."""

from __future__ import annotations

import argparse
import math
import sys

from carrot_mav.core.errors import CarrotMavError


def add_wind_args(parser: argparse.ArgumentParser) -> None:
    """Add ``--wind-speed-m-s`` and ``--wind-from-deg`` (meteorological: the direction it blows from)."""
    parser.add_argument("--wind-speed-m-s", type=float, default=0.0, metavar="S",
                        help="wind speed [m/s] (default 0)")
    parser.add_argument("--wind-from-deg", type=float, default=0.0, metavar="D",
                        help="direction the wind blows FROM, degrees clockwise from north (default 0)")


def wind_from_args(args: argparse.Namespace) -> tuple[float, float]:
    """(speed [m/s], from-direction [rad]) from --wind-speed-m-s / --wind-from-deg, checked."""
    speed, direction = args.wind_speed_m_s, args.wind_from_deg
    if not (math.isfinite(speed) and 0.0 <= speed <= 60.0):
        raise UsageError(f"--wind-speed-m-s must be in [0, 60], got {speed}")
    if not math.isfinite(direction):
        raise UsageError(f"--wind-from-deg must be finite, got {direction}")
    return speed, math.radians(direction)


class UsageError(CarrotMavError):
    """A flag value is out of range (exit 2)."""


def _fmt(value) -> str:
    return "n/a" if value is None else f"{value:.2f}"


def print_summary(s: dict) -> None:
    """The human-readable summary of a simulated or flown mission, on stdout."""
    out = sys.stdout
    out.write(f"{s['mission']}: {'completed' if s['completed'] else 'NOT completed'} "
              f"({s['legs_completed']}/{s['legs_total']} legs) in {s['flight_time_s']:.1f} s simulated\n")
    out.write(f"  cross-track to active leg: rms {_fmt(s['xtrack_rms_m'])} m, max {_fmt(s['xtrack_max_m'])} m, "
              f"final {_fmt(s['final_xtrack_m'])} m\n")
    out.write(f"  distance to planned path:  rms {_fmt(s['path_rms_m'])} m, max {_fmt(s['path_max_m'])} m\n")
    out.write(f"  waypoints reached: {s['waypoints_reached']}\n")
    if s.get("jump_capped"):
        out.write("  DO_JUMP 'repeat forever' was capped (--max-jump-repeats)\n")
    for key in ("csv", "plot"):
        if key in s:
            out.write(f"  {key}: {s[key]}\n")
