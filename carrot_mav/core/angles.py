"""Angle helpers shared by every layer (radians; DESIGN.md conventions)."""

from __future__ import annotations

import math


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle into (-pi, pi]."""
    wrapped = math.fmod(angle_rad + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi
