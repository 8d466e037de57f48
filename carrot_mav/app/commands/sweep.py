"""``carrot-mav sweep MISSION|SUITE_DIR --param KEY=START:STOP:N ...``: every combination
of the carrot law's settings (x every wind case) flown at once by the vectorised engine.

KEY: a ``guidance.*`` setting (``_deg`` keys in degrees) or ``sequencer.turn_anticipation`` /
``sequencer.orbit_entry_anticipation``; the section may be left out. Values:
``START:STOP:N`` (N evenly spaced) or a comma list (``true,false``). Wind cases: the usual
``--wind-speed-m-s S --wind-from-deg D``, or ``--winds S@D,S@D,...``. The score of a setting is
its mean path RMS over the wind cases (and missions); the best settings are printed.
``--json``: ``{"params", "winds", "missions", "lanes", "lane_steps", "law_inputs", "best": {...},
"results": [{"settings", "path_rms_m_mean", "path_rms_m_max", "completed"}]}``; ``law_inputs``: what
the law was fed, from ``simulation.law_inputs`` (``estimated``: measured with noise, ``truth``),
one value per distinct setting among the missions' configs.
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys
import time
from pathlib import Path

import numpy as np

from carrot_mav.app.commands._common import UsageError, add_wind_args, wind_from_args
from carrot_mav.app.output import EXIT_OK
from carrot_mav.core.model import Wind
from carrot_mav.files.config import SCHEMA, load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import suite_files
from carrot_mav.lab.sweep import ENGINES, lanes_from, run_lanes

_SEQ_KEYS = ("turn_anticipation", "orbit_entry_anticipation")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` subcommand."""
    parser = subparsers.add_parser("sweep", help="sweep carrot settings over a mission (vectorised)")
    parser.add_argument("mission", help="mission file or a directory of mission files")
    parser.add_argument("--param", action="append", default=[], metavar="KEY=START:STOP:N",
                        help="a setting and its values (repeatable)")
    parser.add_argument("--config", help="YAML config for everything not swept")
    add_wind_args(parser)
    parser.add_argument("--winds", metavar="S@D,...", help="several wind cases (speed m/s @ from deg)")
    parser.add_argument("--top", type=int, default=5, help="settings listed (default 5)")
    parser.add_argument("--plot", metavar="PNG", help="heat map of the first two parameters")
    parser.add_argument("--engine", choices=ENGINES, default="auto",
                        help="numpy (the reference), numba (the 'fast' extra) or auto (numba when installed)")
    parser.add_argument("--workers", type=int, default=1, metavar="N",
                        help="processes (numpy) or threads (numba); results do not depend on it (default 1)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def parse_param(text: str) -> tuple[str, list]:
    """``--param KEY=START:STOP:N`` or ``KEY=a,b,c`` -> (full config key, its values), checked
    against the config schema; only guidance.* and the two anticipation switches sweep."""
    key, sep, spec = text.partition("=")
    if not sep:
        raise UsageError(f"--param {text!r}: expected KEY=START:STOP:N or KEY=a,b,c")
    key = key.strip()
    if "." not in key:
        key = ("sequencer." if key in _SEQ_KEYS else "guidance.") + key
    allowed = key.startswith("guidance.") or key in {f"sequencer.{k}" for k in _SEQ_KEYS}
    if key not in SCHEMA or not allowed or key == "guidance.law":
        raise UsageError(f"--param {key}: not a sweepable setting (guidance.* or sequencer.{'/'.join(_SEQ_KEYS)})")
    kind = SCHEMA[key].kind
    values: list[bool] | list[float]
    try:
        if kind is bool:
            values = [{"true": True, "false": False}[v.strip().lower()] for v in spec.split(",")]
        elif spec.count(":") == 2:
            start, stop, count = spec.split(":")
            values = [float(v) for v in np.linspace(float(start), float(stop), int(count))]
        else:
            values = [float(v) for v in spec.split(",")]
    except (KeyError, ValueError):
        raise UsageError(f"--param {text!r}: cannot read the values") from None
    if not values:
        raise UsageError(f"--param {text!r}: no values")
    return key, values


def parse_winds(args: argparse.Namespace) -> list[Wind]:
    """The wind cases: ``--winds S@D,...`` when given, else the one wind of the usual flags."""
    if not args.winds:
        return [Wind.from_meteo(*wind_from_args(args))]
    winds = []
    for case in args.winds.split(","):
        speed, _, direction = case.partition("@")
        try:
            s, d = float(speed), float(direction or 0.0)
        except ValueError:
            raise UsageError(f"--winds: cannot read {case!r} (expected S@D)") from None
        if not (0.0 <= s <= 60.0 and math.isfinite(d)):
            raise UsageError(f"--winds: {case!r} out of range")
        winds.append(Wind.from_meteo(s, math.radians(d)))
    return winds


def gain_overrides(settings: dict) -> dict:
    """Config-style settings -> lanes_from overrides (CarrotGains fields, radians)."""
    out = {}
    for key, value in settings.items():
        name = key.split(".")[1]
        if name.endswith("_deg"):
            name, value = name.removesuffix("_deg") + "_rad", math.radians(value)
        out[name] = value
    return out


def run(args: argparse.Namespace) -> int:
    """Fly every combination on every mission and wind; print the best settings. Exit 0."""
    params = [parse_param(p) for p in args.param]
    if not params:
        raise UsageError("give at least one --param")
    winds = parse_winds(args)
    if not 1 <= args.workers <= 64:
        raise UsageError(f"--workers: expected 1..64, got {args.workers}")
    target = Path(args.mission)
    files = suite_files(target) if target.is_dir() else [target]
    keys = [k for k, _ in params]
    combos = [dict(zip(keys, values)) for values in itertools.product(*(v for _, v in params))]
    out = {"params": {k: v for k, v in params}, **_sweep(args, files, combos, winds)}
    if args.plot and len(params) >= 2:
        _heat_map(params, combos, np.array([r["path_rms_m_mean"] for r in out.pop("_by_combo")]), args.plot)
        out["plot"] = args.plot
    out.pop("_by_combo", None)
    if args.json:
        args.json_out.emit(out)
    else:
        _print(out, args.top)
    return EXIT_OK


def _sweep(args: argparse.Namespace, files: list[Path], combos: list[dict], winds: list[Wind]) -> dict:
    """Fly the lanes of every mission; the summary (best first), with ``_by_combo`` in combo order."""
    scores = np.zeros((len(files), len(combos), len(winds)))
    completed = np.ones(len(combos), dtype=bool)
    lane_steps, started, law_inputs = 0, time.perf_counter(), set()
    for m_i, path in enumerate(files):
        mission = load_mission(path)
        config = load_config(args.config, mission.config_overrides, overrides_source=f"{path} config")
        law_inputs.add(config.simulation.law_inputs)
        lanes = lanes_from(config, [gain_overrides(c) for c in combos], winds)
        result = run_lanes(mission, config, lanes, progress=_progress(m_i, len(files), len(lanes)),
                           engine=args.engine, workers=args.workers)
        lane_steps += result.lane_steps
        rms = result.metrics["path_rms_m"].reshape(len(combos), len(winds))
        scores[m_i] = np.where(np.isnan(rms), np.inf, rms)
        completed &= result.metrics["completed"].reshape(len(combos), len(winds)).all(axis=1)
    sys.stderr.write("\n")
    elapsed = time.perf_counter() - started
    mean, worst = scores.mean(axis=(0, 2)), scores.max(axis=(0, 2))
    by_combo = [{"settings": combos[i], "path_rms_m_mean": float(mean[i]), "path_rms_m_max": float(worst[i]),
                 "completed": bool(completed[i])} for i in range(len(combos))]
    results = [by_combo[i] for i in np.argsort(mean)]
    return {"winds": [_wind(w) for w in winds],
            "missions": [str(f) for f in files], "lanes": len(combos) * len(winds) * len(files),
            "lane_steps": lane_steps, "law_inputs": sorted(law_inputs),
            "elapsed_s": elapsed, "lane_steps_per_s": lane_steps / max(elapsed, 1e-9),
            "best": results[0], "results": results, "_by_combo": by_combo,
            "adaptive_plan": False}  # the engine flies the fixed plan, never the adaptive law's estimates


def _wind(w: Wind) -> dict:
    return {"speed_m_s": w.speed_m_s, "north_m_s": w.north_m_s + 0.0, "east_m_s": w.east_m_s + 0.0}


def _progress(index: int, total: int, lanes: int):
    def show(fraction: float) -> None:
        done = (index + fraction) / total
        bar = "#" * int(30 * done)
        sys.stderr.write(f"\rsweep [{bar:<30}] {100 * done:5.1f}%  mission {index + 1}/{total}, {lanes} lanes")
        sys.stderr.flush()
    return show


def _print(out: dict, top: int) -> None:
    sys.stdout.write(f"{out['lanes']} lanes, {out['lane_steps']} lane-steps in {out['elapsed_s']:.1f} s "
                     f"({out['lane_steps_per_s'] / 1e6:.2f} M lane-steps/s)\n")
    sys.stdout.write(f"law inputs: {', '.join(out['law_inputs'])}\n")
    sys.stdout.write("best settings (mean path RMS over missions and winds; the fixed plan: the sweep does not\n"
                     "fly the adaptive law's airframe estimates, simulate and compare do):\n")
    for r in out["results"][:top]:
        settings = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in r["settings"].items())
        sys.stdout.write(f"  {r['path_rms_m_mean']:8.3f} m (worst {r['path_rms_m_max']:.3f})"
                         f"{'' if r['completed'] else ' NOT all completed'}  {settings}\n")


def _heat_map(params, combos, mean, path: str) -> None:
    from carrot_mav.files.plots import pyplot

    (kx, vx), (ky, vy) = params[0], params[1]
    grid = np.full((len(vy), len(vx)), np.inf)
    for combo, score in zip(combos, mean):
        i, j = vy.index(combo[ky]), vx.index(combo[kx])
        grid[i, j] = min(grid[i, j], score)  # best over the other parameters
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5.5))
    image = ax.imshow(np.where(np.isfinite(grid), grid, np.nan), origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(vx)), [f"{v:g}" if isinstance(v, float) else str(v) for v in vx], rotation=45)
    ax.set_yticks(range(len(vy)), [f"{v:g}" if isinstance(v, float) else str(v) for v in vy])
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    fig.colorbar(image, label="mean path RMS [m]")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
