"""Carrot / faithful L1 path RMS on a suite under named settings: README "Tuning"'s tables.

Each mission of the suite is flown in calm air and in 5 and 10 m/s of wind from 8 directions
(17 conditions; a wind at or above 95 % of the mission's slowest airspeed is skipped and
counted), once with L1 and once with carrot under every setting: a config override laid over
the defaults (``SETTINGS``; the law's inputs stay ``simulation.law_inputs``' default,
estimated). Per setting, over the flights: the ratio carrot / L1 of path RMS, mean / median /
worst, the flights worse than L1 and over 1.2 x L1, and the flights where carrot skipped a
waypoint (L1's count beside it). Flights run in ``--jobs`` worker processes (default 2).

    python bench/tuning_table.py [--suite missions/bench] [--settings NAME,...] [--markdown] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from suite_flights import wind_flown

from carrot_mav.core.model import Wind
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import run_law, suite_files

CRUISE_M_S = 22.0
"""The default airframe's cruise airspeed (model.cruise_airspeed_m_s), for the wind rule."""


def _gains(k1: float, lookahead_s: float) -> dict:
    """K1 and the lookahead time; the adaptive law's floor (lookahead_per_tau x tau) moved with
    it, so that the lookahead is ``lookahead_s`` at the nominal roll tau of 0.5 s."""
    return {"guidance": {"k1": k1, "lookahead_time_s": lookahead_s},
            "adaptive": {"lookahead_per_tau": lookahead_s / 0.5}}


def _lead(lead_s: float) -> dict:
    """The turn lead: the fixed plan's anticipation_lead_s and the adaptive law's
    lead_per_tau x tau, both ``lead_s`` at the nominal roll tau of 0.5 s."""
    return {"sequencer": {"anticipation_lead_s": lead_s}, "adaptive": {"lead_per_tau": lead_s / 0.5}}


SETTINGS: dict[str, tuple[str, dict]] = {
    "defaults": ("carrot", {}),
    "fixed plan": ("carrot", {"adaptive": {"enabled": False}}),
    "no turn_anticipation": ("carrot", {"sequencer": {"turn_anticipation": False}}),
    "no orbit_tangent": ("carrot", {"guidance": {"orbit_tangent": False}}),
    "no wind_rate_correction": ("carrot", {"guidance": {"wind_rate_correction": False}}),
    "no orbit_entry_anticipation": ("carrot", {"sequencer": {"orbit_entry_anticipation": False}}),
    "no loiter_exit_alignment": ("carrot", {"sequencer": {"loiter_exit_alignment": False}}),
    "no anticipation_wind": ("carrot", {"sequencer": {"anticipation_wind": False}}),
    "anticipation_max_turn_deg 175": ("carrot", {"sequencer": {"anticipation_max_turn_deg": 175.0}}),
    "no adaptive.reversal_upwind": ("carrot", {"adaptive": {"reversal_upwind": False}}),
    "min_ground_speed_m_s 0": ("carrot", {"guidance": {"min_ground_speed_m_s": 0.0}}),
    "lead 0 s": ("carrot", _lead(0.0)),
    "intercept cap 180": ("carrot", {"guidance": {"intercept_limit_deg": 180.0}}),
    "carrot-paper": ("carrot-paper", {}),
    **{f"k1 {k1} lookahead {t} s": ("carrot", _gains(k1, t))
       for k1 in (0.6, 0.8, 1.0, 1.4) for t in (1.2, 1.8, 2.5) if (k1, t) != (1.0, 1.8)},
    **{f"intercept cap {c}": ("carrot", {"guidance": {"intercept_limit_deg": float(c)}}) for c in (30, 45, 90)},
    **{f"lead {s} s": ("carrot", _lead(s)) for s in (0.25, 0.75)},
}
"""Setting name -> (law, config overrides laid over the defaults)."""


def winds() -> list[Wind]:
    """Calm air, then 5 and 10 m/s from 8 directions: the 17 conditions."""
    return [Wind()] + [Wind.from_meteo(s, math.radians(d)) for s in (5.0, 10.0) for d in range(0, 360, 45)]


def fly(task: tuple[str, str, int, str, dict]) -> tuple[str, str, int, float, bool]:
    """One flight (setting, mission path, wind index, law, overrides): its path RMS and whether
    a waypoint was skipped."""
    setting, path, wind_index, law, extra = task
    row, _ = run_law(load_mission(Path(path)), law, winds()[wind_index], extra=extra)
    return setting, path, wind_index, float(row["path_rms_m"]), bool(row["waypoints_missed"])


