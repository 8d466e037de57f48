"""``carrot-mav check MISSION``: validate a mission file, list its items and legs.

Each item shows its altitude reference (``home``, ``amsl`` or ``terrain``; none for an
item without a position); terrain-relative items are flagged: the companion sends them to
the autopilot above terrain (the yaw-rate profile refuses them), but its own sums and the
offline simulation take the ground as flat at home's height. The notes say what the loader
settled (a value not given, rows renumbered) and what the sequencer passes over or hands
over; ``unsupported`` lists the items the companion neither flies nor executes (an
autopilot in GUIDED would not run them either); the warnings say where a leg leaves an
inclusion fence or enters an exclusion one (a `.plan` geoFence).
"""

from __future__ import annotations

import argparse
import math
import sys

from carrot_mav.app.commands._notes import companion_plan, mission_notes
from carrot_mav.core.actions import unsupported_items
from carrot_mav.core.fence import leg_breaches, zones_on_plane
from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import TERRAIN_FRAMES, Mission, altitude_reference
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_common import has_location
from carrot_mav.files.mission_files import load_mission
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
    plan = companion_plan(mission, config)  # the companion's legs: it hands the landing to the autopilot
    legs = plan.legs
    items = [_item_row(item) for item in mission.items]
    leg_rows = [_leg_row(leg) for leg in legs]
    notes = mission_notes(mission, plan.notes)
    warnings = _terrain_warnings(mission) + _fence_warnings(mission, origin, legs)
    if args.json:
        args.json_out.emit({"mission": args.mission, "valid": True, "items": items, "legs": leg_rows,
                   "legs_total": len(legs), "legs_finite": plan.finite, "notes": notes, "warnings": warnings,
                   "fence": _fence_summary(mission), "rally_points": len(mission.rally_points),
                   "unsupported": [{"seq": i.seq, "command": i.name} for i in unsupported_items(mission)],
                   "origin": {"lat_deg": origin.lat_deg, "lon_deg": origin.lon_deg, "alt_m": origin.alt_m}})
        return 0
    out = sys.stdout
    out.write(f"{args.mission}: {len(mission.items) - 1} items (+ home), {len(legs)} legs\n")
    for item in items:
        out.write(f"  item {item['seq']:3d} {item['command']:<22} frame {item['frame']:2d} "
                  f"{_text(item['lat_deg'], 7)} {_text(item['lon_deg'], 7)} {_text(item['alt_m'], 1)}"
                  f"{' ' + _REF_TEXT[item['alt_ref']] if item['alt_ref'] else ''}\n")
    for row in leg_rows:
        out.write(f"  leg {row['index']:3d} {row['kind']:<5} item {row['item_seq']:3d} {row['describe']}\n")
    fence = _fence_summary(mission)
    if fence["polygons"] or fence["circles"] or mission.rally_points:
        out.write(f"  fence: {fence['polygons']} polygons, {fence['circles']} circles; "
                  f"{len(mission.rally_points)} rally points\n")
    for note in notes:
        out.write(f"  note: {note}\n")
    for refused in unsupported_items(mission):
        out.write(f"  unsupported: item {refused.seq} {refused.name}\n")
    for warning in warnings:
        out.write(f"  warning: {warning}\n")
    return 0


_REF_TEXT = {"home": "m above home", "amsl": "m AMSL", "terrain": "m above terrain (!)"}


def _number(value: float) -> float | None:
    return None if math.isnan(value) else value


def _text(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _item_row(item) -> dict:
    """One item for the output; ``alt_ref`` only for an item with a position."""
    return {"seq": item.seq, "command": item.name, "frame": item.frame,
            "params": [_number(p) for p in item.params],
            "lat_deg": _number(item.lat_deg), "lon_deg": _number(item.lon_deg), "alt_m": _number(item.alt_m),
            "alt_ref": altitude_reference(item.frame) if has_location(item) else None}


def _terrain_warnings(mission: Mission) -> list[str]:
    return [f"item {item.seq} {item.name}: altitude {item.alt_m:g} m is above terrain (frame {item.frame}); "
            "the companion sends it to the autopilot above terrain (SET_POSITION_TARGET_GLOBAL_INT frame 11; "
            "not with --output yaw-rate, which refuses it); the simulation takes the ground as flat at home"
            for item in mission.items[1:] if item.frame in TERRAIN_FRAMES and has_location(item)]


def _fence_warnings(mission: Mission, origin: GeoPoint, legs) -> list[str]:
    if mission.fence is None:
        return []
    zones = zones_on_plane(mission.fence, origin)
    return [f"leg {leg.index} ({leg.kind} to item {leg.item_seq}) "
            f"{'leaves' if zone.inclusion else 'enters'} the {zone.label} of the geofence"
            for leg, zone in leg_breaches(zones, legs)]


def _fence_summary(mission: Mission) -> dict:
    fence = mission.fence
    return {"polygons": len(fence.polygons) if fence else 0, "circles": len(fence.circles) if fence else 0,
            "breach_return": fence is not None and fence.breach_return is not None}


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
