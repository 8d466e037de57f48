"""The compiled sweep kernel, continued: the carrot law (sweep_step.guide_lanes), the model
(sweep_step.step_lanes) and
one lane's whole flight (sweep_numpy.run_numpy's loop), lanes dealt out in turn to the threads.
The bigger helpers are inlined by numba (``inline="always"``): about 1.5 x faster than calls.
"""

from __future__ import annotations

import math

from numba import njit, prange

from carrot_mav.core.geo import GRAVITY_M_S2 as G
from carrot_mav.core.guidance import REVERSAL_MIN_CROSSWIND_M_S, UPWIND_ERROR_RAD
from carrot_mav.core.metrics import CAPTURE_M
from carrot_mav.lab.sweep_kernel import (
    A_E,
    A_N,
    AIRSPEED,
    ALT,
    B_E,
    B_N,
    BANK,
    C_AIRSPEED,
    C_CH,
    C_GS,
    C_HEADING,
    C_SH,
    C_VE,
    C_VN,
    CAPTURED,
    CH,
    COMPLETE,
    COMPLETE_AT,
    COS,
    COS_ICPT,
    CRUISE,
    EAST,
    EST_E,
    EST_N,
    FASTMATH,
    HEADING,
    ICPT,
    IS_LINE,
    K1,
    K2,
    L_ALT,
    LEGNO,
    LENGTH,
    LIMIT,
    LOOK_M,
    LOOK_T,
    M_ALT_LAG,
    M_BANK_LAG,
    M_BANK_LIMIT,
    M_BANK_TAU,
    M_CLIMB,
    M_SPEED_LAG,
    M_TAN_LIMIT,
    M_TURN_EFF,
    MIN_GS,
    NORTH,
    PI,
    REV,
    SH,
    SIN,
    SIN_ICPT,
    SPEED,
    TAN_BANK,
    TANGENT,
    THETA,
    TWO_PI,
    VE,
    VN,
    WE,
    WN,
    WRC,
    _atan2,
    _course,
    _ground,
    _norm,
    _sequence,
    _small_atan,
    _small_sin_cos,
    _small_tan,
    _wrap,
)
from carrot_mav.lab.sweep_kernel_metrics import _distance, _record
from carrot_mav.lab.sweep_kernel_orbit import _away, _orbit_error, _orbit_law
from carrot_mav.lab.sweep_kernel_sensors import _measure


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _line_law(S, P, i, legs, g, psi, speed):
    d_n, d_e = S[i, NORTH] - legs[g, A_N], S[i, EAST] - legs[g, A_E]
    c, sn = legs[g, COS], legs[g, SIN]
    along = d_n * c + d_e * sn
    e = -d_n * sn + d_e * c
    reach = along + max(P[i, LOOK_M], P[i, LOOK_T] * speed)
    psi_d = math.atan2((legs[g, A_E] + reach * sn) - S[i, EAST], (legs[g, A_N] + reach * c) - S[i, NORTH])
    lim, theta = P[i, ICPT], legs[g, THETA]
    if lim < PI:
        psi_d = _wrap(theta + min(max(_wrap(psi_d - theta), -lim), lim))
    if legs[g, LENGTH] < 1e-6:
        to_n, to_e = legs[g, B_N] - S[i, NORTH], legs[g, B_E] - S[i, EAST]
        psi_d = math.atan2(to_e, to_n) if _norm(to_n, to_e) > 1e-6 else psi
        e = 0.0
    return psi_d, e


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _line_error(S, P, i, legs, g, fast, speed, view):
    """(course error, cross-track) on a line leg of some length: the angle from the direction
    of motion to the (capped) direction to the carrot, both in the leg's frame, one atan2 for
    the two bearings and their difference of ``_line_law`` (equal to rounding)."""
    d_n, d_e = S[i, NORTH] - legs[g, A_N], S[i, EAST] - legs[g, A_E]
    c, sn = legs[g, COS], legs[g, SIN]
    e = -d_n * sn + d_e * c
    delta = max(P[i, LOOK_M], P[i, LOOK_T] * speed)  # the carrot: delta along, -e across
    if fast and S[i, view[C_GS]] >= 1e-9:
        m_n, m_e = S[i, view[C_VN]], S[i, view[C_VE]]
    else:
        m_n, m_e = S[i, view[C_CH]], S[i, view[C_SH]]
    v_along, v_across = m_n * c + m_e * sn, -m_n * sn + m_e * c
    to_along, to_across = delta, -e
    if P[i, ICPT] < PI and abs(e) * P[i, COS_ICPT] > delta * P[i, SIN_ICPT]:  # beyond the intercept cap
        to_along, to_across = P[i, COS_ICPT], -math.copysign(P[i, SIN_ICPT], e)
    return _atan2(v_along * to_across - v_across * to_along, v_along * to_along + v_across * to_across), e


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _guide(S, P, i, legs, g, view, est):
    """(u, the turn rate as numerator and positive denominator, cross-track) of the carrot law
    on the law's inputs (the columns ``view``; ``est``: the reversal's wind is the estimate,
    else the truth's)."""
    gs, airspeed = S[i, view[C_GS]], S[i, view[C_AIRSPEED]]
    fast = gs >= P[i, MIN_GS]
    speed = gs if fast else max(max(airspeed, gs), 0.0)
    ff = 0.0
    if legs[g, IS_LINE] != 0.0 and legs[g, LENGTH] >= 1e-6:
        error, e = _line_error(S, P, i, legs, g, fast, speed, view)
    elif legs[g, IS_LINE] == 0.0 and P[i, TANGENT] != 0.0 and _away(S, i, legs, g):
        error, e, ff = _orbit_error(S, P, i, legs, g, fast, speed, view)
    else:
        psi = _course(S, i, view) if fast else S[i, view[C_HEADING]]
        if legs[g, IS_LINE] != 0.0:
            psi_d, e = _line_law(S, P, i, legs, g, psi, speed)
        else:
            psi_d, e, ff = _orbit_law(S, P, i, legs, g, psi, speed)
        error = _wrap(psi_d - psi)
    if P[i, REV] != 0.0 and abs(error) > UPWIND_ERROR_RAD:
        psi_d = (_course(S, i, view) if fast else S[i, view[C_HEADING]]) + error  # the desired course
        wind_n, wind_e = S[i, EST_N], S[i, EST_E]
        if not est:  # gs cos(course) - airspeed cos(heading)
            wind_n, wind_e = S[i, VN] - S[i, AIRSPEED] * S[i, CH], S[i, VE] - S[i, AIRSPEED] * S[i, SH]
        cross = -wind_n * math.sin(psi_d) + wind_e * math.cos(psi_d)
        if cross < -REVERSAL_MIN_CROSSWIND_M_S and error > 0.0:
            error = error - TWO_PI
        if cross > REVERSAL_MIN_CROSSWIND_M_S and error < 0.0:
            error = error + TWO_PI
    u = P[i, K1] * error * speed - P[i, K2] * e + ff
    u = min(max(u, -P[i, LIMIT]), P[i, LIMIT])
    if P[i, WRC] != 0.0 and fast:
        # cos(course - heading) = dot / gs, from the ground velocity and the heading's cosine and sine
        dot = S[i, view[C_VN]] * S[i, view[C_CH]] + S[i, view[C_VE]] * S[i, view[C_SH]]
        if gs >= 1e-9 and dot < 0.5 * gs:
            return u, u, max(airspeed, 1.0) * 0.5, e
        if gs >= 1e-9:
            return u, u * gs, max(airspeed, 1.0) * dot, e
        return u, u, max(airspeed, 1.0), e
    return u, u, max(speed, 1.0), e


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _bank(S, P, i, rate_n, rate_d, k):
    """core.model.step's bank (the atan of the commanded tan, clipped, lagged) for the turn rate
    ``rate_n`` / ``rate_d`` and its tan as a fraction, within rounding and with two divisions
    and no library call where the bank moves less than 0.1 rad: the commanded bank as the last
    plus the series atan of tan(difference) (from the two tans), the new tan from the last by
    the tan addition formula (recomputed every 64 steps)."""
    b0, t0, lim = S[i, BANK], S[i, TAN_BANK], P[i, M_BANK_LIMIT]
    top, bottom = max(S[i, AIRSPEED], 0.0) * rate_n, G * rate_d  # tan of the commanded bank: top / bottom
    if abs(top) >= P[i, M_TAN_LIMIT] * bottom:
        cmd = math.copysign(lim, top)
    else:
        q = bottom + top * t0
        z = (top - t0 * bottom) / q  # tan(cmd - b0) where q > 0
        cmd = min(max(b0 + _small_atan(z) if q > 0.0 and abs(z) <= 0.1 else math.atan(top / bottom), -lim), lim)
    bank = cmd + (b0 - cmd) * P[i, M_BANK_LAG] if P[i, M_BANK_TAU] > 0 else cmd
    d = bank - b0
    if abs(d) <= 0.1 and k % 64 != 63:
        td = _small_tan(d)
        return bank, t0 + td, 1.0 - t0 * td
    return bank, math.tan(bank), 1.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _step(S, P, i, legs, g, rate_n, rate_d, dt, k):
    """core.model.step with the lane's airframe. The heading's cosine and sine turn with it
    (two rotations by half the step's turn), recomputed from the heading every 64 steps."""
    v = S[i, AIRSPEED]
    bank, tan_n, tan_d = _bank(S, P, i, rate_n, rate_d, k)  # tan(bank) = tan_n / tan_d
    turn = 0.0 if v < 1e-3 else P[i, M_TURN_EFF] * G * tan_n / (v * tan_d)
    half = 0.5 * turn * dt
    mid = S[i, HEADING] + half
    S[i, BANK], S[i, TAN_BANK], S[i, HEADING] = bank, tan_n / tan_d, _wrap(S[i, HEADING] + turn * dt)
    if abs(half) <= 0.1 and k % 64 != 63:
        sq, cq = _small_sin_cos(half)
        cm, sm = S[i, CH] * cq - S[i, SH] * sq, S[i, SH] * cq + S[i, CH] * sq
        S[i, CH], S[i, SH] = cm * cq - sm * sq, sm * cq + cm * sq
    else:
        cm, sm = math.cos(mid), math.sin(mid)
        S[i, CH], S[i, SH] = math.cos(S[i, HEADING]), math.sin(S[i, HEADING])
    S[i, NORTH] = S[i, NORTH] + (v * cm + P[i, WN]) * dt
    S[i, EAST] = S[i, EAST] + (v * sm + P[i, WE]) * dt
    lagged = legs[g, L_ALT] + (S[i, ALT] - legs[g, L_ALT]) * P[i, M_ALT_LAG]
    max_change = P[i, M_CLIMB] * dt
    S[i, ALT] = S[i, ALT] + min(max(lagged - S[i, ALT], -max_change), max_change)
    target = legs[g, SPEED] if legs[g, SPEED] > 0 else P[i, CRUISE]
    S[i, AIRSPEED] = target + (v - target) * P[i, M_SPEED_LAG]
    _ground(S, P, i)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _lane_step(S, P, i, legs, W, lines, circles, rec, k, cfg, z, nz, view):
    """Step ``k`` of one lane (the numpy engine's loop body); False once the lane has stopped."""
    dt, steps, settle_s, fixed, alt_tol, lead_s = cfg[0], int(cfg[1]), cfg[2], cfg[3] != 0.0, cfg[4], cfg[5]
    est, est_wind = cfg[7] != 0.0, cfg[8] != 0.0
    t = k * dt
    if est:
        _measure(S, i, k, t, dt, z, nz)
    _sequence(S, P, i, legs, W, t, alt_tol, lead_s, view, est_wind)
    if S[i, COMPLETE] != 0.0 and math.isnan(S[i, COMPLETE_AT]):
        S[i, COMPLETE_AT] = t
    g = int(S[i, LEGNO])
    u, rate_n, rate_d, e = _guide(S, P, i, legs, g, view, est)
    captured = S[i, CAPTURED] != 0.0 or abs(e) < CAPTURE_M  # the path distance counts only from the capture
    _record(S, i, t, u, e, dt, _distance(S[i, NORTH], S[i, EAST], lines, circles) if captured else 0.0)
    if rec.shape[1] > 1:
        column = i + int(cfg[6])
        rec[0, k, column], rec[1, k, column] = S[i, NORTH], S[i, EAST]
    if k == steps:
        return False
    if not fixed and not math.isnan(S[i, COMPLETE_AT]) and t - S[i, COMPLETE_AT] >= settle_s:
        return False
    _step(S, P, i, legs, g, rate_n, rate_d, dt, k)
    return True


