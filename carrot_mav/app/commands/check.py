"""``carrot-mav check MISSION``: validate a mission file, list its items and legs."""

from __future__ import annotations

import argparse
import math
import sys

from carrot_mav.files.config import load_config
from carrot_mav.core.geo import PointNE
from carrot_mav.files.mission_files import load_mission
from carrot_mav.core.legs import plan_legs
from carrot_mav.lab.simulate import mission_origin


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``check`` subcommand."""
    parser = subparsers.add_parser("check", help="validate a mission file and show the legs it makes")
    parser.add_argument("mission", help="mission file (.plan, QGC WPL .waypoints/.txt, .yaml)")
    parser.add_argument("--config", help="YAML config overriding the defaults")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Load and plan the mission; print its items and legs (or one JSON object). Exit 0."""
    mission = load_mission(args.mission)
    config = load_config(args.config, mission.config_overrides, overrides_source=f"{args.mission} config")
    origin = mission_origin(mission)
    start = mission.start
    start_point = PointNE(north_m=start.north_m if start else 0.0, east_m=start.east_m if start else 0.0)
    plan = plan_legs(mission, origin, config.sequencer_settings, start_point, 0.0)
    legs = plan.legs
    items = [
        {"seq": i.seq, "command": i.name, "frame": i.frame,
         "params": [None if math.isnan(p) else p for p in i.params],
         "lat_deg": i.lat_deg, "lon_deg": i.lon_deg, "alt_m": i.alt_m}
        for i in mission.items
    ]
    leg_rows = [_leg_row(leg) for leg in legs]
    notes = list(plan.notes)
    if args.json:
        args.json_out.emit({"mission": args.mission, "valid": True, "items": items, "legs": leg_rows,
                   "legs_total": len(legs), "legs_finite": plan.finite, "notes": notes,
                   "origin": {"lat_deg": origin.lat_deg, "lon_deg": origin.lon_deg, "alt_m": origin.alt_m}})
        return 0
    out = sys.stdout
    out.write(f"{args.mission}: {len(mission.items) - 1} items (+ home), {len(legs)} legs\n")
    for item in items:
        out.write(f"  item {item['seq']:3d} {item['command']:<22} frame {item['frame']:2d} "
                  f"{item['lat_deg']:.7f} {item['lon_deg']:.7f} {item['alt_m']:.1f}\n")
    for row in leg_rows:
        out.write(f"  leg {row['index']:3d} {row['kind']:<5} item {row['item_seq']:3d} {row['describe']}\n")
    for note in notes:
        out.write(f"  note: {note}\n")
    return 0


def _leg_row(leg) -> dict:
    if leg.line is not None:
        line = leg.line
        describe = (f"({line.start.north_m:.1f}, {line.start.east_m:.1f}) -> "
                    f"({line.end.north_m:.1f}, {line.end.east_m:.1f}) m, {line.length_m:.1f} m, "
                    f"alt {leg.alt_m:.1f} m")
    else:
        orbit = leg.orbit
        describe = (f"orbit ({orbit.centre.north_m:.1f}, {orbit.centre.east_m:.1f}) m, r {orbit.radius_m:.1f} m "
                    f"{'cw' if orbit.clockwise else 'ccw'}, exit {leg.exit} {leg.exit_value:g}, "
                    f"alt {leg.alt_m:.1f} m")
    return {"index": leg.index, "kind": leg.kind, "item_seq": leg.item_seq, "exit": leg.exit,
            "alt_m": leg.alt_m, "describe": describe}
