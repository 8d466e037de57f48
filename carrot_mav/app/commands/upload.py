"""``carrot-mav upload --connect URL FILE``: upload a mission and verify it by read-back.

Exit 0 exactly when the vehicle ACKed the upload ACCEPTED and the mission read back
means the same (carrot_mav.mavlink.mission_compare: same commands and params; for items
with a location, positions within 1e-7 degrees, altitude and its reference, 6 and 3 as
one; no frame for commands without a location, which ArduPilot reads back in frame 0;
item 0 not compared on ArduPilot, which keeps its own home there); 1 when
the link times out, the vehicle rejects the mission or the read-back differs; 2 for a
bad file or flag. PX4 gets the mission without the file's home row (its item 0 is the first
mission item) and checks it only after ACKing it: its refusal (e.g. "Mission rejected:
Landing waypoint/pattern required." with MIS_TKO_LAND_REQ 2 and no landing) is reported
as the vehicle's text in ``refused``, exit 1.

A `.plan`'s geofence and rally points follow the mission (mission_type FENCE and RALLY, as
QGroundControl sends them; carrot_mav.mavlink.fence_transfer), each verified by read-back
too: ``fence_items`` / ``rally_items`` say how many items were sent (None: the file has
none, and the vehicle's own fence / rally points are left as they were). Exit 0 needs
every list sent to be accepted and read back the same; a vehicle without fence support
refuses the list ("vehicle rejected the fence upload: MAV_MISSION_UNSUPPORTED"), exit 1,
with the mission itself uploaded and verified. Nothing is sent after a mission that failed.
"""

from __future__ import annotations

import argparse
import sys

from carrot_mav.app.commands._connect import add_link_args, json_on_failure, vehicle_link
from carrot_mav.app.commands._fence import NOT_SENT, send_fence_and_rally, sent_text
from carrot_mav.app.commands._notes import mission_notes, warn_notes
from carrot_mav.app.output import EXIT_FAILED, EXIT_OK
from carrot_mav.files.mission_files import load_mission
from carrot_mav.mavlink.mission_transfer import upload_and_verify, vehicle_refusal


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``upload`` subcommand."""
    parser = subparsers.add_parser("upload", help="upload a mission file to the vehicle and verify it")
    parser.add_argument("file", help="mission file (.plan, QGC WPL .waypoints/.txt, .yaml)")
    add_link_args(parser, timeout_s=60.0)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Upload and verify the mission (exit codes in the module docstring)."""
    mission = load_mission(args.file)
    summary = {"ok": False, "file": args.file, "connect": args.connect, "items": len(mission.items),
               "accepted": False, "verified": False, "mismatches": [], "vehicle": None, "error": None,
               "refused": None, **NOT_SENT, "notes": warn_notes(args.file, mission_notes(mission))}
    with json_on_failure(args, summary), vehicle_link(args) as (link, vehicle, deadline):
        summary["vehicle"] = vehicle.as_dict()
        since = link.now()
        report = upload_and_verify(link, mission.items, keeps_home=vehicle.keeps_own_home,
                                   has_home_item=vehicle.has_home_item, timeout_s=max(0.0, deadline - link.now()))
        refused = None if vehicle.has_home_item or not report.accepted else vehicle_refusal(link, since)
        summary.update(ok=report.ok and refused is None, accepted=report.accepted, verified=report.verified,
                       mismatches=list(report.mismatches), read_attempts=report.read_attempts,
                       error=report.error, refused=refused, items=report.items)
        if report.ok:
            extras = send_fence_and_rally(link, mission, deadline - link.now())
            summary.update({key: extras[key] for key in NOT_SENT}, ok=summary["ok"] and extras["ok"],
                           mismatches=summary["mismatches"] + extras["mismatches"],
                           error=summary["error"] or extras["error"])
        summary["link"] = link.stats.as_dict()
    if args.json:
        args.json_out.emit(summary)
    else:
        _print_human(summary, vehicle.autopilot.value)
    return EXIT_OK if summary["ok"] else EXIT_FAILED


def _print_human(summary: dict, autopilot: str) -> None:
    where = f"system {summary['vehicle']['system_id']} ({autopilot})"
    if summary["ok"]:
        sys.stdout.write(f"{summary['file']}: {summary['items']} items uploaded to {where}, "
                         f"accepted and read back identical; {sent_text(summary)}\n")
        return
    if summary["refused"]:
        sys.stdout.write(f"{summary['file']}: {summary['items']} items uploaded to {where} and stored, but the "
                         f"vehicle refuses to fly them: {summary['refused']}\n")
        return
    sys.stdout.write(f"{summary['file']}: uploaded to {where} and accepted, but the read-back "
                     f"{'differs' if summary['mismatches'] else 'failed'}; {sent_text(summary)}\n")
    for line in summary["mismatches"] or [summary["error"]]:
        sys.stdout.write(f"  {line}\n")