@njit(parallel=True, cache=True, error_model="numpy")
def fly_lanes(state, lanes, legs, wind, lines, circles, rec, cfg, workers, z, nz, view):
    """Every lane (rows of ``state`` and ``lanes``; ``wind``: lanes x legs anticipation, NaN =
    the calm rule), each to its end in turn, lane i on thread i mod ``workers``. Law inputs
    ``estimated`` (``cfg[7]``): ``z``, the white-noise rows (one per step), ``nz``, the biases,
    sigmas and filter constants (sweep_sensors.LaneSensors), ``view``: the columns the law reads
    (sweep_kernel.TRUTH_VIEW or MEASURED_VIEW); ``cfg[8]``: anticipation from the wind estimate."""
    n = state.shape[0]
    for w in prange(workers):
        for i in range(w, n, 2 * workers):
            j = i + workers  # a second lane flown alongside: the two lanes' steps overlap in the core
            a, b = True, j < n
            for k in range(int(cfg[1]) + 1):
                if a:
                    a = _lane_step(state, lanes, i, legs, wind, lines, circles, rec, k, cfg, z, nz, view)
                if b:
                    b = _lane_step(state, lanes, j, legs, wind, lines, circles, rec, k, cfg, z, nz, view)
                if not (a or b):
                    break
