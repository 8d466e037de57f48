"""``carrot-mav grid [SUITE_DIR ...]``: the law against the faithful L1 over airframes and winds.

Cells (carrot_mav.lab.grid): cruise airspeed 12-35 m/s, bank limit 25-50 deg, roll time
constant 0.2-1.2 s, turn efficiency 0.7-1.0, wind 0-15 m/s from 8 directions (a cell is flown
only while the wind is below 0.9 x the slowest airspeed), on every mission of the suites
(default missions/bench, missions/holdout, missions/holdout2) and of the public corpus
(``--public DIR``, default ``$CARROT_MAV_CONFORMANCE_DIR`` when set). ``--sample N`` (default
300) flies a Latin hypercube of N cells from ``--seed``; ``--full`` the whole factorial.

``--turn-loop``: the law banks through the companion's turn-rate loop, as its attitude profile
does on ArduPlane (L1 never: ArduPlane's own L1 banks atan(u / g)).
``--json``: one object, ``{"mode", "seed", "law", "baseline", "turn_loop", "suites", "public", "law_inputs",
"noise", "jobs", "elapsed_s", "records", <carrot_mav.lab.grid_summary.summarize keys>}``;
``--records FILE`` writes one JSON line per flight. Exit 0 when every cell was flown, 1 when
some could not be (or, with ``--check``, when the acceptance test fails), 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from pathlib import Path

from carrot_mav.app.commands._common import UsageError
from carrot_mav.app.output import EXIT_FAILED, EXIT_OK
from carrot_mav.core.pilot import LAWS
from carrot_mav.files.config import load_config
from carrot_mav.lab import grid
from carrot_mav.lab.grid_summary import summarize
from carrot_mav.lab.sensors import SensorNoise

log = logging.getLogger("carrot_mav.lab.grid")
ROOT = Path(__file__).resolve().parents[3]
DEFAULT_SUITES = ("missions/bench", "missions/holdout", "missions/holdout2")
CORPUS_ENV = "CARROT_MAV_CONFORMANCE_DIR"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``grid`` subcommand."""
    parser = subparsers.add_parser("grid", help="the law against L1 over airframes and winds (evaluation grid)")
    parser.add_argument("suites", nargs="*", help=f"suite directories (default: {', '.join(DEFAULT_SUITES)})")
    parser.add_argument("--public", metavar="DIR", help=f"also every mission file below DIR (default ${CORPUS_ENV})")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--sample", type=int, metavar="N", help="fly a Latin hypercube sample of N cells (default 300)")
    mode.add_argument("--full", action="store_true", help="fly the whole factorial (tens of thousands of flights)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sample and of the sensor noise (default 0)")
    parser.add_argument("--jobs", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--law", default=grid.LAW, choices=[x for x in LAWS if x != grid.BASELINE],
                        help=f"the law under test (default {grid.LAW}); the baseline is l1")
    parser.add_argument("--turn-loop", action="store_true",
                        help="the law banks through the companion's turn-rate loop (its attitude profile), "
                             "which learns the turn efficiency; L1 turns as ArduPlane's, bank = atan(u / g)")
    parser.add_argument("--config", help="YAML config for every flight (e.g. the law's gains)")
    parser.add_argument("--records", metavar="FILE", help="write one JSON line per flight")
    parser.add_argument("--check", action="store_true", help="exit 1 unless issue 13's acceptance holds")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=run)


def _suites(args: argparse.Namespace) -> tuple[list[Path], Path | None]:
    dirs = [Path(s) for s in args.suites] or [ROOT / s for s in DEFAULT_SUITES]
    for d in dirs:
        if not d.is_dir():
            raise UsageError(f"{d}: not a directory of mission files")
    public_text = args.public if args.public is not None else os.environ.get(CORPUS_ENV, "").strip()
    public = Path(public_text).expanduser() if public_text else None
    if public is not None and not public.is_dir():
        raise UsageError(f"{public}: the public corpus is not a directory")
    return dirs, public


def _progress(started: float):
    last = [0.0]

    def report(done: int, total: int) -> None:
        now = time.monotonic()
        if done == total or now - last[0] >= 10.0:
            last[0] = now
            rate = done / max(now - started, 1e-9)
            sys.stderr.write(f"grid: {done}/{total} cells, {rate:.2f}/s, "
                             f"{(total - done) / max(rate, 1e-9):.0f} s to go\n")
    return report


