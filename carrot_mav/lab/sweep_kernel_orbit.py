"""The compiled sweep kernel's orbit law (sweep_step.guide_lanes on a loiter leg, one lane):
the angle-lookahead law and the tangent law (``_orbit_law``: the desired course), and the
tangent law's course error as one atan2 of the direction of motion and the desired direction
(``_orbit_error``: no bearings, wraps or cosine; equal to rounding), used where the lane is
off the centre. Inlined into carrot_mav.lab.sweep_kernel_loop.
"""

from __future__ import annotations

import math

from numba import njit

from carrot_mav.lab.sweep_kernel import (
    C_CH,
    C_E,
    C_GS,
    C_N,
    C_SH,
    C_VE,
    C_VN,
    CFF,
    COS_ICPT,
    DIR,
    EAST,
    FASTMATH,
    HALF_PI,
    ICPT,
    LOOK_M,
    LOOK_T,
    NORTH,
    ORB_LAM,
    PI,
    RADIUS,
    SIN_ICPT,
    TANGENT,
    _atan2,
    _norm,
    _wrap,
)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _away(S, i, legs, g):
    """The lane more than 1e-6 m from the orbit's centre (on squares)."""
    d_n, d_e = S[i, NORTH] - legs[g, C_N], S[i, EAST] - legs[g, C_E]
    return d_n * d_n + d_e * d_e > 1e-12


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _orbit_error(S, P, i, legs, g, fast, speed, view):
    """(course error, cross-track, feed-forward) of the tangent law off the centre: the tangent
    is the radial unit vector turned a quarter, the intercept angle's cosine and sine are
    (lookahead, radial offset) / their length or the cap's, the error the angle from the
    direction of motion to the tangent turned by the intercept."""
    d, r = legs[g, DIR], legs[g, RADIUS]
    d_n, d_e = S[i, NORTH] - legs[g, C_N], S[i, EAST] - legs[g, C_E]
    dist = _norm(d_n, d_e)
    t_n, t_e = -d * d_e / dist, d * d_n / dist  # the tangent's direction
    delta, off = max(P[i, LOOK_M], P[i, LOOK_T] * speed), dist - r
    if P[i, ICPT] < HALF_PI and abs(off) * P[i, COS_ICPT] > delta * P[i, SIN_ICPT]:  # beyond the cap
        cos_b, sin_b = P[i, COS_ICPT], math.copysign(P[i, SIN_ICPT], off)
    else:
        h = _norm(delta, off)
        cos_b, sin_b = delta / h, off / h
    h_n, h_e = t_n * cos_b - d * t_e * sin_b, t_e * cos_b + d * t_n * sin_b  # the desired direction
    if fast and S[i, view[C_GS]] >= 1e-9:
        m_n, m_e, scale = S[i, view[C_VN]], S[i, view[C_VE]], 1.0
    else:
        m_n, m_e, scale = S[i, view[C_CH]], S[i, view[C_SH]], speed
    error = _atan2(m_n * h_e - m_e * h_n, m_n * h_n + m_e * h_e)
    if P[i, CFF] == 0.0:
        return error, d * (r - dist), 0.0
    v_t = max(scale * (m_n * t_n + m_e * t_e), 0.0)  # speed cos(course - tangent)
    return error, d * (r - dist), d * speed * v_t / max(0.5 * r, dist)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _orbit_law(S, P, i, legs, g, psi, speed):
    d, r = legs[g, DIR], legs[g, RADIUS]
    d_n, d_e = S[i, NORTH] - legs[g, C_N], S[i, EAST] - legs[g, C_E]
    dist = _norm(d_n, d_e)
    away = dist > 1e-6
    e = d * (r - dist)
    phi = math.atan2(d_e, d_n) if away else psi
    cff = P[i, CFF] != 0.0
    if P[i, TANGENT] == 0.0:  # the angle-lookahead law
        lam = P[i, ORB_LAM]
        target = phi + d * lam if away else psi
        psi_v = math.atan2((legs[g, C_E] + r * math.sin(target)) - S[i, EAST],
                           (legs[g, C_N] + r * math.cos(target)) - S[i, NORTH])
        if cff:
            return _wrap(psi_v - d * 0.5 * lam), e, d * speed * speed / r
        return psi_v, e, 0.0
    tangent = (phi if away else psi - d * 0.5 * PI) + d * 0.5 * PI
    delta = max(P[i, LOOK_M], P[i, LOOK_T] * speed)
    intercept = max(min(math.atan2(dist - r, delta) * 1.0, P[i, ICPT]), -P[i, ICPT])
    psi_t = _wrap(tangent + d * intercept)
    if not cff:
        return psi_t, e, 0.0
    v_t = max(speed * math.cos(psi - tangent), 0.0)
    return psi_t, e, d * speed * v_t / max(0.5 * r, dist)
