"""Flight-mode numbers, one enum per autopilot: the one place they are written.

ArduPlane's numbers are its ``custom_mode`` values (ArduPlane ``mode.h``). PX4 packs a main
mode into bits 16-23 of ``custom_mode`` and a sub-mode into bits 24-31 (PX4
``px4_custom_mode.h``); :func:`px4_custom_mode` and :func:`px4_modes` convert.
"""

from __future__ import annotations

from enum import IntEnum


class ArduPlaneMode(IntEnum):
    """ArduPlane ``custom_mode`` numbers."""

    MANUAL = 0
    CIRCLE = 1
    STABILIZE = 2
    TRAINING = 3
    ACRO = 4
    FBWA = 5
    FBWB = 6
    CRUISE = 7
    AUTOTUNE = 8
    AUTO = 10
    RTL = 11
    LOITER = 12
    TAKEOFF = 13
    AVOID_ADSB = 14
    GUIDED = 15
    INITIALISING = 16


class Px4MainMode(IntEnum):
    """PX4 main modes (``custom_mode`` bits 16-23)."""

    MANUAL = 1
    ALTCTL = 2
    POSCTL = 3
    AUTO = 4
    ACRO = 5
    OFFBOARD = 6
    STABILIZED = 7
    RATTITUDE = 8


class Px4AutoSubMode(IntEnum):
    """PX4 sub-modes of ``Px4MainMode.AUTO`` (``custom_mode`` bits 24-31)."""

    READY = 1
    TAKEOFF = 2
    LOITER = 3
    MISSION = 4
    RTL = 5
    LAND = 6


def px4_custom_mode(main: Px4MainMode, sub: int = 0) -> int:
    """The ``custom_mode`` value PX4 reports (and takes) for ``main`` / ``sub``."""
    if not 0 <= int(sub) <= 255:
        raise ValueError(f"PX4 sub-mode must be in [0, 255], got {sub}")
    return (int(main) << 16) | (int(sub) << 24)


def px4_modes(custom_mode: int) -> tuple[int, int]:
    """(main mode, sub-mode) packed in a PX4 ``custom_mode``."""
    value = int(custom_mode)
    return (value >> 16) & 0xFF, (value >> 24) & 0xFF


def arduplane_mode_name(custom_mode: int) -> str:
    """``"GUIDED"`` for 15; ``"MODE_99"`` for a number ArduPlane does not have."""
    try:
        return ArduPlaneMode(int(custom_mode)).name
    except ValueError:
        return f"MODE_{int(custom_mode)}"


def px4_mode_name(custom_mode: int) -> str:
    """PX4's name of a ``custom_mode``: ``"OFFBOARD"``, ``"AUTO.RTL"``; ``"MAIN_9"`` or
    ``"AUTO.SUB_9"`` for a number PX4 does not have."""
    main, sub = px4_modes(custom_mode)
    try:
        name = Px4MainMode(main).name
    except ValueError:
        return f"MAIN_{main}"
    if main != Px4MainMode.AUTO:
        return name
    try:
        return f"AUTO.{Px4AutoSubMode(sub).name}"
    except ValueError:
        return f"AUTO.SUB_{sub}"
