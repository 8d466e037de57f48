"""The fake autopilot's own navigation: loiter circles and heading hold.

This stands in for ArduPlane's navigation in the modes where the autopilot, not the
companion, steers (LOITER, RTL, GUIDED without a setpoint, DO_REPOSITION). The loiter law
is the nonlinear "L1" guidance of Park, Deyst & How, "A New Nonlinear Guidance Logic for
Trajectory Tracking", AIAA GNC 2004, in the circle form ArduPilot's L1 controller uses:
a capture law toward the centre while outside the circle, and on the circle the
centripetal demand plus a PD loop on the radial error.

Frame (DESIGN.md): local north/east metres; 2-D cross product ``a x b = a_n b_e - a_e b_n``
is positive when ``b`` points clockwise of ``a``; lateral acceleration positive = right.
Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.model import GRAVITY_M_S2

_MIN_SPEED_M_S = 1.0


@dataclass(frozen=True, kw_only=True, slots=True)
class L1Gains:
    """period_s: closed-loop period [s] > 0; damping [-] in (0, 1]."""

    period_s: float = 17.0
    damping: float = 0.75


def loiter_lateral_accel(
    north_m: float,
    east_m: float,
    vel_north_m_s: float,
    vel_east_m_s: float,
    centre_north_m: float,
    centre_east_m: float,
    radius_m: float,
    clockwise: bool,
    gains: L1Gains,
) -> float:
    """Lateral acceleration [m/s^2, + right] that captures and holds the circle."""
    speed = max(math.hypot(vel_north_m_s, vel_east_m_s), _MIN_SPEED_M_S)
    direction = 1.0 if clockwise else -1.0
    omega = 2.0 * math.pi / gains.period_s
    k_pos, k_vel = omega * omega, 2.0 * gains.damping * omega
    k_l1 = 4.0 * gains.damping * gains.damping
    l1_dist = gains.damping * gains.period_s * speed / math.pi

    d_n, d_e = north_m - centre_north_m, east_m - centre_east_m
    dist = math.hypot(d_n, d_e)
    if dist < 0.1:  # on the centre: any outward direction will do; take the velocity's
        u_n, u_e = vel_north_m_s / speed, vel_east_m_s / speed
    else:
        u_n, u_e = d_n / dist, d_e / dist
    cross_vel = u_n * vel_east_m_s - u_e * vel_north_m_s  # + = moving clockwise about the centre
    inward_vel = -(vel_north_m_s * u_n + vel_east_m_s * u_e)

    # Capture: point the velocity at the centre (the L1 point is there).
    nu = math.atan2(cross_vel, inward_vel)
    nu = min(max(nu, -math.pi / 2), math.pi / 2)
    accel_capture = k_l1 * speed * speed / l1_dist * math.sin(nu)

    # On the circle: centripetal demand plus PD on the radial error.
    radial_err = dist - radius_m
    tangential = cross_vel * direction
    pd = radial_err * k_pos - inward_vel * k_vel
    if inward_vel < 0.0 and tangential < 0.0:  # flying out and the wrong way round
        pd = max(pd, 0.0)
    centripetal = tangential * tangential / max(0.5 * radius_m, radius_m + radial_err)
    accel_circle = direction * (pd + centripetal)

    if radial_err > 0.0 and direction * accel_capture < direction * accel_circle:
        return accel_capture
    return accel_circle


def heading_hold_bank(error_rad: float, accel_limit_m_s2: float, bank_limit_rad: float,
                      gain: float = 1.0) -> float:
    """Bank [rad] that turns toward a course: gain * error within atan(accel / g)."""
    limit = min(math.atan(max(accel_limit_m_s2, 0.0) / GRAVITY_M_S2), bank_limit_rad)
    return min(max(gain * error_rad, -limit), limit)


def bank_for_accel(accel_m_s2: float, bank_limit_rad: float) -> float:
    """Coordinated-turn bank for a lateral acceleration [rad], within the limit."""
    bank = math.atan(accel_m_s2 / GRAVITY_M_S2)
    return min(max(bank, -bank_limit_rad), bank_limit_rad)
