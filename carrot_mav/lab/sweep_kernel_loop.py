"""The compiled sweep kernel, continued: the carrot law (sweep_step.guide_lanes), the model
(sweep_step.step_lanes), the metrics (sweep._record_step, sweep.metrics_block) and one lane's
whole flight (sweep._run_numpy's loop), lanes dealt out in turn to the threads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from carrot_mav.core.geo import GRAVITY_M_S2 as G
from carrot_mav.core.guidance import REVERSAL_ERROR_RAD, REVERSAL_MIN_CROSSWIND_M_S
from carrot_mav.core.metrics import CAPTURE_M
from carrot_mav.lab.sweep_kernel import (
    A_E,
    A_N,
    AIRSPEED,
    ALT,
    B_E,
    B_N,
    BANK,
    C_E,
    C_N,
    CAPTURE_TIME,
    CAPTURED,
    CFF,
    COMPLETE,
    COMPLETE_AT,
    COS,
    COURSE,
    CRUISE,
    DIR,
    EAST,
    EFFORT,
    FINAL_E,
    GS,
    HEADING,
    ICPT,
    IS_LINE,
    K1,
    K2,
    L_ALT,
    LANE_STEPS,
    LAST_T,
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
    M_TURN_EFF,
    MIN_GS,
    NORTH,
    ORB_LAM,
    P_COUNT,
    P_MAX,
    P_SUM2,
    PI,
    RADIUS,
    REV,
    SIN,
    SPEED,
    TANGENT,
    THETA,
    TWO_PI,
    WE,
    WN,
    WRC,
    X_COUNT,
    X_MAX,
    X_SUM2,
    _ground,
    _sequence,
    _wrap,
)


@njit(cache=True)
def _line_law(s, p, lg, psi, speed):
    d_n, d_e = s[NORTH] - lg[A_N], s[EAST] - lg[A_E]
    c, sn = lg[COS], lg[SIN]
    along = d_n * c + d_e * sn
    e = -d_n * sn + d_e * c
    reach = along + max(p[LOOK_M], p[LOOK_T] * speed)
    psi_d = math.atan2((lg[A_E] + reach * sn) - s[EAST], (lg[A_N] + reach * c) - s[NORTH])
    lim, theta = p[ICPT], lg[THETA]
    if lim < PI:
        psi_d = _wrap(theta + min(max(_wrap(psi_d - theta), -lim), lim))
    if lg[LENGTH] < 1e-6:
        to_n, to_e = lg[B_N] - s[NORTH], lg[B_E] - s[EAST]
        psi_d = math.atan2(to_e, to_n) if math.hypot(to_n, to_e) > 1e-6 else psi
        e = 0.0
    return psi_d, e


@njit(cache=True)
def _orbit_law(s, p, lg, psi, speed):
    d, r = lg[DIR], lg[RADIUS]
    d_n, d_e = s[NORTH] - lg[C_N], s[EAST] - lg[C_E]
    dist = math.hypot(d_n, d_e)
    away = dist > 1e-6
    e = d * (r - dist)
    phi = math.atan2(d_e, d_n) if away else psi
    cff = p[CFF] != 0.0
    if p[TANGENT] == 0.0:  # the angle-lookahead law
        lam = p[ORB_LAM]
        target = phi + d * lam if away else psi
        psi_v = math.atan2((lg[C_E] + r * math.sin(target)) - s[EAST], (lg[C_N] + r * math.cos(target)) - s[NORTH])
        if cff:
            return _wrap(psi_v - d * 0.5 * lam), e, d * speed * speed / r
        return psi_v, e, 0.0
    tangent = (phi if away else psi - d * 0.5 * PI) + d * 0.5 * PI
    delta = max(p[LOOK_M], p[LOOK_T] * speed)
    intercept = max(min(math.atan2(dist - r, delta) * 1.0, p[ICPT]), -p[ICPT])
    psi_t = _wrap(tangent + d * intercept)
    if not cff:
        return psi_t, e, 0.0
    v_t = max(speed * math.cos(psi - tangent), 0.0)
    return psi_t, e, d * speed * v_t / max(0.5 * r, dist)


@njit(cache=True)
def _guide(s, p, lg):
    """(u, rate, cross-track) of the carrot law."""
    fast = s[GS] >= p[MIN_GS]
    psi = s[COURSE] if fast else s[HEADING]
    speed = s[GS] if fast else max(max(s[AIRSPEED], s[GS]), 0.0)
    if lg[IS_LINE] != 0.0:
        psi_d, e = _line_law(s, p, lg, psi, speed)
        ff = 0.0
    else:
        psi_d, e, ff = _orbit_law(s, p, lg, psi, speed)
    error = _wrap(psi_d - psi)
    if p[REV] != 0.0 and abs(error) > REVERSAL_ERROR_RAD:
        wind_n = s[GS] * math.cos(s[COURSE]) - s[AIRSPEED] * math.cos(s[HEADING])
        wind_e = s[GS] * math.sin(s[COURSE]) - s[AIRSPEED] * math.sin(s[HEADING])
        cross = -wind_n * math.sin(psi) + wind_e * math.cos(psi)
        if cross > REVERSAL_MIN_CROSSWIND_M_S and error > 0.0:
            error = error - TWO_PI
        if cross < -REVERSAL_MIN_CROSSWIND_M_S and error < 0.0:
            error = error + TWO_PI
    u = p[K1] * error * speed - p[K2] * e + ff
    u = min(max(u, -p[LIMIT]), p[LIMIT])
    if p[WRC] != 0.0 and fast:
        rate = u / (max(s[AIRSPEED], 1.0) * max(math.cos(s[COURSE] - s[HEADING]), 0.5))
    else:
        rate = u / max(speed, 1.0)
    return u, rate, e


@njit(cache=True)
def _step(s, p, lg, rate, dt):
    """core.model.step with the lane's airframe."""
    v = s[AIRSPEED]
    bank_cmd = math.atan(max(v, 0.0) * rate / G)
    bank_cmd = min(max(bank_cmd, -p[M_BANK_LIMIT]), p[M_BANK_LIMIT])
    bank = bank_cmd + (s[BANK] - bank_cmd) * p[M_BANK_LAG] if p[M_BANK_TAU] > 0 else bank_cmd
    turn = 0.0 if v < 1e-3 else p[M_TURN_EFF] * G * math.tan(bank) / v
    mid = s[HEADING] + 0.5 * turn * dt
    s[BANK], s[HEADING] = bank, _wrap(s[HEADING] + turn * dt)
    s[NORTH] = s[NORTH] + (v * math.cos(mid) + p[WN]) * dt
    s[EAST] = s[EAST] + (v * math.sin(mid) + p[WE]) * dt
    lagged = lg[L_ALT] + (s[ALT] - lg[L_ALT]) * p[M_ALT_LAG]
    max_change = p[M_CLIMB] * dt
    s[ALT] = s[ALT] + min(max(lagged - s[ALT], -max_change), max_change)
    target = lg[SPEED] if lg[SPEED] > 0 else p[CRUISE]
    s[AIRSPEED] = target + (v - target) * p[M_SPEED_LAG]
    _ground(s, p)


