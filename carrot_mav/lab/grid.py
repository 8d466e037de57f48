"""The evaluation grid: the carrot law against the faithful L1 over many airframes and winds.

A cell is one mission flown by one airframe in one wind: airspeed (the cruise; speeds a
mission sets itself, DO_CHANGE_SPEED or a start airspeed, are kept), bank limit, roll time
constant, turn efficiency, wind speed and from-direction. Both laws fly every cell on the
scalar simulator (carrot_mav.lab.simulate) with the same sensor noise seed, and each works
from what a companion would have: noisy measurements and the estimated wind, the bank limit
(the autopilot's ROLL_LIMIT_DEG, which a companion reads) and ideal turns; the airframe's
true roll time constant and turn efficiency are the model's, never told to the law.

``full_cells`` is the factorial over ``LEVELS`` (calm air once, each other wind speed from
the 8 directions); ``sampled_cells`` a Latin hypercube of N cells over the same ranges
(every dimension cut into N equal strata, one draw in each, shuffled independently; the
direction and the mission stratified the same way), repeatable from its seed. Cells where
the wind reaches ``WIND_RATIO_MAX`` of the slowest airspeed the mission flies are not flown,
only counted. ``fly_cell`` flies one; ``run_cells`` flies many on ``jobs`` processes.
Summaries: carrot_mav.lab.grid_summary.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from carrot_mav.core.geo import GRAVITY_M_S2
from carrot_mav.core.mission import Mission
from carrot_mav.core.model import ModelParams, Wind
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import run_law
from carrot_mav.lab.simulate import lab_mission, start_plan

RANGES = {"airspeed_m_s": (12.0, 35.0), "bank_deg": (25.0, 50.0), "tau_s": (0.2, 1.2),
          "efficiency": (0.7, 1.0), "wind_m_s": (0.0, 15.0)}
"""The grid's ranges: cruise airspeed [m/s], bank limit [deg], roll time constant [s], turn
efficiency [-], wind speed [m/s]."""
LEVELS = {"airspeed_m_s": (12.0, 18.0, 25.0, 35.0), "bank_deg": (25.0, 35.0, 50.0), "tau_s": (0.2, 0.5, 1.2),
          "efficiency": (0.7, 0.85, 1.0), "wind_m_s": (0.0, 5.0, 10.0, 15.0)}
"""The full factorial's levels, within ``RANGES``."""
WIND_FROM_DEG = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
"""The wind's from-directions [deg] (meteorological)."""
WIND_RATIO_MAX = 0.9
"""A cell is flown only while the wind is below this fraction of the slowest airspeed [-]."""
LAW, BASELINE = "carrot", "l1"


@dataclass(frozen=True, kw_only=True, slots=True)
class Cell:
    """One grid flight's conditions: ``mission`` a file path, ``suite`` its set's name,
    airspeed_m_s the cruise [m/s], bank_deg the bank limit [deg], tau_s the roll time constant
    [s], efficiency the turn efficiency [-], wind_m_s and wind_from_deg the wind [m/s, deg],
    seed the sensor-noise seed; ``index`` its place in the grid."""

    index: int
    suite: str
    mission: str
    airspeed_m_s: float
    bank_deg: float
    tau_s: float
    efficiency: float
    wind_m_s: float
    wind_from_deg: float
    seed: int


def mission_sets(dirs: Sequence[Path], public: Path | None = None) -> list[tuple[str, Path]]:
    """(suite name, file) for every mission file of ``dirs`` (one level) and, when given, every
    file below ``public`` (the public corpus, suite "public"), sorted."""
    from carrot_mav.lab.compare import suite_files

    out = [(d.name, f) for d in dirs for f in suite_files(d)]
    if public is not None:
        out += [("public", f) for f in sorted(public.rglob("*")) if f.is_file()
                and f.name.lower() not in ("readme.md", "readme.txt") and not f.name.startswith(".")]
    return out


def full_cells(missions: Sequence[tuple[str, Path]]) -> list[Cell]:
    """The full factorial over ``LEVELS`` x the wind directions (calm once) x ``missions``."""
    winds = [(0.0, 0.0)] + [(w, d) for w in LEVELS["wind_m_s"] if w > 0 for d in WIND_FROM_DEG]
    cells: list[Cell] = []
    for suite, path in missions:
        for v in LEVELS["airspeed_m_s"]:
            for bank in LEVELS["bank_deg"]:
                for tau in LEVELS["tau_s"]:
                    for eta in LEVELS["efficiency"]:
                        for w, d in winds:
                            cells.append(Cell(index=len(cells), suite=suite, mission=str(path), airspeed_m_s=v,
                                              bank_deg=bank, tau_s=tau, efficiency=eta, wind_m_s=w,
                                              wind_from_deg=d, seed=len(cells)))
    return cells


