"""The two shapes a leg can have: a straight ``Line`` and a circular ``Orbit``.

Geometry only, in the local north/east plane (metres; bearings from north, clockwise
positive, DESIGN.md): the guidance laws fly them, the sequencer builds them, metrics,
plots and the flight log measure and draw them. Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.geo import PointNE


@dataclass(frozen=True, kw_only=True, slots=True)
class Line:
    """A straight leg from ``start`` to ``end`` (local metres)."""

    start: PointNE
    end: PointNE

    @property
    def length_m(self) -> float:
        """Distance from start to end [m]."""
        return math.hypot(self.end.north_m - self.start.north_m, self.end.east_m - self.start.east_m)

    @property
    def bearing_rad(self) -> float:
        """Bearing from start to end [rad], from north, clockwise positive (0 for a zero-length line)."""
        return math.atan2(self.end.east_m - self.start.east_m, self.end.north_m - self.start.north_m)


@dataclass(frozen=True, kw_only=True, slots=True)
class Orbit:
    """A circle to fly: centre (local metres), radius [m] > 0, direction."""

    centre: PointNE
    radius_m: float
    clockwise: bool = True

    def __post_init__(self) -> None:
        if not self.radius_m > 0.0:
            raise ValueError(f"radius_m must be > 0, got {self.radius_m}")

    @property
    def direction(self) -> int:
        """+1 clockwise (turning right), -1 counter-clockwise."""
        return 1 if self.clockwise else -1
