"""``carrot-mav compare MISSION|SUITE_DIR``: laws side by side, same model, wind and step.

``--json`` on a mission: ``{"mission", "wind", "results": [{"law", <summary keys>,
"corner_peaks_m", "corners", "corner_ratio_max", "effort"}, ...]}``. On a suite directory:
``{"suite", "wind", "laws", "missions": [<one mission object each>], "summary": {law: {...}}}``.
Exit 0 when every law completed every mission, 1 otherwise, 2 on bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from carrot_mav.app.commands._common import UsageError, add_wind_args, wind_from_args
from carrot_mav.app.commands._notes import mission_notes, warn_notes
from carrot_mav.app.output import EXIT_FAILED, EXIT_OK
from carrot_mav.core.mission import Mission
from carrot_mav.core.model import Wind
from carrot_mav.core.pilot import LAWS
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import compare_mission, suite_files, suite_summary

DEFAULT_LAWS = ("carrot", "carrot-paper", "l1")
"""Laws compared when --laws is not given (npfg is asked for by name)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``compare`` subcommand."""
    parser = subparsers.add_parser("compare", help="compare guidance laws on a mission or a suite directory")
    parser.add_argument("mission", help="mission file, or a directory of mission files (a suite)")
    parser.add_argument("--laws", default=",".join(DEFAULT_LAWS),
                        help=f"comma-separated laws from {', '.join(LAWS)} (default {','.join(DEFAULT_LAWS)}; "
                             "npfg = the stand-in for PX4's own mission mode)")
    parser.add_argument("--config", help="YAML config overriding the defaults (all laws)")
    add_wind_args(parser)
    parser.add_argument("--plot", metavar="PNG", help="tracks of every law (mission) or path RMS bars (suite)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def parse_laws(text: str) -> list[str]:
    """``--laws`` text -> the known law names it lists, in order, each once."""
    laws = [w.strip() for w in text.split(",") if w.strip()]
    unknown = [w for w in laws if w not in LAWS]
    if not laws or unknown:
        raise UsageError(f"--laws: unknown law(s) {', '.join(unknown) or '(none given)'}; known: {', '.join(LAWS)}")
    return list(dict.fromkeys(laws))


def run(args: argparse.Namespace) -> int:
    """Fly every law on the mission or on each file of the suite; 0 when all completed."""
    laws = parse_laws(args.laws)
    wind = Wind.from_meteo(*wind_from_args(args))
    target = Path(args.mission)
    if target.is_dir():
        files = suite_files(target)
        if not files:
            raise UsageError(f"{target}: no mission files in the directory")
        loaded = [_load(f, args.config) for f in files]  # every file checked before any is flown
        missions = [compare_mission(m, laws, wind, name=str(f), config_path=args.config)[0]
                    for f, m in zip(files, loaded)]
        out = {"suite": str(target), "wind": missions[0]["wind"], "laws": laws, "missions": missions,
               "summary": suite_summary(missions, laws)}
        if args.plot:
            _plot_suite(out, args.plot)
            out["plot"] = args.plot
        (args.json_out.emit if args.json else _print_suite)(out)
        ok = all(r["completed"] for m in missions for r in m["results"])
    else:
        mission = _load(target, args.config)
        out, sims = compare_mission(mission, laws, wind, name=str(target), config_path=args.config,
                                    keep_results=bool(args.plot))
        if args.plot:
            _plot_mission(out, sims, args.plot)
            out["plot"] = args.plot
        (args.json_out.emit if args.json else _print_mission)(out)
        ok = all(r["completed"] for r in out["results"])
    return EXIT_OK if ok else EXIT_FAILED


def _load(path: Path, config_path: str | None) -> Mission:
    """The mission, with its embedded config checked up front so that an error names the file."""
    mission = load_mission(path)
    load_config(config_path, mission.config_overrides, overrides_source=f"{path} config")
    warn_notes(str(path), mission_notes(mission))
    return mission


def _f(value, digits: int = 2) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


_HEADER = (f"  {'law':<13}{'done':>5}{'path_rms':>10}{'path_max':>10}{'xtrk_rms':>10}{'capture_s':>10}"
           f"{'corner/bound':>13}{'effort':>10}{'rms legs':>10}{'loiters':>9}{'end':>7}\n")


def _rows(out: dict) -> str:
    text = _HEADER
    for r in out["results"]:
        text += (f"  {r['law']:<13}{'yes' if r['completed'] else 'NO':>5}{_f(r['path_rms_m']):>10}"
                 f"{_f(r['path_max_m']):>10}{_f(r['xtrack_rms_m']):>10}{_f(r['capture_time_s'], 1):>10}"
                 f"{_f(r['corner_ratio_max']):>13}{_f(r['effort'], 0):>10}{_f(r.get('path_rms_legs_m')):>10}"
                 f"{_f(r.get('path_rms_loiters_m')):>9}{_f(r.get('path_rms_end_m')):>7}\n")
    return text


def _wind_text(wind: dict) -> str:
    return f"wind {wind['speed_m_s']:.1f} m/s from {wind['from_deg']:.0f} deg"


def _print_mission(out: dict) -> None:
    sys.stdout.write(f"{out['mission']}  ({_wind_text(out['wind'])})\n" + _rows(out))


def _print_suite(out: dict) -> None:
    sys.stdout.write(f"suite {out['suite']}  ({_wind_text(out['wind'])})\n")
    for m in out["missions"]:
        sys.stdout.write(f"{Path(m['mission']).name}\n" + _rows(m))
    sys.stdout.write("summary\n")
    for law, s in out["summary"].items():
        extra = ""
        if "path_rms_ratio_to_l1_mean" in s:
            extra = (f", path RMS / L1: mean {_f(s['path_rms_ratio_to_l1_mean'])}, "
                     f"worst {_f(s['path_rms_ratio_to_l1_max'])}")
        sys.stdout.write(f"  {law:<13} completed {s['completed']}/{s['missions']}, mean path RMS "
                         f"{_f(s['path_rms_m_mean'])} m, worst corner/bound {_f(s['corner_ratio_max'])}{extra}\n")
        sys.stdout.write(f"  {'':<13} by phase: {_phase_text(s.get('phases', {}))}\n")


def _phase_text(phases: dict) -> str:
    parts = []
    for name, p in phases.items():
        ratio = "" if "path_rms_ratio_to_l1_mean" not in p else (
            f" (/ L1 mean {_f(p['path_rms_ratio_to_l1_mean'])}, worst {_f(p['path_rms_ratio_to_l1_max'])})")
        parts.append(f"{name} {_f(p['path_rms_m_mean'])} m{ratio}")
    return "; ".join(parts)


def _plot_mission(out: dict, sims: list, path: str) -> None:
    from carrot_mav.core.metrics import planned_shapes
    from carrot_mav.files.plots import draw_shapes, pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 8))
    draw_shapes(ax, planned_shapes(sims[0].legs, extend_endless=False))
    for row, sim in zip(out["results"], sims):
        ax.plot(sim.trace["east_m"], sim.trace["north_m"], lw=1.2,
                label=f"{row['law']} (path RMS {_f(row['path_rms_m'])} m)")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{Path(out['mission']).name}: {_wind_text(out['wind'])}")
    _save(fig, plt, path)


def _plot_suite(out: dict, path: str) -> None:
    from carrot_mav.files.plots import pyplot

    plt = pyplot()
    names = [Path(m["mission"]).stem for m in out["missions"]]
    fig, ax = plt.subplots(figsize=(max(8, len(names) * 0.9), 5))
    width = 0.8 / len(out["laws"])
    for k, law in enumerate(out["laws"]):
        values = [next(r for r in m["results"] if r["law"] == law)["path_rms_m"] or 0.0 for m in out["missions"]]
        ax.bar([i + k * width for i in range(len(names))], values, width=width, label=law)
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(names))], names, rotation=30, ha="right")
    ax.set_ylabel("path RMS [m]")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend()
    ax.set_title(f"{out['suite']}: {_wind_text(out['wind'])}")
    _save(fig, plt, path)


def _save(fig, plt, path: str) -> None:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
