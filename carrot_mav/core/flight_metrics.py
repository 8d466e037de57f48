"""Flight metrics in constant memory, for flights of any length (the companion's summary).

``RunningTracking`` keeps the DESIGN.md "Summaries" figures (``xtrack_*``, ``path_*``,
``final_xtrack_m``) as running sums and maxima over the steps after capture (|e| <
``CAPTURE_M`` for the first time), the same figures ``carrot_mav.core.metrics.tracking_summary``
gives over a whole trace, without keeping the trace. ``plan_outline`` is a bounded dry run
of the mission: the distinct shapes of its path (``path_*`` is measured against them) and
its leg count, stopping after ``max_legs`` legs (a DO_JUMP repeating forever) and saying so.
``bounded`` cuts a list the summary prints to its first entries and says how long it was.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import islice
from typing import TypeVar

from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.legs import LegBuilder, LegDefaults
from carrot_mav.core.metrics import CAPTURE_M, planned_shapes
from carrot_mav.core.mission import Mission
from carrot_mav.core.shapes import Line, Orbit

OUTLINE_MAX_LEGS = 5000
"""Legs a dry run for the summary looks at, at most (a lap of any DO_JUMP loop fits)."""
SUMMARY_LIST_MAX = 500
"""Entries of a list (waypoints reached, notes) that a summary prints, at most."""


@dataclass(frozen=True, kw_only=True, slots=True)
class PlanOutline:
    """What the summary needs of a mission's plan.

    legs_total: legs in the dry run; bounded: the dry run stopped at its bound (the mission
    has more legs, or repeats forever); shapes: the distinct lines and circles of those legs.
    """

    legs_total: int
    bounded: bool
    shapes: tuple[Line | Orbit, ...]


def plan_outline(mission: Mission, origin: GeoPoint, settings: LegDefaults, start: PointNE,
                 start_alt_m: float, *, max_legs: int = OUTLINE_MAX_LEGS, first_seq: int = 1) -> PlanOutline:
    """Dry-run at most ``max_legs`` legs of ``mission`` from ``start`` [m], flying from item ``first_seq``."""
    legs = list(islice(LegBuilder(mission, origin, settings).legs(start, start_alt_m, first_seq), max_legs + 1))
    bounded = len(legs) > max_legs
    legs = legs[:max_legs]
    return PlanOutline(legs_total=len(legs), bounded=bounded, shapes=tuple(planned_shapes(legs)))


def distance_to_shapes_m(north_m: float, east_m: float, shapes: Sequence[Line | Orbit]) -> float:
    """Distance [m] from one point to the nearest point of any shape (inf if none)."""
    best = math.inf
    for shape in shapes:
        if isinstance(shape, Line):
            a_n, a_e = shape.start.north_m, shape.start.east_m
            d_n, d_e = shape.end.north_m - a_n, shape.end.east_m - a_e
            length2 = d_n * d_n + d_e * d_e
            t = 0.0 if length2 < 1e-12 else min(max(((north_m - a_n) * d_n + (east_m - a_e) * d_e) / length2,
                                                    0.0), 1.0)
            dist = math.hypot(north_m - (a_n + t * d_n), east_m - (a_e + t * d_e))
        else:
            dist = abs(math.hypot(north_m - shape.centre.north_m, east_m - shape.centre.east_m) - shape.radius_m)
        best = min(best, dist)
    return best


class RunningTracking:
    """Cross-track and path error figures kept as running sums (see the module docstring)."""

    def __init__(self, shapes: Sequence[Line | Orbit]) -> None:
        self.shapes = tuple(shapes)
        self.steps = 0
        self.capture_step: int | None = None
        self.final_xtrack_m: float | None = None
        self._n = 0
        self._xtrack_sq = 0.0
        self._xtrack_max = 0.0
        self._path_sq = 0.0
        self._path_max = 0.0

    def add(self, xtrack_m: float, north_m: float, east_m: float) -> None:
        """One control step: the error to the active leg [m] and the position [m]."""
        self.final_xtrack_m = xtrack_m
        if self.capture_step is None:
            if not abs(xtrack_m) < CAPTURE_M:
                self.steps += 1
                return
            self.capture_step = self.steps
        self.steps += 1
        path = distance_to_shapes_m(north_m, east_m, self.shapes)
        self._n += 1
        self._xtrack_sq += xtrack_m * xtrack_m
        self._xtrack_max = max(self._xtrack_max, abs(xtrack_m))
        self._path_sq += path * path
        self._path_max = max(self._path_max, path)

    def summary(self) -> dict[str, float | None]:
        """``final_xtrack_m``, ``xtrack_rms_m``, ``xtrack_max_m``, ``path_rms_m``, ``path_max_m``
        (None before any step, the RMS and max None before capture)."""
        if self._n == 0:
            return {"final_xtrack_m": self.final_xtrack_m, "xtrack_rms_m": None, "xtrack_max_m": None,
                    "path_rms_m": None, "path_max_m": None}
        return {"final_xtrack_m": self.final_xtrack_m,
                "xtrack_rms_m": math.sqrt(self._xtrack_sq / self._n), "xtrack_max_m": self._xtrack_max,
                "path_rms_m": math.sqrt(self._path_sq / self._n), "path_max_m": self._path_max}


T = TypeVar("T")


def bounded(values: Sequence[T], limit: int = SUMMARY_LIST_MAX) -> tuple[list[T], int]:
    """The first ``limit`` entries of ``values`` and how many there were."""
    return list(values[:limit]), len(values)
