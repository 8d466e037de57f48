"""What an evaluation grid (carrot_mav.lab.grid) found: the figures over all its flights and
by condition bucket, the worst flights, and the issue's acceptance test.

Per group of flights (``group_stats``): ``flights``; the law / L1 path RMS ratio's ``ratio_mean``,
``ratio_median``, ``ratio_max``; ``worse_than_l1`` (ratio > 1) and ``over_1_2`` (ratio > 1.2);
``ratio_legs_mean`` (the same ratio over the mission's line legs only, carrot_mav.lab.phases);
``over_1_2_not_on_legs`` (flights over 1.2 whose legs ratio is at most 1: lost in the loiters
or the end);
per law (``law_`` the law under test, ``l1_`` the baseline) the flights that ``diverged``
(farther from the path than the record's ``divergence_bound_m``), skipped a waypoint
(``missed``) or did not complete (``incomplete``). Buckets: ``BUCKETS`` edges, the last bucket
closed; a value outside every bucket is counted in the nearest.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

BUCKETS = {
    "airspeed_m_s": (12.0, 18.0, 24.0, 30.0, 35.0),
    "bank_deg": (25.0, 33.0, 42.0, 50.0),
    "tau_s": (0.2, 0.45, 0.7, 0.95, 1.2),
    "efficiency": (0.7, 0.8, 0.9, 1.0),
    "wind_m_s": (0.0, 2.5, 7.5, 12.5, 15.0),
}
"""Bucket edges per condition."""
ACCEPT_MEAN = 0.6
"""Issue 13: the mean ratio over the grid at most this ..."""
ACCEPT_WORST = 1.2
"""... and no flight's ratio above this."""
_WORST_KEYS = ("index", "suite", "mission", "airspeed_m_s", "bank_deg", "tau_s", "efficiency", "wind_m_s",
               "wind_from_deg", "ratio", "ratio_legs", "ratio_loiters", "ratio_end", "law_path_rms_m",
               "l1_path_rms_m", "law_path_max_m", "l1_path_max_m", "law_missed", "law_diverged")


def bucket_label(value: float, edges: Sequence[float]) -> str:
    """The bucket ``value`` falls in, named by its edges (``"12-18"``)."""
    k = int(np.searchsorted(edges, value, side="right")) - 1
    k = min(max(k, 0), len(edges) - 2)
    return f"{edges[k]:g}-{edges[k + 1]:g}"


def _mean(values: list[float]) -> float | None:
    return round(float(np.mean(values)), 4) if values else None


def group_stats(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The figures over ``records`` (flown ones; records with an ``error`` are left out)."""
    ok = [r for r in records if not r.get("error")]
    ratios = [r["ratio"] for r in ok if r.get("ratio") is not None and math.isfinite(r["ratio"])]
    legs = [r["ratio_legs"] for r in ok if r.get("ratio_legs") is not None and math.isfinite(r["ratio_legs"])]
    out: dict[str, Any] = {
        "flights": len(ok), "ratio_mean": _mean(ratios),
        "ratio_median": round(float(np.median(ratios)), 4) if ratios else None,
        "ratio_max": round(max(ratios), 4) if ratios else None,
        "worse_than_l1": sum(x > 1.0 for x in ratios), "over_1_2": sum(x > ACCEPT_WORST for x in ratios),
        "ratio_legs_mean": _mean(legs),
        "over_1_2_not_on_legs": sum(r["ratio"] is not None and r["ratio"] > ACCEPT_WORST
                                    and r.get("ratio_legs") is not None and r["ratio_legs"] <= 1.0 for r in ok),
    }
    for key in ("law", "l1"):
        out[f"{key}_diverged"] = sum(bool(r[f"{key}_diverged"]) for r in ok)
        out[f"{key}_missed"] = sum(r[f"{key}_missed"] > 0 for r in ok)
        out[f"{key}_incomplete"] = sum(not r[f"{key}_completed"] for r in ok)
    return out


def by_condition(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """``group_stats`` per bucket of each condition in ``BUCKETS``, per suite and per mission."""
    out: dict[str, dict[str, Any]] = {}
    for name, edges in BUCKETS.items():
        groups: dict[str, list] = {f"{a:g}-{b:g}": [] for a, b in zip(edges[:-1], edges[1:])}
        for r in records:
            groups[bucket_label(r[name], edges)].append(r)
        out[name] = {label: group_stats(rs) for label, rs in groups.items()}
    for name in ("wind_from_deg", "suite", "mission"):
        keyed: dict[Any, list] = {}
        for r in records:
            keyed.setdefault(r[name], []).append(r)
        out[name] = {(f"{k:g}" if isinstance(k, float) else str(k)): group_stats(keyed[k]) for k in sorted(keyed)}
    return out


def summarize(records: Sequence[dict[str, Any]], *, cells: int, skipped: int, worst: int = 10) -> dict[str, Any]:
    """The grid's summary: ``cells`` (asked for), ``skipped_wind`` (not flown: wind too
    strong), ``errors`` (cells that could not be flown, with the first few reasons),
    ``overall``, ``by`` condition, the ``worst`` flights and ``acceptance``."""
    errors = [r for r in records if r.get("error")]
    ok = [r for r in records if not r.get("error")]
    overall = group_stats(ok)
    ranked = sorted((r for r in ok if r.get("ratio") is not None), key=lambda r: -r["ratio"])
    acceptance = {
        "ratio_mean_le_0_6": overall["ratio_mean"] is not None and overall["ratio_mean"] <= ACCEPT_MEAN,
        "no_flight_over_1_2": overall["over_1_2"] == 0,
        "no_divergence": overall["law_diverged"] == 0,
        "no_skipped_waypoint": overall["law_missed"] == 0,
    }
    acceptance["met"] = bool(ok) and all(acceptance.values())
    return {
        "cells": cells, "skipped_wind": skipped, "flown": len(ok),
        "errors": len(errors), "error_examples": [f"{r['mission']}: {r['error']}" for r in errors[:5]],
        "overall": overall, "by": by_condition(ok),
        "worst": [{k: r.get(k) for k in _WORST_KEYS} for r in ranked[:worst]],
        "acceptance": acceptance,
    }
