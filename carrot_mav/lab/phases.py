"""A simulated flight split into its phases: the mission's legs, its loiters and its end.

Phases of a leg (``leg_phase``): "end" for what is flown after the mission's last item
(the end-of-mission RTL, ``Leg.end``; the final orbit round the last point; a line held
forever) and for an RTL item's line and orbit; "loiters" for the other orbits; "legs" for
the other lines (the line into a loiter included). ``phase_metrics`` gives each phase's
path RMS, peak, time and share of the flight's squared path error. Used by ``compare``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from carrot_mav.core.legs import Leg
from carrot_mav.core.mission import Cmd, Mission

PHASES = ("legs", "loiters", "end")
"""The phases, in flying order."""


def leg_phase(leg: Leg, mission: Mission) -> str:
    """The phase ``leg`` belongs to (see the module doc)."""
    items = mission.items
    rtl_item = 0 <= leg.item_seq < len(items) and items[leg.item_seq].command == Cmd.NAV_RETURN_TO_LAUNCH
    if leg.end or rtl_item or (leg.endless and not leg.reaches_item):
        return "end"
    return "loiters" if leg.orbit is not None else "legs"


def phase_metrics(trace: dict[str, np.ndarray], legs: list[Leg], mission: Mission,
                  dt_s: float) -> dict[str, dict[str, Any]]:
    """Per phase: ``path_rms_m`` and ``path_max_m`` (None when the phase was not flown),
    ``time_s`` and ``sq_share`` (its part of the flight's sum of squared path error)."""
    by_index = {leg.index: leg_phase(leg, mission) for leg in legs}
    phase_of_step = np.array([by_index.get(int(i), "end") for i in trace["leg"]])
    path = trace["path_m"]
    total = float(np.sum(path * path))
    out: dict[str, dict[str, Any]] = {}
    for phase in PHASES:
        mask = phase_of_step == phase
        flown = bool(np.any(mask))
        sq = float(np.sum(path[mask] ** 2)) if flown else 0.0
        out[phase] = {"path_rms_m": math.sqrt(sq / int(np.count_nonzero(mask))) if flown else None,
                      "path_max_m": float(np.max(path[mask])) if flown else None,
                      "time_s": round(int(np.count_nonzero(mask)) * dt_s, 6),
                      "sq_share": sq / total if total > 0 else 0.0}
    return out
