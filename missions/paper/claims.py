"""Check the paper's claims with a correct implementation; prints the tables in README.md.

Run: python missions/paper/claims.py   (a few seconds; simulated time only)
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.simulate import simulate

HERE = Path(__file__).resolve().parent


def run(name: str, **overrides):
    mission = load_mission(HERE / f"{name}.yaml")
    merged = copy.deepcopy(mission.config_overrides or {})
    for section, values in overrides.items():
        merged.setdefault(section, {}).update(values)
    return simulate(mission, load_config(None, merged))


def settle_s(result, tolerance_m: float = 0.2) -> float | None:
    """Time after which |e| stays below the tolerance (None: never within the run)."""
    e = np.abs(result.trace["xtrack_m"])
    t = result.trace["time_s"]
    bad = np.flatnonzero(e >= tolerance_m)
    if bad.size == 0:
        return 0.0
    return None if bad[-1] == len(e) - 1 else float(t[bad[-1] + 1])


def row(label: str, result) -> str:
    s = result.summary
    tail = np.abs(result.trace["xtrack_m"][-200:]).max()
    settle = settle_s(result)
    settle_text = 'never' if settle is None else f'{settle:.2f}'
    return (f"| {label} | {settle_text} | {s['final_xtrack_m']:.3g} | "
            f"{tail:.3g} | {s['xtrack_max_m']:.2f} |")


def main() -> None:
    header = ("| case | settles (|e| < 0.2 m) after [s] | final e [m] | max |e| last 10 s [m] "
              "| max |e| after capture [m] |\n|---|---|---|---|---|")
    print("## The four figures\n")
    print(header)
    for name in ("fig1", "fig2", "fig3", "fig4"):
        print(row(name, run(name)))
    print("\n## Lookahead delta (fig3 geometry, K = 3.5)\n")
    print(header)
    for delta in (1.0, 5.0, 20.0, 50.0, 100.0):
        print(row(f"delta = {delta:g} m", run("fig3", guidance={"lookahead_m": delta})))
    print("\n## Large K (fig3 geometry, delta = 5 m)\n")
    print(header)
    for tau, dt in ((0.0, 0.05), (0.0, 0.01), (0.5, 0.05)):
        for k in (3.5, 10.0, 30.0, 45.0, 100.0):
            label = f"K = {k:g}, bank lag {tau:g} s, dt {dt:g} s"
            print(row(label, run("fig3", guidance={"k1": k}, model={"bank_tau_s": tau}, simulation={"dt_s": dt})))
    print("\n## Extended law K2 (fig3 geometry, K1 = 0.5)\n")
    print(header)
    for k2 in (0.0, 0.01, 0.05, 0.2, 1.0, 35.0):
        print(row(f"K1 = 0.5, K2 = {k2:g}", run("fig4", guidance={"k2": k2})))


if __name__ == "__main__":
    main()
