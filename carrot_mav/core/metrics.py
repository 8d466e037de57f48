"""Tracking metrics shared by simulate, fly, demo and compare (DESIGN.md "Summaries"):
the planned path's shapes, the distance to it, and the summary figures over a trace.

``xtrack_*``: the error to the active leg. ``path_*``: the distance to the nearest point
of the whole planned path (its line segments and loiter circles). Both over every
control step after the first leg is captured (|e| < 5 m for the first time).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from carrot_mav.core.geo import PointNE
from carrot_mav.core.legs import Leg
from carrot_mav.core.shapes import Line, Orbit

CAPTURE_M = 5.0


_ENDLESS_LINE_M = 100_000.0


def planned_shapes(legs: Sequence[Leg], *, extend_endless: bool = True) -> list[Line | Orbit]:
    """The distinct line segments and circles of a list of legs.

    A line leg that never ends (a held last leg) is the whole line ahead of its start,
    so with ``extend_endless`` its segment is carried on far past its end point.
    """
    shapes: list[Line | Orbit] = []
    for leg in legs:
        shape = leg.line if leg.line is not None else leg.orbit
        if isinstance(shape, Line) and leg.endless and extend_endless and shape.length_m > 0.0:
            scale = (shape.length_m + _ENDLESS_LINE_M) / shape.length_m
            end = PointNE(north_m=shape.start.north_m + scale * (shape.end.north_m - shape.start.north_m),
                          east_m=shape.start.east_m + scale * (shape.end.east_m - shape.start.east_m))
            shape = Line(start=shape.start, end=end)
        if shape is not None and shape not in shapes:
            shapes.append(shape)
    return shapes


def distance_to_path(north_m: np.ndarray, east_m: np.ndarray, shapes: Sequence[Line | Orbit]) -> np.ndarray:
    """Distance [m] from each point to the nearest point of any shape (inf if none)."""
    n = np.asarray(north_m, dtype=float)
    e = np.asarray(east_m, dtype=float)
    best = np.full(n.shape, np.inf)
    for shape in shapes:
        if isinstance(shape, Line):
            a_n, a_e = shape.start.north_m, shape.start.east_m
            d_n, d_e = shape.end.north_m - a_n, shape.end.east_m - a_e
            length2 = d_n * d_n + d_e * d_e
            if length2 < 1e-12:
                t = np.zeros_like(n)
            else:
                t = np.clip(((n - a_n) * d_n + (e - a_e) * d_e) / length2, 0.0, 1.0)
            dist = np.hypot(n - (a_n + t * d_n), e - (a_e + t * d_e))
        else:
            dist = np.abs(np.hypot(n - shape.centre.north_m, e - shape.centre.east_m) - shape.radius_m)
        best = np.minimum(best, dist)
    return best


def capture_index(xtrack_m: np.ndarray, threshold_m: float = CAPTURE_M) -> int | None:
    """Index of the first step with |e| < threshold, or None."""
    hits = np.flatnonzero(np.abs(np.asarray(xtrack_m)) < threshold_m)
    return int(hits[0]) if hits.size else None


def tracking_summary(xtrack_m: np.ndarray, path_m: np.ndarray) -> dict[str, float | None]:
    """RMS and max of both errors after capture, and the last cross-track error."""
    xtrack = np.asarray(xtrack_m, dtype=float)
    path = np.asarray(path_m, dtype=float)
    start = capture_index(xtrack)
    summary: dict[str, float | None] = {
        "final_xtrack_m": float(xtrack[-1]) if xtrack.size else None,
        "capture_step": start,
    }
    if start is None:
        summary.update(xtrack_rms_m=None, xtrack_max_m=None, path_rms_m=None, path_max_m=None)
        return summary
    x, p = xtrack[start:], path[start:]
    summary.update(
        xtrack_rms_m=float(np.sqrt(np.mean(x * x))),
        xtrack_max_m=float(np.max(np.abs(x))),
        path_rms_m=float(np.sqrt(np.mean(p * p))),
        path_max_m=float(np.max(p)),
    )
    return summary
