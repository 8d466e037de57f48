"""``carrot-mav download --connect URL -o FILE``: save the vehicle's mission to a file.

The format comes from the extension (.plan, .waypoints/.txt, .yaml/.yml); item 0 is
whatever the vehicle holds there (its home, on ArduPilot), or on PX4, which keeps no home
item, its HOME_POSITION (the items after it and the DO_JUMP targets numbered one up, as
the files number them). Exit 0 when saved, 1 when
the link times out, the vehicle refuses or holds no mission, 2 for a bad flag or
output name.

The vehicle's geofence and rally points (mission_type FENCE / RALLY) are read too and
written into a `.plan` as QGroundControl writes them (``fence_items`` / ``rally_items``: the
items read). A vehicle that cannot give them (it refuses the list, or does not answer) still
gets its mission saved, with a warning (``warnings``). A format that cannot hold them
(``.waypoints``, ``.txt``, our YAML) is written without them and a warning on stderr names
what was left out (``dropped``); the exit code does not change.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from carrot_mav.app.commands._connect import add_link_args, json_on_failure, vehicle_link
from carrot_mav.app.commands._fence import read_fence_and_rally, warn_dropped
from carrot_mav.app.output import EXIT_FAILED, EXIT_OK
from carrot_mav.core.errors import LinkTimeout, MissionFileError, ProtocolError
from carrot_mav.core.mission import Mission
from carrot_mav.files.mission_files import save_mission
from carrot_mav.mavlink.home import home_item
from carrot_mav.mavlink.mission_transfer import download_mission

EXTENSIONS = (".plan", ".waypoints", ".txt", ".yaml", ".yml")
READ_ATTEMPTS = 3


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``download`` subcommand."""
    parser = subparsers.add_parser("download", help="save the vehicle's mission to a file")
    parser.add_argument("-o", "--output", required=True, metavar="FILE",
                        help="where to write (.plan, .waypoints/.txt, .yaml)")
    add_link_args(parser, timeout_s=60.0)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Download the vehicle's mission and save it (exit codes in the module docstring)."""
    out = Path(args.output)
    if out.suffix.lower() not in EXTENSIONS:
        raise MissionFileError(f"unknown mission file extension (use {', '.join(EXTENSIONS)})", path=str(out))
    summary = {"ok": False, "file": str(out), "connect": args.connect, "items": 0, "vehicle": None, "error": None,
               "fence_items": None, "rally_items": None, "dropped": [], "warnings": []}
    with json_on_failure(args, summary), vehicle_link(args) as (link, vehicle, deadline):
        summary["vehicle"] = vehicle.as_dict()
        home = None if vehicle.has_home_item else _vehicle_home(link, deadline)
        items = _download(link, deadline, home)
        summary.update(items=len(items), link=link.stats.as_dict())
        if len(items) <= 1:
            return _no_mission(args, summary)
        fence, rally, fields = read_fence_and_rally(link, deadline - link.now())
        summary.update(fields, link=link.stats.as_dict())
        dropped = save_mission(Mission(items=tuple(items), source=args.connect, fence=fence, rally_points=rally), out)
        summary.update(ok=True, dropped=dropped)
    for warning in summary["warnings"]:
        sys.stderr.write(f"carrot-mav download: warning: {warning}\n")
    warn_dropped(str(out), summary["dropped"])
    if args.json:
        args.json_out.emit(summary)
    else:
        sys.stdout.write(f"{out}: {len(items)} items from system {vehicle.system_id} "
                         f"({vehicle.autopilot.value}), item 0 = home; fence items: {summary['fence_items']}, "
                         f"rally points: {summary['rally_items']}\n")
    return EXIT_OK


def _no_mission(args: argparse.Namespace, summary: dict) -> int:
    """Nothing but (at most) home on the vehicle: nothing to save, the operation failed."""
    summary["error"] = "the vehicle holds no mission (nothing after home): no file written"
    if args.json:
        args.json_out.emit(summary)
    sys.stderr.write(f"carrot-mav download: error: {summary['error']}\n")
    return EXIT_FAILED


def _vehicle_home(link, deadline: float):
    """PX4 keeps no home item: its home (HOME_POSITION) goes in as the file's item 0."""
    home = home_item(link, timeout_s=max(0.5, min(3.0, deadline - link.now())))
    if home is None:
        raise ProtocolError("the vehicle sends no HOME_POSITION: the file's item 0 (home) cannot be written")
    return home


def _download(link, deadline: float, home=None) -> list:
    """Up to READ_ATTEMPTS downloads within the deadline (a lossy link may need them); a vehicle
    without a home item (PX4) gets ``home`` put in as item 0."""
    for attempt in range(1, READ_ATTEMPTS + 1):
        try:
            return download_mission(link, timeout_s=max(0.0, deadline - link.now()), home_item=home)
        except (LinkTimeout, ProtocolError):
            if attempt == READ_ATTEMPTS or link.now() >= deadline:
                raise
    raise AssertionError("unreachable")
