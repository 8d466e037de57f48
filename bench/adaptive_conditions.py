"""Carrot / faithful L1 path RMS under the airframe conditions issue 13 found carrot losing in.

Each condition changes the default airframe (cruise 22 m/s, bank 45 deg, roll tau 0.5 s,
efficiency 1.0) in one way, or all at once ("all"), and is flown in calm air and in 8 m/s of
wind from 4 directions; "wind" flies 12 and 15 m/s from 8 directions (only where the wind is
below 95 % of the mission's slowest airspeed); "nominal" (only with ``--conditions nominal``)
is the default airframe in calm air and 8 m/s from 8 directions, README "Tuning"'s set.
``--extra-json`` is laid over the carrot law's config (L1 flies the condition as it is).
Prints one JSON line per suite: per condition and overall, mean / worst ratio and the
flights worse than 1.2 x and 1 x L1, with or without a waypoint skipped.

    python bench/adaptive_conditions.py missions/bench [--extra-json '{"adaptive": {"enabled": false}}']
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from suite_flights import merged, wind_flown

from carrot_mav.core.model import Wind
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import run_law, suite_files

CONDITIONS = {
    "nominal": {},
    "airspeed35": {"model": {"cruise_airspeed_m_s": 35.0}},
    "bank30": {"guidance": {"bank_limit_deg": 30.0}},
    "tau1.0": {"model": {"bank_tau_s": 1.0}},
    "eff0.74": {"model": {"turn_efficiency": 0.74}},
    "wind": {},
    "all": {"model": {"cruise_airspeed_m_s": 35.0, "bank_tau_s": 1.0, "turn_efficiency": 0.74},
            "guidance": {"bank_limit_deg": 30.0}},
}


def winds(condition: str) -> list[Wind]:
    """The winds a condition is flown in."""
    if condition == "wind":
        return [Wind.from_meteo(s, math.radians(d)) for s in (12.0, 15.0) for d in range(0, 360, 45)]
    if condition == "nominal":
        return [Wind()] + [Wind.from_meteo(8.0, math.radians(d)) for d in range(0, 360, 45)]
    return [Wind()] + [Wind.from_meteo(8.0, math.radians(d)) for d in (0, 90, 180, 270)]


def main() -> None:
    """Fly every mission of the suite under each condition with carrot and L1; print the JSON."""
    parser = argparse.ArgumentParser()
    parser.add_argument("suite")
    parser.add_argument("--extra-json", default="{}")
    parser.add_argument("--conditions", default=",".join(c for c in CONDITIONS if c != "nominal"))
    parser.add_argument("--detail", action="store_true")
    args = parser.parse_args()
    extra_carrot = json.loads(args.extra_json)
    out: dict = {"suite": args.suite, "conditions": {}}
    every: list[float] = []
    for name in args.conditions.split(","):
        cond = CONDITIONS[name]
        ratios, rows = [], []
        for path in suite_files(Path(args.suite)):
            mission = load_mission(path)
            cruise = cond.get("model", {}).get("cruise_airspeed_m_s", 22.0)
            for wind in winds(name):
                if not wind_flown(mission, wind, cruise):
                    continue
                l1, _ = run_law(mission, "l1", wind, extra=cond)
                carrot, _ = run_law(mission, "carrot", wind, extra=merged(cond, extra_carrot))
                ratio = carrot["path_rms_m"] / l1["path_rms_m"]
                ratios.append(ratio)
                rows.append({"mission": path.stem, "wind": [round(wind.north_m_s, 2), round(wind.east_m_s, 2)],
                             "ratio": round(ratio, 3), "carrot": round(carrot["path_rms_m"], 2),
                             "l1": round(l1["path_rms_m"], 2), "missed": carrot["waypoints_missed"],
                             "completed": carrot["completed"]})
        every += ratios
        entry = {"flights": len(ratios), "mean": round(sum(ratios) / len(ratios), 3),
                 "worst": round(max(ratios), 3), "over_1_2": sum(r > 1.2 for r in ratios),
                 "over_1": sum(r > 1.0 for r in ratios),
                 "missed": sum(bool(r["missed"]) for r in rows),
                 "not_completed": sum(not r["completed"] for r in rows)}
        if args.detail:
            entry["worst_rows"] = sorted(rows, key=lambda r: -r["ratio"])[:6]
        out["conditions"][name] = entry
        print(name, json.dumps(entry), file=sys.stderr)
    out["all_flights"] = {"flights": len(every), "mean": round(sum(every) / len(every), 3),
                          "worst": round(max(every), 3), "over_1_2": sum(r > 1.2 for r in every)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
