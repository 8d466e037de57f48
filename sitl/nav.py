"""The fake autopilot's own navigation: loiter circles and heading hold.

This stands in for ArduPlane's navigation in the modes where the autopilot, not the
companion, steers (LOITER, RTL, GUIDED without a setpoint, DO_REPOSITION). The loiter is
the core's ArduPilot L1 loiter law (carrot_mav.core.l1.loiter_accel: Park, Deyst & How,
AIAA GNC 2004, in the circle form ArduPilot's L1 controller uses), flown without memory
(no indecision prevention); the heading hold is a P law on the course error (gain per
personality: ArduPlane's GUIDED_P for ``arduplane``).

Frame (DESIGN.md): local north/east metres; lateral acceleration positive = right.
Pure: no clock, no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.geo import GRAVITY_M_S2, PointNE
from carrot_mav.core.l1 import L1Params, loiter_accel
from carrot_mav.core.shapes import Orbit


def loiter_lateral_accel(
    north_m: float,
    east_m: float,
    vel_north_m_s: float,
    vel_east_m_s: float,
    centre_north_m: float,
    centre_east_m: float,
    radius_m: float,
    clockwise: bool,
    gains: L1Params,
) -> float:
    """Lateral acceleration [m/s^2, + right] that captures and holds the circle
    (``gains``: NAVL1_PERIOD and NAVL1_DAMPING as ``period_s`` and ``damping``)."""
    orbit = Orbit(centre=PointNE(north_m=centre_north_m, east_m=centre_east_m), radius_m=radius_m,
                  clockwise=clockwise)
    speed = math.hypot(vel_north_m_s, vel_east_m_s)
    heading = math.atan2(vel_east_m_s, vel_north_m_s)
    return loiter_accel(position=PointNE(north_m=north_m, east_m=east_m),
                        velocity_ne_m_s=(vel_north_m_s, vel_east_m_s), ground_speed_m_s=speed,
                        heading_rad=heading, orbit=orbit, params=gains).lateral_accel_m_s2


def heading_hold_bank(error_rad: float, accel_limit_m_s2: float, bank_limit_rad: float,
                      gain: float = 1.0) -> float:
    """Bank [rad] that turns toward a course: gain * error within atan(accel / g)."""
    limit = min(math.atan(max(accel_limit_m_s2, 0.0) / GRAVITY_M_S2), bank_limit_rad)
    return min(max(gain * error_rad, -limit), limit)
