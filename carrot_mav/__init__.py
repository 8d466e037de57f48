"""carrot_mav: carrot-chasing path following for fixed-wing aircraft over MAVLink.

This module owns the public API: the core's errors, geometry and mission types, re-exported
with ``__all__``. The layers live in the sub-packages core, mavlink, files, lab and app.
"""

from carrot_mav.core.errors import (
    CarrotMavError,
    ConfigError,
    LinkTimeout,
    MissionError,
    MissionFileError,
    ProtocolError,
)
from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne, ne_to_geodetic
from carrot_mav.core.mission import Cmd, Frame, Mission, MissionItem, StartState

__version__ = "0.1.0"

__all__ = [
    "CarrotMavError",
    "Cmd",
    "ConfigError",
    "Frame",
    "GeoPoint",
    "LinkTimeout",
    "Mission",
    "MissionError",
    "MissionFileError",
    "MissionItem",
    "PointNE",
    "ProtocolError",
    "StartState",
    "geodetic_to_ne",
    "ne_to_geodetic",
]
