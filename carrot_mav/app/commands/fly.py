"""``carrot-mav fly``: fly a mission with the carrot chaser through a live autopilot."""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from dataclasses import replace
from pathlib import Path

from carrot_mav.app.commands._common import UsageError, print_summary
from carrot_mav.app.commands._fence import NOT_SENT, send_fence_and_rally, sent_text
from carrot_mav.app.commands._notes import companion_plan, mission_notes, summary_with_notes, warn_notes
from carrot_mav.app.companion import Companion
from carrot_mav.app.output import EXIT_FAILED, EXIT_OK, JsonOutput
from carrot_mav.app.profiles import resolve_profile
from carrot_mav.app.session import FlyOptions
from carrot_mav.core.errors import CarrotMavError, ProtocolError
from carrot_mav.core.mission import Mission
from carrot_mav.core.mission_ranges import flight_problems
from carrot_mav.core.pilot import LAWS
from carrot_mav.files.config import SCHEMA, Config, load_config

log = logging.getLogger("carrot_mav.fly")
UPLOAD_TIMEOUT_S = 60.0
"""Time allowed for the fence and rally upload of ``fly --upload`` (the mission's own is 60 s too)."""


def add_flight_args(parser: argparse.ArgumentParser) -> None:
    """Flags shared by ``fly`` and ``demo``."""
    parser.add_argument("--config", help="YAML config overriding the defaults")
    parser.add_argument("--output", choices=("auto", "yaw-rate", "attitude", "heading", "course"), default=None,
                        help="how commands reach the autopilot (default auto: ArduPilot -> attitude, "
                             "PX4 -> course, generic -> yaw-rate)")
    parser.add_argument("--law", choices=LAWS, default=None,
                        help=f"guidance law (default: config, {SCHEMA['guidance.law'].default}); "
                             "l1 = ArduPilot's L1 as a baseline")
    parser.add_argument("--max-jump-repeats", type=int, metavar="N",
                        help="follow DO_JUMP 'forever' only N times")
    parser.add_argument("--out", metavar="DIR", help="write flight.csv and flight.tlog (and track.png) here")
    parser.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    parser.add_argument("--on-exit", choices=("none", "loiter", "rtl"), default=None,
                        help="mode to hand back when the companion stops "
                             f"(default: config, {SCHEMA['companion.on_exit'].default})")
    parser.add_argument("--max-flight-s", type=float, metavar="S",
                        help="stop following after S wall seconds")
    parser.add_argument("--signing-key-file", metavar="F",
                        help="MAVLink 2 signing: file holding the passphrase (key = SHA-256 of it)")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``fly`` subcommand."""
    parser = subparsers.add_parser("fly", help="fly a mission through a live autopilot over MAVLink")
    parser.add_argument("--connect", required=True, metavar="URL",
                        help="pymavlink connection string, e.g. udpin:0.0.0.0:14550, tcp:HOST:5760, /dev/ttyACM0")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--mission", metavar="F", help="mission file to fly (.plan, .waypoints/.txt, .yaml)")
    source.add_argument("--vehicle-mission", action="store_true", help="fly the mission stored on the vehicle")
    parser.add_argument("--upload", action="store_true", help="upload --mission to the vehicle first (verified)")
    parser.add_argument("--take-control", action="store_true", help="ask the vehicle for GUIDED")
    parser.add_argument("--exit-on-complete", action="store_true",
                        help="stop when the mission is complete (default: keep orbiting the last point)")
    parser.add_argument("--resume-after-pilot", action="store_true",
                        help="resume following when GUIDED comes back after a pilot's mode change")
    parser.add_argument("--target-system", type=int, metavar="N",
                        help="the autopilot's system id (default: the first autopilot heard)")
    parser.add_argument("--target-component", type=int, metavar="N",
                        help="the autopilot's component id (default: any)")
    parser.add_argument("--source-system", type=int, default=255, metavar="N",
                        help="our MAVLink system id (default 255)")
    parser.add_argument("--source-component", type=int, metavar="N",
                        help="our MAVLink component id (default: config companion.component_id, 191, "
                             "an onboard computer's)")
    add_flight_args(parser)
    parser.set_defaults(func=run)


def flight_config(args: argparse.Namespace, mission: Mission | None) -> Config:
    """The config for a flight: defaults, ``--config``, the mission's own settings, then the
    flags; a real flight follows DO_JUMP as the file says unless ``--max-jump-repeats``."""
    overrides: dict = {}
    if getattr(args, "law", None):
        overrides.setdefault("guidance", {})["law"] = args.law
    if getattr(args, "output", None):
        overrides.setdefault("companion", {})["output"] = args.output
    if getattr(args, "on_exit", None):
        overrides.setdefault("companion", {})["on_exit"] = args.on_exit
    if getattr(args, "resume_after_pilot", False):
        overrides.setdefault("companion", {})["resume_after_pilot"] = True
    repeats = getattr(args, "max_jump_repeats", None)
    if repeats is not None:
        if repeats < 0:
            raise UsageError(f"--max-jump-repeats must be >= 0, got {repeats}")
        overrides.setdefault("sequencer", {})["max_jump_repeats"] = repeats
    else:
        overrides.setdefault("sequencer", {})["max_jump_repeats"] = None  # a real flight follows the file
    merged = {k: dict(v) for k, v in ((mission.config_overrides or {}) if mission else {}).items()}
    for section, values in overrides.items():
        merged.setdefault(section, {}).update(values)
    source = f"{mission.source} config and flags" if mission is not None else "flags"
    return load_config(args.config, merged, overrides_source=source)


def _terminate(signum, frame):
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    """Check the flags, fly the mission (or the vehicle's) and report; 0 when completed."""
    from carrot_mav.files.mission_files import load_mission
    from carrot_mav.mavlink.endpoints import signing_key_from_file

    if args.upload and not args.mission:
        raise UsageError("--upload needs --mission")
    if args.max_flight_s is not None and not args.max_flight_s > 0:
        raise UsageError(f"--max-flight-s must be > 0, got {args.max_flight_s}")
    mission = load_mission(args.mission) if args.mission else None
    config = flight_config(args, mission)
    notes = announce_notes(args.mission, mission, config)
    key = signing_key_from_file(args.signing_key_file) if args.signing_key_file else None
    out_dir = Path(args.out) if args.out else None
    options = FlyOptions(output=config.companion.output, take_control=args.take_control,
                         exit_on_complete=args.exit_on_complete, on_exit=config.companion.on_exit,
                         resume_after_pilot=config.companion.resume_after_pilot,
                         max_flight_s=args.max_flight_s, out_dir=out_dir,
                         status_line=sys.stderr.isatty() and not args.json)
    ids = link_ids(args, config)
    summary = summary_with_notes(
        fly_session(args.connect, mission, config, options, upload=args.upload, signing_key=key, ids=ids), notes)
    return report(summary, args.json_out if args.json else None, out_dir, args.mission or "vehicle mission")


def announce_notes(source: str | None, mission: Mission | None, config: Config) -> list[str]:
    """What ``check`` would note of the file's mission (the loader's and the companion's
    planner's notes), logged as warnings; [] for the vehicle's mission."""
    if mission is None or source is None:
        return []
    return warn_notes(source, mission_notes(mission, companion_plan(mission, config).notes))


def link_ids(args: argparse.Namespace, config: Config) -> dict:
    """``Link.connect``'s source and target ids from the flags (checked: exit 2 when out of range)."""
    ids = {"source_system": getattr(args, "source_system", 255),
           "source_component": getattr(args, "source_component", None) or config.companion.component_id,
           "target_system": getattr(args, "target_system", None),
           "target_component": getattr(args, "target_component", None)}
    for name, value in ids.items():
        low = 1 if name.endswith("system") else 0
        if value is not None and not low <= value <= 255:
            raise UsageError(f"--{name.replace('_', '-')} must be in [{low}, 255], got {value}")
    return ids


def fly_session(url: str, mission: Mission | None, config: Config, options: FlyOptions, *, upload: bool,
                signing_key: bytes | None = None, ids: dict | None = None) -> dict:
    """Connect, (upload), fly, hand back; the summary. ``mission`` None = the vehicle's."""
    from carrot_mav.app.profiles import check_altitude_references
    from carrot_mav.app.vehicle_limits import with_vehicle_bank_limit
    from carrot_mav.mavlink.link import Link

    if upload and mission is None:  # ``run`` refuses it first (--upload needs --mission)
        raise ValueError("fly_session: upload needs a mission")
    out_dir = options.out_dir
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    previous = signal.signal(signal.SIGTERM, _terminate)
    # SIGINT too, explicitly: a process started in the background by a script inherits SIGINT
    # ignored (POSIX), and Python then leaves it ignored: Ctrl-C or `kill -INT` would not stop it.
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    ids = ids if ids is not None else {"source_component": config.companion.component_id}
    link = Link.connect(url, **ids, signing_key=signing_key,
                        heartbeat_timeout_s=3.0,
                        tlog_path=out_dir / "flight.tlog" if out_dir is not None else None)
    try:
        vehicle = link.wait_heartbeat(config.companion.heartbeat_timeout_s)
        log.info("autopilot %s, vehicle type %d, system %d", vehicle.autopilot.value, vehicle.mav_type,
                 vehicle.system_id)
        profile = resolve_profile(options.output, vehicle)[0]  # one it cannot fly: exit 2 before any upload
        if mission is not None:  # nor one that cannot carry the mission's altitude references
            check_altitude_references(profile, mission)
        sent = dict(NOT_SENT)
        if upload and mission is not None:  # not None: refused above
            sent = _upload(link, vehicle, mission)
        resync = "upload" if upload else "check" if mission is None else "none"
        held = mission is None
        if mission is None:
            mission = _vehicle_mission(link, vehicle, config.sequencer_settings.loiter_radius_m)
        config, limits, limit_notes = with_vehicle_bank_limit(link, vehicle, config)
        companion = Companion(link, mission, config, replace(options, resync=resync))
        summary = summary_with_notes({**_fly(companion, vehicle, out_dir), **sent, **limits}, limit_notes)
        if held:  # what was made of the vehicle's stored forms (app/stored_forms.py)
            summary = summary_with_notes(summary, mission.notes)
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
        link.close()
    summary["tlog"] = str(out_dir / "flight.tlog") if out_dir is not None else None
    return summary


def _upload(link, vehicle, mission: Mission) -> dict:
    """Upload and verify (PX4: without the home row); PX4's refusal to fly it itself (e.g.
    no landing, MIS_TKO_LAND_REQ) is a warning: the companion flies it in OFFBOARD. Then the
    file's fence and rally points (when it has them), verified too; the summary fields
    (``carrot_mav.app.commands._fence``)."""
    from carrot_mav.mavlink.mission_transfer import upload_and_verify, vehicle_refusal

    since = link.now()
    result = upload_and_verify(link, mission.items, keeps_home=vehicle.keeps_own_home,
                               has_home_item=vehicle.has_home_item)
    if not result.ok:
        raise ProtocolError(f"upload not verified: {result.error or '; '.join(result.mismatches)}")
    log.info("mission uploaded and verified (%d items)", result.items)
    refusal = None if vehicle.has_home_item else vehicle_refusal(link, since)
    if refusal is not None:
        log.warning("the vehicle holds the mission but will not fly it in its own mission mode (%s); "
                    "the companion flies it", refusal)
    sent = send_fence_and_rally(link, mission, UPLOAD_TIMEOUT_S)
    if not sent["ok"]:
        raise ProtocolError(f"fence / rally points not verified: {sent['error'] or '; '.join(sent['mismatches'])}")
    log.info("%s", sent_text(sent))
    return {key: sent[key] for key in NOT_SENT}


def _vehicle_mission(link, vehicle, default_radius_m: float) -> Mission:
    """The vehicle's mission, home-first (PX4: its home put in as item 0), as the vehicle
    flies it (``carrot_mav.app.stored_forms``: ``default_radius_m`` when it gives no WP_LOITER_RAD)."""
    from carrot_mav.app.stored_forms import as_vehicle_flies
    from carrot_mav.mavlink.home import home_item
    from carrot_mav.mavlink.mission_transfer import download_mission

    home = None
    if not vehicle.has_home_item:
        home = home_item(link)
        if home is None:
            raise ProtocolError("the vehicle reports no home: cannot number its mission (PX4 has no home item)")
    items = download_mission(link, home_item=home)
    problems = flight_problems(items)
    if problems:
        raise ProtocolError(f"the vehicle's mission cannot be flown ({len(problems)} bad item(s)): "
                            f"{problems[0]}; nothing was sent, control not taken")
    log.info("flying the vehicle's mission (%d items)", len(items))
    mission = Mission(items=tuple(item.with_seq(i) for i, item in enumerate(items)), source="vehicle")
    return as_vehicle_flies(link, vehicle, mission, default_radius_m)


def _fly(companion: Companion, vehicle, out_dir: Path | None) -> dict:
    error = None
    try:
        companion.prepare(vehicle)
        companion.wait_guided()
        companion.follow(out_dir / "flight.csv" if out_dir is not None else None)
    except KeyboardInterrupt:
        companion.record.stop_reason = "interrupted"
        log.info("interrupted: no more setpoints")
    except Exception as exc:  # noqa: BLE001 - once GUIDED is taken, nothing escapes without the hand-back
        if not companion.control_taken:
            raise
        log.exception("internal error after taking control: no more setpoints, handing back")
        companion.record.stop_reason = "internal-error"
        error = f"{type(exc).__name__}: {exc}"
    if companion.options.status_line:
        sys.stderr.write("\n")
    companion.hand_back()
    summary = companion.summary()
    if error is not None:
        summary["error"] = error
    return summary


def report(summary: dict, json_out: JsonOutput | None, out_dir: Path | None, mission_name: str) -> int:
    """Plot (when there is an out dir), print the summary (as JSON through ``json_out`` when
    given, else as text), and give the exit code."""
    if out_dir is not None and summary.get("log_csv"):
        try:
            from carrot_mav.app.commands.plot import plot_log

            summary["plot"] = str(plot_log(summary["log_csv"], out_dir / "track.png"))
        except CarrotMavError as exc:  # a plot must never lose a flight's summary
            log.warning("no plot: %s", exc)
    if json_out is not None:
        json_out.emit(summary)
    else:
        print_summary({"mission": mission_name, **summary})
        sys.stdout.write(f"  profile: {summary['profile']}  paused {summary['paused_s']:.1f} s  "
                         f"stop: {summary['stop_reason']}\n")
        if summary.get("fence_items") is not None or summary.get("rally_items") is not None:
            sys.stdout.write(f"  {sent_text(summary)}\n")
    if summary.get("stop_reason") == "internal-error":
        return EXIT_FAILED
    return EXIT_OK if summary["completed"] else EXIT_FAILED
