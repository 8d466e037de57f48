"""``carrot-mav plot LOG.csv -o PNG``: a flight log's track against its legs, the VTPs,
and the cross-track error over time."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from carrot_mav.core.errors import CarrotMavError
from carrot_mav.core.metrics import distance_to_path
from carrot_mav.files.flightlog import read_flight_log, shapes_from_log


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plot`` subcommand."""
    parser = subparsers.add_parser("plot", help="plot a flight log (from fly, demo or simulate --csv)")
    parser.add_argument("log", help="flight log CSV")
    parser.add_argument("-o", "--output", required=True, metavar="PNG", help="image to write")
    parser.set_defaults(func=run)


REQUIRED = ("time_s", "north_m", "east_m", "xtrack_m")
LEG_COLUMNS = ("leg_kind", "leg_a_north_m", "leg_a_east_m", "leg_b_north_m", "leg_b_east_m", "leg_radius_m")
VTP_COLUMNS = ("vtp_north_m", "vtp_east_m")


def _check_columns(log: dict, log_path: str | Path) -> None:
    missing = [name for name in REQUIRED if name not in log]
    for group in (LEG_COLUMNS, VTP_COLUMNS):  # all or nothing
        if any(name in log for name in group):
            missing += [name for name in group if name not in log]
    if missing:
        raise CarrotMavError(f"{log_path}:1: the header lacks column(s) {', '.join(missing)}")


def plot_log(log_path: str | Path, png_path: str | Path) -> Path:
    """Draw a flight log's track against its legs; returns the PNG's path."""
    from carrot_mav.files.plots import plot_track

    log = read_flight_log(log_path)
    _check_columns(log, log_path)
    shapes = shapes_from_log(log)
    trace = dict(log)
    trace["path_m"] = distance_to_path(log["north_m"], log["east_m"], shapes)
    profile = str(log["profile"][0]) if "profile" in log and len(log["profile"]) else ""
    try:
        return plot_track(trace, shapes, png_path, title=f"{Path(log_path).name} ({profile})")
    except OSError as exc:
        raise CarrotMavError(f"{png_path}: cannot write the plot: {exc.strerror or exc}") from None


def run(args: argparse.Namespace) -> int:
    """Plot the log and print the PNG's path. Exit 0."""
    sys.stdout.write(f"{plot_log(args.log, args.output)}\n")
    return 0
