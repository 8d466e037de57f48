"""Angle wrapping, the one implementation every layer uses (radians; DESIGN.md conventions).

``wrap_pi`` takes a float; ``wrap_pi_array`` is its element-wise twin for numpy arrays
(the vectorised sweep). Both map onto (-pi, pi], so that pi stays pi and -pi becomes pi.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

_TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle [rad] into (-pi, pi]."""
    wrapped = math.fmod(angle_rad + math.pi, _TWO_PI)
    if wrapped <= 0.0:
        wrapped += _TWO_PI
    return wrapped - math.pi


def wrap_pi_array(angle_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """Wrap every angle of an array [rad] into (-pi, pi], element by element as ``wrap_pi``."""
    wrapped = np.fmod(angle_rad + math.pi, _TWO_PI)
    wrapped = np.where(wrapped <= 0.0, wrapped + _TWO_PI, wrapped)
    return wrapped - math.pi