def run(args: argparse.Namespace) -> int:
    """Fly the grid and report; 0 when every cell was flown (and, with --check, accepted)."""
    if args.sample is not None and args.sample < 1:
        raise UsageError(f"--sample must be >= 1, got {args.sample}")
    if not 1 <= args.jobs <= 64:
        raise UsageError(f"--jobs must be in [1, 64], got {args.jobs}")
    if args.seed < 0:
        raise UsageError(f"--seed must be >= 0, got {args.seed}")
    config = load_config(args.config)  # checked once, before any flight
    dirs, public = _suites(args)
    missions = grid.mission_sets(dirs, public)
    if not missions:
        raise UsageError("no mission files in the suites")
    cells = grid.full_cells(missions) if args.full else grid.sampled_cells(missions, args.sample or 300, args.seed)
    log.info("grid: %d cells over %d missions (%s), %d jobs", len(cells), len(missions),
             "full factorial" if args.full else "sample", args.jobs)
    started = time.monotonic()
    records, skipped = grid.run_cells(cells, config_path=args.config, law=args.law, turn_loop=args.turn_loop,
                                      jobs=args.jobs, progress=_progress(started))
    if args.records:
        _write_records(Path(args.records), records)
    out = {"mode": "full" if args.full else "sample", "seed": args.seed, "law": args.law, "baseline": grid.BASELINE,
           "turn_loop": args.turn_loop,
           "suites": [str(d) for d in dirs], "public": str(public) if public else None,
           "law_inputs": config.simulation.law_inputs,
           "noise": SensorNoise().as_dict() if config.simulation.law_inputs == "estimated" else None,
           "jobs": args.jobs, "elapsed_s": round(time.monotonic() - started, 1), "records": args.records,
           **summarize(records, cells=len(cells), skipped=len(skipped))}
    (args.json_out.emit if args.json else _print)(out)
    failed = out["errors"] > 0 or (args.check and not out["acceptance"]["met"])
    return EXIT_FAILED if failed else EXIT_OK


def _write_records(path: Path, records: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", encoding="utf-8") as f:
        for r in records:
            f.write(json.dumps(r, allow_nan=False) + "\n")


def _f(value, digits: int = 2) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def _line(label: str, s: dict) -> str:
    return (f"  {label:<22}{s['flights']:>6}{_f(s['ratio_mean']):>7}{_f(s['ratio_median']):>7}"
            f"{_f(s['ratio_max']):>7}{s['worse_than_l1']:>6}{s['over_1_2']:>6}{_f(s['ratio_legs_mean']):>7}"
            f"{s['law_diverged']:>7}/{s['l1_diverged']:<4}{s['law_missed']:>4}/{s['l1_missed']:<4}\n")


def _print(out: dict) -> None:
    w = sys.stdout.write
    w(f"grid ({out['mode']}, seed {out['seed']}): {out['flown']} flights of {out['cells']} cells, "
      f"{out['skipped_wind']} skipped (wind >= 0.9 x airspeed), {out['errors']} errors; law inputs "
      f"{out['law_inputs']}; {out['law']} / {out['baseline']} path RMS\n")
    w(f"  {'':<22}{'n':>6}{'mean':>7}{'median':>7}{'worst':>7}{'>1':>6}{'>1.2':>6}{'legs':>7}"
      f"{'  div law/l1':>12}{'skipped wp':>11}\n")
    w(_line("all", out["overall"]))
    for name, groups in out["by"].items():
        if name == "mission":
            continue
        w(f" by {name}\n")
        for label, s in groups.items():
            w(_line(label, s))
    w(" worst flights\n")
    for r in out["worst"]:
        w(f"  {_f(r['ratio'])}  {Path(r['mission']).name}  V {r['airspeed_m_s']:.1f}  bank {r['bank_deg']:.1f}  "
          f"tau {r['tau_s']:.2f}  eta {r['efficiency']:.2f}  wind {r['wind_m_s']:.1f}@{r['wind_from_deg']:g}  "
          f"(rms {_f(r['law_path_rms_m'])} vs {_f(r['l1_path_rms_m'])} m)\n")
    a = out["acceptance"]
    w(f" acceptance {'met' if a['met'] else 'NOT met'}: "
      + ", ".join(f"{k} {'yes' if v else 'no'}" for k, v in a.items() if k != "met") + "\n")
