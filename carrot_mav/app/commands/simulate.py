"""``carrot-mav simulate MISSION``: fly a mission offline (no MAVLink) and report."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from carrot_mav.app.commands._common import UsageError, add_wind_args, print_summary, wind_from_args
from carrot_mav.app.commands._notes import mission_notes, summary_with_notes, warn_notes
from carrot_mav.app.output import EXIT_FAILED, EXIT_OK
from carrot_mav.core.metrics import planned_shapes
from carrot_mav.core.model import Wind
from carrot_mav.core.pilot import LAWS
from carrot_mav.files.config import SCHEMA, load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.simulate import simulate, write_log

log = logging.getLogger("carrot_mav.lab.simulate")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` subcommand."""
    parser = subparsers.add_parser("simulate", help="fly a mission offline on the point-mass model")
    parser.add_argument("mission", help="mission file (.plan, QGC WPL .waypoints/.txt, .yaml)")
    parser.add_argument("--config", help="YAML config overriding the defaults")
    parser.add_argument("--law", choices=LAWS, help="guidance law (default: config)")
    add_wind_args(parser)
    parser.add_argument("--max-jump-repeats", type=int, metavar="N",
                        help="follow DO_JUMP 'forever' N times "
                             f"(default: config, {SCHEMA['sequencer.max_jump_repeats'].default})")
    parser.add_argument("--plot", metavar="PNG", help="write the track and cross-track plot")
    parser.add_argument("--csv", metavar="F", help="write one row per control step")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Simulate the mission with the flags' overrides; 0 when it completed."""
    wind = Wind.from_meteo(*wind_from_args(args))
    mission = load_mission(args.mission)
    overrides: dict = {}
    if args.law:
        overrides.setdefault("guidance", {})["law"] = args.law
    if args.max_jump_repeats is not None:
        if args.max_jump_repeats < 0:
            raise UsageError(f"--max-jump-repeats must be >= 0, got {args.max_jump_repeats}")
        overrides.setdefault("sequencer", {})["max_jump_repeats"] = args.max_jump_repeats
    config = load_config(args.config, _deep_merge(mission.config_overrides or {}, overrides),
                         overrides_source=f"{args.mission} config")
    result = simulate(mission, config, wind)
    summary = {"mission": args.mission, **result.summary}
    if args.csv:
        write_log(result, args.csv)
        summary["csv"] = args.csv
    if args.plot:
        from carrot_mav.files.plots import plot_track

        title = f"{Path(args.mission).name}: {config.guidance.law}"
        plot_track(result.trace, planned_shapes(result.legs, extend_endless=False), args.plot, title=title)
        summary["plot"] = args.plot
    summary_with_notes(summary, warn_notes(args.mission, mission_notes(mission, result.notes)))
    if args.json:
        args.json_out.emit(summary)
    else:
        print_summary(summary)
    return EXIT_OK if summary["completed"] else EXIT_FAILED


def _deep_merge(base: dict, extra: dict) -> dict:
    merged = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for section, values in extra.items():
        merged.setdefault(section, {})
        merged[section].update(values)
    return merged
