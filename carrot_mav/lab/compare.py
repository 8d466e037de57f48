"""Laws side by side on one mission or a suite: same model, wind and time step for all.

Laws: ``carrot`` (our defaults), ``carrot-paper`` (the paper's gains, delta 5 m, K 0.5,
no anticipation, no intercept cap, no feed-forward) and ``l1`` (ArduPilot's L1 with its
waypoint switching). Each result carries the simulate summary keys (DESIGN.md) plus:

- ``corner_peaks_m``: for each corner between two line legs (turn > 5 degrees), the peak
  distance to the planned path while on those two legs and within a window of the vertex;
- ``corners``: per corner ``{leg, turn_deg, peak_m, bound_m, ratio}`` with the fillet bound
  ``r (1 - cos(turn / 2))``, ``r = Vg^2 / (g tan(bank limit))``, Vg the largest ground
  speed in the window (the tightest circle the aircraft can fly all the way round);
- ``corner_ratio_max``; ``capture_time_s``; ``effort`` = integral of u^2 [m^2/s^3];
- ``phases``: per phase (carrot_mav.lab.phases: ``legs``, ``loiters``, ``end``)
  ``{path_rms_m, path_max_m, time_s, sq_share}``, and ``path_rms_legs_m``,
  ``path_rms_loiters_m``, ``path_rms_end_m`` (None for a phase not flown).

The law in every flight works from noisy measurements and the estimated wind
(``simulation.law_inputs: estimated``, the default; carrot_mav.lab.simulate), every law with
the same sensor seed; ``truth`` feeds it the model's exact state and wind.
Every flight ends as the lab's config says (``simulation.end_of_mission``, default "rtl":
ArduPlane's RTL home and its loiter), and the whole-flight figures include that end.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2
from carrot_mav.core.mission import Mission
from carrot_mav.core.model import ModelParams, Wind
from carrot_mav.core.pilot import LAWS
from carrot_mav.files.config import Config, load_config
from carrot_mav.lab.phases import PHASES, phase_metrics
from carrot_mav.lab.simulate import SimResult, simulate

PAPER_GAINS = {"lookahead_m": 5.0, "k1": 0.5, "k2": 0.0}
MIN_CORNER_RAD = math.radians(5.0)
_SUMMARY_DROP = ("notes", "wind", "law")


def law_overrides(law: str, base: dict | None = None) -> dict:
    """The mission's config overrides with the law's own settings laid over them."""
    if law not in LAWS:
        raise ValueError(f"unknown law {law!r} (known: {', '.join(LAWS)})")
    merged = copy.deepcopy(base or {})
    guidance = merged.setdefault("guidance", {})
    guidance["law"] = law
    if law == "carrot-paper":
        guidance.update(PAPER_GAINS)
    return merged


def law_config(mission: Mission, law: str, config_path: str | Path | None = None,
               extra: dict | None = None, source: str = "mission config") -> Config:
    """The config for flying ``mission`` with ``law``: defaults, ``config_path``, the mission's
    own settings, ``extra`` (section -> values), then the law's fixed settings."""
    overrides = copy.deepcopy(mission.config_overrides or {})
    for section, values in (extra or {}).items():
        overrides.setdefault(section, {}).update(values)
    return load_config(config_path, law_overrides(law, overrides), overrides_source=source)


def corner_metrics(result: SimResult, bank_limit_rad: float) -> list[dict[str, float]]:
    """Peak distance to the path at each line-line corner and its fillet-bound ratio."""
    trace = result.trace
    legs = result.legs
    corners: list[dict[str, float]] = []
    leg_index = trace["leg"]
    accel = GRAVITY_M_S2 * math.tan(bank_limit_rad)
    for i in range(len(legs) - 1):
        first, second = legs[i], legs[i + 1]
        if second.end:
            continue  # the corner into the end-of-mission RTL is the end phase's, not the mission's
        if first.line is None or second.line is None or first.line.length_m < 1e-6 or second.line.length_m < 1e-6:
            continue
        turn = abs(wrap_pi(second.line.bearing_rad - first.line.bearing_rad))
        if turn < MIN_CORNER_RAD:
            continue
        on_legs = (leg_index == first.index) | (leg_index == second.index)
        if not np.any(on_legs):
            continue
        vertex = first.line.end
        speed_max = float(np.max(trace["ground_speed_m_s"][on_legs]))
        radius = speed_max * speed_max / accel
        window = 4.0 * radius + 50.0
        near = on_legs & (np.hypot(trace["north_m"] - vertex.north_m, trace["east_m"] - vertex.east_m) <= window)
        if not np.any(near):
            continue
        peak = float(np.max(trace["path_m"][near]))
        bound = radius * (1.0 - math.cos(turn / 2.0))
        corners.append({"leg": first.index, "turn_deg": round(math.degrees(turn), 3), "peak_m": peak,
                        "bound_m": bound, "ratio": peak / bound if bound > 0 else math.inf})
    return corners