@njit(cache=True)
def _distance(n, e, lines, circles):
    """sweep._distance_to_path at one point."""
    best2, circle = np.inf, np.inf
    for j in range(lines.shape[0]):
        a_n, a_e, d_n, d_e, length2 = lines[j, 0], lines[j, 1], lines[j, 2], lines[j, 3], lines[j, 4]
        q_n, q_e = n - a_n, e - a_e
        if length2 >= 1e-12:
            t = min(max((q_n * d_n + q_e * d_e) / length2, 0.0), 1.0)
            q_n, q_e = q_n - t * d_n, q_e - t * d_e
        best2 = min(best2, q_n * q_n + q_e * q_e)
    for j in range(circles.shape[0]):
        circle = min(circle, abs(math.hypot(n - circles[j, 0], e - circles[j, 1]) - circles[j, 2]))
    return min(math.sqrt(best2), circle)


@njit(cache=True)
def _record(s, t, u, e, dt, dist):
    """sweep._record_step and the path metric for one lane."""
    if abs(e) < CAPTURE_M:
        s[CAPTURED] = 1.0
    if s[CAPTURED] != 0.0:
        if math.isnan(s[CAPTURE_TIME]):
            s[CAPTURE_TIME] = t
        s[X_SUM2] += e * e
        s[X_MAX] = max(s[X_MAX], abs(e))
        s[X_COUNT] += 1.0
        s[P_SUM2] += dist * dist
        s[P_MAX] = max(s[P_MAX], dist)
        s[P_COUNT] += 1.0
    s[FINAL_E] = e
    s[EFFORT] += u * u * dt
    s[LAST_T] = t
    s[LANE_STEPS] += 1.0


@njit(cache=True)
def _fly_lane(s, p, legs, wind, lines, circles, rec, lane, cfg):
    """One lane from the start to its settling (or the time limit); ``rec``: (2, steps + 1,
    lanes) positions, written when it has more than one step."""
    dt, steps, settle_s, fixed, alt_tol, lead_s = cfg[0], int(cfg[1]), cfg[2], cfg[3] != 0.0, cfg[4], cfg[5]
    record = rec.shape[1] > 1
    for k in range(steps + 1):
        t = k * dt
        _sequence(s, p, legs, wind, t, alt_tol, lead_s)
        if s[COMPLETE] != 0.0 and math.isnan(s[COMPLETE_AT]):
            s[COMPLETE_AT] = t
        lg = legs[int(s[LEGNO])]
        u, rate, e = _guide(s, p, lg)
        _record(s, t, u, e, dt, _distance(s[NORTH], s[EAST], lines, circles))
        if record:
            rec[0, k, lane], rec[1, k, lane] = s[NORTH], s[EAST]
        if k == steps:
            break
        if not fixed and not math.isnan(s[COMPLETE_AT]) and t - s[COMPLETE_AT] >= settle_s:
            break
        _step(s, p, lg, rate, dt)


@njit(parallel=True, cache=True)
def fly_lanes(state, lanes, legs, wind, lines, circles, rec, cfg, workers):
    """Every lane (rows of ``state`` and ``lanes``; ``wind``: lanes x legs anticipation, NaN =
    the calm rule), lane i on thread i mod ``workers``."""
    n = state.shape[0]
    for w in prange(workers):
        for i in range(w, n, workers):
            _fly_lane(state[i], lanes[i], legs, wind[i], lines, circles, rec, i, cfg)