def flights(suite: Path) -> tuple[list[tuple[str, int]], int]:
    """The (mission path, wind index) pairs to fly and how many were skipped for wind."""
    pairs, skipped = [], 0
    for path in suite_files(suite):
        mission = load_mission(path)
        for i, wind in enumerate(winds()):
            if wind_flown(mission, wind, CRUISE_M_S):
                pairs.append((str(path), i))
            else:
                skipped += 1
    return pairs, skipped


def summary(ratios: list[float], skipped: list[bool], l1_skipped: list[bool]) -> dict[str, Any]:
    """One setting's figures over its flights."""
    return {"flights": len(ratios), "mean": round(statistics.fmean(ratios), 3),
            "median": round(statistics.median(ratios), 3), "worst": round(max(ratios), 3),
            "over_1": sum(r > 1.0 for r in ratios), "over_1_2": sum(r > 1.2 for r in ratios),
            "skipped_waypoint": sum(skipped), "l1_skipped_waypoint": sum(l1_skipped)}


def run(suite: Path, names: list[str], jobs: int) -> dict[str, Any]:
    """Fly L1 once and every named setting on every flight; the per-setting summaries."""
    pairs, skipped = flights(suite)
    tasks = [("l1", p, i, "l1", {}) for p, i in pairs]
    tasks += [(n, p, i, SETTINGS[n][0], SETTINGS[n][1]) for n in names for p, i in pairs]
    results: dict[tuple[str, str, int], tuple[float, bool]] = {}
    start = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(jobs) as pool:
        for setting, path, i, rms, missed in pool.imap_unordered(fly, tasks, chunksize=4):
            results[(setting, path, i)] = (rms, missed)
    out: dict[str, Any] = {"suite": str(suite), "flights": len(pairs), "skipped_wind": skipped,
                           "wall_s": round(time.perf_counter() - start, 1), "settings": {}}
    l1_missed = [results[("l1", p, i)][1] for p, i in pairs]
    for name in names:
        ratios = [results[(name, p, i)][0] / results[("l1", p, i)][0] for p, i in pairs]
        entry = summary(ratios, [results[(name, p, i)][1] for p, i in pairs], l1_missed)
        worst = sorted(zip(ratios, pairs), reverse=True)[:3]
        entry["worst_flights"] = [{"mission": Path(p).stem, "wind": _wind_name(i), "ratio": round(r, 3)}
                                  for r, (p, i) in worst]
        entry["law"], entry["overrides"] = SETTINGS[name]
        out["settings"][name] = entry
    return out


def _wind_name(index: int) -> str:
    """A wind of ``winds()`` as "calm" or "S from D"."""
    wind = winds()[index]
    if wind.speed_m_s == 0:
        return "calm"
    return f"{wind.speed_m_s:g} from {(index - 1) % 8 * 45}"


def markdown(out: dict[str, Any]) -> str:
    """The summaries as markdown table rows."""
    lines = ["| setting | mean | median | worst | worse than L1 | over 1.2 x | skipped a waypoint (L1) |",
             "|---|---|---|---|---|---|---|"]
    for name, e in out["settings"].items():
        lines.append(f"| {name} | {e['mean']:.3f} | {e['median']:.3f} | {e['worst']:.2f} | {e['over_1']} | "
                     f"{e['over_1_2']} | {e['skipped_waypoint']} ({e['l1_skipped_waypoint']}) |")
    return "\n".join(lines)


def main() -> None:
    """Parse the options, fly, print the JSON line and/or the markdown rows."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--suite", default="missions/bench")
    parser.add_argument("--settings", default=",".join(SETTINGS), help="comma-separated setting names")
    parser.add_argument("--jobs", type=int, default=2, choices=range(1, 5))
    parser.add_argument("--markdown", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    names = [n.strip() for n in args.settings.split(",") if n.strip()]
    unknown = [n for n in names if n not in SETTINGS]
    suite = Path(args.suite)
    if unknown or not names or not suite.is_dir():
        reason = f"unknown settings {unknown} (known: {', '.join(SETTINGS)})" if unknown or not names \
            else f"{suite}: not a directory"
        print(f"tuning_table: {reason}", file=sys.stderr)
        sys.exit(2)
    out = run(suite, names, args.jobs)
    print(f"{out['flights']} flights per setting, {out['skipped_wind']} skipped for wind, "
          f"{out['wall_s']} s", file=sys.stderr)
    if args.json or not args.markdown:
        print(json.dumps(out))
    if args.markdown:
        print(markdown(out))


if __name__ == "__main__":
    main()