def run_law(mission: Mission, law: str, wind: Wind, *, config_path: str | Path | None = None,
            extra: dict | None = None, airframe: ModelParams | None = None,
            turn_loop: bool = False) -> tuple[dict[str, Any], SimResult]:
    """One law on one mission: the compare row and the simulation (``airframe``: the true
    airframe, default the config's ``model`` section, which the law is not told; ``turn_loop``:
    bank commands through the companion's turn-rate loop, carrot_mav.lab.simulate.BankOutput)."""
    config = law_config(mission, law, config_path, extra)
    result = simulate(mission, config, wind, airframe=airframe, turn_loop=turn_loop)
    corners = corner_metrics(result, config.bank_limit_rad)
    row = {"law": law, **{k: v for k, v in result.summary.items() if k not in _SUMMARY_DROP}}
    row["corner_peaks_m"] = [c["peak_m"] for c in corners]
    row["corners"] = corners
    row["corner_ratio_max"] = max((c["ratio"] for c in corners), default=None)
    phases = phase_metrics(result.trace, result.legs, mission, config.simulation.dt_s)
    row["phases"] = phases
    for phase in PHASES:
        row[f"path_rms_{phase}_m"] = phases[phase]["path_rms_m"]
    return row, result


def compare_mission(mission: Mission, laws: Sequence[str], wind: Wind, *, name: str,
                    config_path: str | Path | None = None, extra: dict | None = None,
                    keep_results: bool = False) -> tuple[dict[str, Any], list[SimResult]]:
    """``{"mission", "wind", "results": [row per law]}`` and (optionally) the simulations."""
    rows, sims = [], []
    for law in laws:
        row, sim = run_law(mission, law, wind, config_path=config_path, extra=extra)
        rows.append(row)
        if keep_results:
            sims.append(sim)
    return {"mission": name, "wind": wind_dict(wind), "results": rows}, sims


def wind_dict(wind: Wind) -> dict[str, float]:
    """The wind for a summary: speed, meteorological from-direction [deg], and its components."""
    speed = wind.speed_m_s
    from_deg = math.degrees(math.atan2(-wind.east_m_s, -wind.north_m_s)) % 360.0 if speed > 0 else 0.0
    return {"speed_m_s": speed, "from_deg": round(from_deg, 9), "north_m_s": wind.north_m_s + 0.0,
            "east_m_s": wind.east_m_s + 0.0}


def suite_summary(missions: Sequence[dict[str, Any]], laws: Sequence[str]) -> dict[str, Any]:
    """Per law: mean path RMS, worst corner ratio, completions; and each law's path RMS
    ratio to L1 (per mission: mean and max) when L1 is among the laws."""
    out: dict[str, Any] = {}
    for law in laws:
        rows = [next(r for r in m["results"] if r["law"] == law) for m in missions]
        rms = [r["path_rms_m"] for r in rows if r["path_rms_m"] is not None]
        ratios = [r["corner_ratio_max"] for r in rows if r["corner_ratio_max"] is not None]
        entry: dict[str, Any] = {
            "completed": sum(bool(r["completed"]) for r in rows), "missions": len(rows),
            "path_rms_m_mean": float(np.mean(rms)) if rms else None,
            "corner_ratio_max": max(ratios) if ratios else None,
        }
        if "l1" in laws and law != "l1":
            vs = []
            for m in missions:
                mine = next(r for r in m["results"] if r["law"] == law)["path_rms_m"]
                l1 = next(r for r in m["results"] if r["law"] == "l1")["path_rms_m"]
                if mine is not None and l1:
                    vs.append(mine / l1)
            entry["path_rms_ratio_to_l1_mean"] = float(np.mean(vs)) if vs else None
            entry["path_rms_ratio_to_l1_max"] = max(vs) if vs else None
        entry["phases"] = {phase: _phase_summary(missions, law, phase, "l1" in laws and law != "l1")
                           for phase in PHASES}
        out[law] = entry
    return out


def _phase_summary(missions: Sequence[dict[str, Any]], law: str, phase: str, vs_l1: bool) -> dict[str, Any]:
    """One phase over a suite: mean path RMS over the missions that flew it, and the ratio to L1."""
    key = f"path_rms_{phase}_m"
    mine = [next(r for r in m["results"] if r["law"] == law).get(key) for m in missions]
    rms = [v for v in mine if v is not None]
    entry: dict[str, Any] = {"path_rms_m_mean": float(np.mean(rms)) if rms else None, "missions": len(rms)}
    if vs_l1:
        l1 = [next(r for r in m["results"] if r["law"] == "l1").get(key) for m in missions]
        vs = [a / b for a, b in zip(mine, l1) if a is not None and b]
        entry["path_rms_ratio_to_l1_mean"] = float(np.mean(vs)) if vs else None
        entry["path_rms_ratio_to_l1_max"] = max(vs) if vs else None
    return entry


def suite_files(directory: Path) -> list[Path]:
    """Mission files of a suite directory, sorted by name."""
    kinds = {".yaml", ".yml", ".plan", ".waypoints", ".txt"}
    return sorted(p for p in directory.iterdir() if p.is_file() and p.suffix.lower() in kinds
                  and p.name.lower() != "readme.txt")