def sampled_cells(missions: Sequence[tuple[str, Path]], n: int, seed: int = 0) -> list[Cell]:
    """``n`` cells, a Latin hypercube over ``RANGES``; directions and missions stratified."""
    if n < 1 or not missions:
        raise ValueError(f"need n >= 1 and at least one mission, got n={n}, {len(missions)} missions")
    rng = np.random.default_rng(seed)
    draws = {}
    for name, (lo, hi) in RANGES.items():
        u = (rng.permutation(n) + rng.uniform(size=n)) / n
        draws[name] = lo + (hi - lo) * u
    directions = _strata(rng, n, len(WIND_FROM_DEG))
    which = _strata(rng, n, len(missions))
    cells = []
    for i in range(n):
        suite, path = missions[int(which[i])]
        cells.append(Cell(index=i, suite=suite, mission=str(path), airspeed_m_s=float(draws["airspeed_m_s"][i]),
                          bank_deg=float(draws["bank_deg"][i]), tau_s=float(draws["tau_s"][i]),
                          efficiency=float(draws["efficiency"][i]), wind_m_s=float(draws["wind_m_s"][i]),
                          wind_from_deg=WIND_FROM_DEG[int(directions[i])], seed=seed * 1_000_003 + i))
    return cells


def _strata(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    """``n`` choices among ``k``: each taken floor or ceil(n / k) times, in random order."""
    rounds = [rng.permutation(k) for _ in range(-(-n // k))]
    return rng.permutation(np.concatenate(rounds)[:n])


def mission_speeds_m_s(mission: Mission, cruise_m_s: float) -> tuple[float, float]:
    """(slowest, fastest) airspeed ``mission`` flies at this cruise [m/s]: the cruise, a start
    airspeed, and the speed of every leg (DO_CHANGE_SPEED of the airspeed type, as the
    sequencer reads it)."""
    config = load_config(None, {**(mission.config_overrides or {}), "model": {"cruise_airspeed_m_s": cruise_m_s}})
    _, _, plan = start_plan(lab_mission(mission, config), config)
    speeds = [cruise_m_s] + [leg.speed_m_s for leg in plan.legs if leg.speed_m_s]
    if mission.start is not None and mission.start.airspeed_m_s is not None:
        speeds.append(mission.start.airspeed_m_s)
    return min(speeds), max(speeds)


def cell_extra(cell: Cell) -> dict[str, dict[str, Any]]:
    """The config overrides a cell flies with: what the law is told (bank limit, cruise) and the seed."""
    return {"guidance": {"bank_limit_deg": cell.bank_deg}, "model": {"cruise_airspeed_m_s": cell.airspeed_m_s},
            "simulation": {"sensor_seed": cell.seed}}


def cell_airframe(cell: Cell, config_path: str | None = None) -> ModelParams:
    """The airframe the model flies in ``cell``: its bank limit, roll time constant and turn
    efficiency; the altitude and airspeed responses from the config."""
    m = load_config(config_path).model
    return ModelParams(bank_limit_rad=math.radians(cell.bank_deg), bank_tau_s=cell.tau_s,
                       turn_efficiency=cell.efficiency, alt_tau_s=m.alt_tau_s,
                       climb_rate_max_m_s=m.climb_rate_max_m_s, airspeed_tau_s=m.airspeed_tau_s)


def divergence_bound_m(cell: Cell, mission: Mission) -> float:
    """A flight that gets farther than this from the planned path has diverged [m]: 100 m plus
    the diameter of the airframe's widest turn, at its top ground speed (fastest airspeed the
    mission asks for plus the wind) and its real turn rate at the bank limit."""
    speed = mission_speeds_m_s(mission, cell.airspeed_m_s)[1] + cell.wind_m_s
    accel = cell.efficiency * GRAVITY_M_S2 * math.tan(math.radians(cell.bank_deg))
    return 100.0 + 2.0 * speed * speed / accel


_MISSIONS: dict[str, Mission] = {}


def _mission(path: str) -> Mission:
    if path not in _MISSIONS:
        _MISSIONS[path] = load_mission(path)
    return _MISSIONS[path]


def feasible(cell: Cell) -> bool:
    """The wind is below ``WIND_RATIO_MAX`` of the slowest airspeed the cell's mission flies."""
    return cell.wind_m_s < WIND_RATIO_MAX * mission_speeds_m_s(_mission(cell.mission), cell.airspeed_m_s)[0]


def _law_fields(row: dict[str, Any], bound_m: float) -> dict[str, Any]:
    return {"path_rms_m": row["path_rms_m"], "path_max_m": row["path_max_m"],
            "path_rms_legs_m": row["path_rms_legs_m"], "path_rms_loiters_m": row["path_rms_loiters_m"],
            "path_rms_end_m": row["path_rms_end_m"], "completed": bool(row["completed"]),
            "missed": len(row["waypoints_missed"]), "diverged": bool(row["path_max_m"] is None
                                                                       or row["path_max_m"] > bound_m),
            "wind_hold_s": row["wind_hold_s"], "wind_error_rms_m_s": row["wind_estimate_error_rms_m_s"],
            "flight_time_s": row["flight_time_s"]}


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or not b else a / b


def fly_cell(cell: Cell, config_path: str | None = None, law: str = LAW, turn_loop: bool = False) -> dict[str, Any]:
    """Fly ``law`` and the L1 baseline on ``cell``: the record (the cell's fields, per law its
    ``path_rms_m``, ``path_max_m``, ``path_rms_{legs,loiters,end}_m`` (carrot_mav.lab.phases),
    ``completed``, ``missed`` (waypoints skipped), ``diverged``, ``wind_hold_s``,
    ``wind_error_rms_m_s``, ``flight_time_s``; the ``ratio`` of path RMS law / L1 and the same
    per phase, ``ratio_legs``, ``ratio_loiters``, ``ratio_end`` (None for a phase not flown),
    the ``divergence_bound_m``; ``error``
    instead when the flight could not be flown). ``turn_loop``: ``law`` banks through the
    companion's turn-rate loop (its attitude profile; ``law_turn_trim`` the trim it learnt);
    L1 always turns as ArduPlane's does, bank = atan(u / g)."""
    record: dict[str, Any] = asdict(cell)
    try:
        mission = _mission(cell.mission)
        wind = Wind.from_meteo(cell.wind_m_s, math.radians(cell.wind_from_deg))
        airframe = cell_airframe(cell, config_path)
        bound = divergence_bound_m(cell, mission)
        rows = {name: run_law(mission, name, wind, config_path=config_path, extra=cell_extra(cell),
                              airframe=airframe, turn_loop=turn_loop and name == law)[0] for name in (law, BASELINE)}
    except Exception as exc:  # a flight that cannot be flown is recorded, not fatal to the grid
        record["error"] = f"{type(exc).__name__}: {exc}"
        return record
    record["law"] = law
    record["turn_loop"] = turn_loop
    record["law_turn_trim"] = rows[law]["turn_trim"]
    record["divergence_bound_m"] = round(bound, 3)
    for name, key in ((law, "law"), (BASELINE, "l1")):
        for k, v in _law_fields(rows[name], bound).items():
            record[f"{key}_{k}"] = v
    record["ratio"] = _ratio(record["law_path_rms_m"], record["l1_path_rms_m"])
    for phase in ("legs", "loiters", "end"):
        record[f"ratio_{phase}"] = _ratio(record[f"law_path_rms_{phase}_m"], record[f"l1_path_rms_{phase}_m"])
    return record


def _fly_packed(args: tuple[Cell, str | None, str, bool]) -> dict[str, Any]:
    return fly_cell(*args)


def run_cells(cells: Iterable[Cell], *, config_path: str | None = None, law: str = LAW, turn_loop: bool = False,
              jobs: int = 1, progress: Callable[[int, int], None] | None = None
              ) -> tuple[list[dict[str, Any]], list[Cell]]:
    """Fly every feasible cell (on ``jobs`` processes): (records in cell order, the cells
    skipped because the wind reaches ``WIND_RATIO_MAX`` of the slowest airspeed)."""
    cells = list(cells)
    flown: list[Cell] = []
    skipped: list[Cell] = []
    for cell in cells:
        try:
            (flown if feasible(cell) else skipped).append(cell)
        except Exception:  # an unreadable mission: flown, and its record says why
            flown.append(cell)
    work = [(c, config_path, law, turn_loop) for c in flown]
    records: list[dict[str, Any]] = []
    if jobs <= 1:
        for item in work:
            records.append(_fly_packed(item))
            if progress:
                progress(len(records), len(work))
    else:
        import multiprocessing

        with multiprocessing.get_context("fork").Pool(jobs) as pool:
            for record in pool.imap_unordered(_fly_packed, work, chunksize=2):
                records.append(record)
                if progress:
                    progress(len(records), len(work))
    records.sort(key=lambda r: r["index"])
    return records, skipped
