"""The compiled sweep kernel (numba; the optional ``fast`` extra): one lane's whole flight as a
scalar loop, lanes shared among threads. Step for step the numpy engine (the reference):
the sequencer of carrot_mav.lab.sweep_sequencing, the law and the model of
carrot_mav.lab.sweep_step, the metrics of carrot_mav.lab.sweep, in the same order and the
same arithmetic (no fast-math), so the two agree to rounding (tests/test_sweep_numba.py).

Lane state, lane settings and legs are rows of float matrices; the column numbers are the
names below. Imported only through carrot_mav.lab.sweep_numba, when numba is installed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from carrot_mav.core.completion import REACH_MIN_M
from carrot_mav.core.sequencer import LOITER_EXIT_LATE_RAD

STATE = ("north", "east", "alt", "heading", "airspeed", "bank", "gs", "course", "leg", "pend", "missed",
         "leg_start", "orbit_phi", "turned", "complete", "complete_at", "capture_time", "captured", "x_sum2",
         "x_max", "x_count", "p_sum2", "p_max", "p_count", "final_e", "effort", "last_t", "lane_steps")
LANE = ("lookahead_m", "lookahead_time_s", "k1", "k2", "orbit_lookahead_rad", "intercept_limit_rad",
        "min_ground_speed_m_s", "limit", "curvature_feedforward", "orbit_tangent", "wind_rate_correction",
        "reversal_upwind", "ta", "oe", "la", "wn", "we", "m_bank_limit", "m_bank_tau", "m_bank_lag",
        "m_turn_eff", "m_alt_lag", "m_climb", "m_speed_lag", "cruise", "rho_k")
LEG = ("is_line", "a_n", "a_e", "b_n", "b_e", "length", "theta", "cos", "sin", "c_n", "c_e", "radius", "dir",
       "acc", "alt", "speed", "exit", "exit_value", "turn_tan", "cap", "entry", "entry_r", "exit_bearing")
(NORTH, EAST, ALT, HEADING, AIRSPEED, BANK, GS, COURSE, LEGNO, PEND, MISSED, LEG_START, ORBIT_PHI, TURNED,
 COMPLETE, COMPLETE_AT, CAPTURE_TIME, CAPTURED, X_SUM2, X_MAX, X_COUNT, P_SUM2, P_MAX, P_COUNT, FINAL_E,
 EFFORT, LAST_T, LANE_STEPS) = range(len(STATE))
(LOOK_M, LOOK_T, K1, K2, ORB_LAM, ICPT, MIN_GS, LIMIT, CFF, TANGENT, WRC, REV, TA, OE, LA, WN, WE,
 M_BANK_LIMIT, M_BANK_TAU, M_BANK_LAG, M_TURN_EFF, M_ALT_LAG, M_CLIMB, M_SPEED_LAG, CRUISE, RHO_K) = range(len(LANE))
(IS_LINE, A_N, A_E, B_N, B_E, LENGTH, THETA, COS, SIN, C_N, C_E, RADIUS, DIR, ACC, L_ALT, SPEED, EXIT,
 EXIT_VALUE, TURN_TAN, CAP, ENTRY, ENTRY_R, EXIT_BEARING) = range(len(LEG))
TURNS, TIME, ALTITUDE, NEVER = 1.0, 2.0, 3.0, 4.0  # sweep_lanes.EXIT_CODES
PI, TWO_PI, HALF_PI = math.pi, 2.0 * math.pi, 0.5 * math.pi


@njit(cache=True)
def _wrap(a):
    w = np.fmod(a + PI, TWO_PI)
    if w <= 0.0:
        w += TWO_PI
    return w - PI


@njit(cache=True)
def _half(acc):
    return acc if acc >= REACH_MIN_M else REACH_MIN_M


@njit(cache=True)
def _ground(s, p):
    vn = s[AIRSPEED] * math.cos(s[HEADING]) + p[WN]
    ve = s[AIRSPEED] * math.sin(s[HEADING]) + p[WE]
    s[GS] = math.hypot(vn, ve)
    s[COURSE] = s[HEADING] if s[GS] < 1e-9 else math.atan2(ve, vn)


@njit(cache=True)
def _seq_speed(s, p, lg):
    if s[GS] != 0.0:
        return s[GS]
    return lg[SPEED] if lg[SPEED] > 0 else p[CRUISE]


@njit(cache=True)
def _line_done(s, p, lg, wind, lead_s):
    to_n, to_e = lg[B_N] - s[NORTH], lg[B_E] - s[EAST]
    done = math.hypot(to_n, to_e) <= lg[ACC] or lg[LENGTH] < 1e-6
    speed = _seq_speed(s, p, lg)
    rho = speed * speed * p[RHO_K]
    if p[OE] != 0.0 and lg[ENTRY] != 0.0:
        done = done or math.hypot(s[NORTH] - lg[C_N], s[EAST] - lg[C_E]) <= lg[ENTRY_R] + rho
    remaining = to_n * lg[COS] + to_e * lg[SIN]
    anticipation = 0.0
    if p[TA] != 0.0 and lg[TURN_TAN] > 0:
        anticipation = rho * lg[TURN_TAN] if math.isnan(wind) else wind
        if lead_s > 0.0:
            anticipation = lead_s * speed + anticipation
        anticipation = min(anticipation, lg[CAP])
    return done or remaining <= anticipation


@njit(cache=True)
def _orbit_done(s, p, lg, t, alt_tol):
    phi = math.atan2(s[EAST] - lg[C_E], s[NORTH] - lg[C_N])
    if not math.isnan(s[ORBIT_PHI]):
        s[TURNED] = s[TURNED] + lg[DIR] * _wrap(phi - s[ORBIT_PHI])
    s[ORBIT_PHI] = phi
    kind, value = lg[EXIT], lg[EXIT_VALUE]
    met = ((kind == TURNS and s[TURNED] >= TWO_PI * value - 1e-9) or (kind == TIME and t - s[LEG_START] >= value)
           or (kind == ALTITUDE and abs(s[ALT] - value) <= alt_tol))
    if not met or p[LA] == 0.0 or math.isnan(lg[EXIT_BEARING]):
        return met
    speed = _seq_speed(s, p, lg)
    rho = speed * speed * p[RHO_K]
    ahead = _wrap(lg[DIR] * (lg[EXIT_BEARING] - phi))
    ahead_max = min(rho / max(lg[RADIUS], 1e-9), HALF_PI)
    return -LOITER_EXIT_LATE_RAD <= ahead and ahead <= ahead_max


@njit(cache=True)
def _judge(s, p, lg, last):
    closing = s[PEND] >= 0
    if closing:
        s[MISSED] += 1.0
    speed = _seq_speed(s, p, lg)
    reach = lg[ENTRY_R] + max(_half(lg[ACC]), speed * speed * p[RHO_K]) if lg[ENTRY] != 0.0 else 0.0
    to_n, to_e = lg[B_N] - s[NORTH], lg[B_E] - s[EAST]
    o_n, o_e = lg[C_N] - s[NORTH], lg[C_E] - s[EAST]
    half = _half(lg[ACC])
    remaining = to_n * lg[COS] + to_e * lg[SIN]
    across = to_n * lg[SIN] - to_e * lg[COS]
    ok = ((remaining <= lg[CAP] and remaining >= -half and abs(across) <= half)
          or to_n * to_n + to_e * to_e <= half * half or (reach > 0.0 and o_n * o_n + o_e * o_e <= reach * reach))
    judged = lg[IS_LINE] != 0.0 and not ok
    if judged and last:
        s[MISSED] += 1.0
    if judged and not last:
        s[PEND] = s[LEGNO]
    elif closing:
        s[PEND] = -1.0


@njit(cache=True)
def _sequence(s, p, legs, wind, t, alt_tol, lead_s):
    """sweep_sequencing.sequence_lanes for one lane."""
    n = legs.shape[0]
    if s[PEND] >= 0:
        q = legs[int(s[PEND])]
        if math.hypot(q[B_N] - s[NORTH], q[B_E] - s[EAST]) <= _half(q[ACC]):
            s[PEND] = -1.0
    for _ in range(16):
        if math.isnan(s[LEG_START]):
            s[LEG_START] = t
        leg = int(s[LEGNO])
        lg = legs[leg]
        if lg[EXIT] == NEVER:
            break
        if lg[IS_LINE] != 0.0:
            done = _line_done(s, p, lg, wind[leg], lead_s)
        else:
            done = _orbit_done(s, p, lg, t, alt_tol)
        if not done:
            break
        _judge(s, p, lg, legs[min(leg + 1, n - 1), EXIT] == NEVER)
        s[LEGNO], s[LEG_START], s[ORBIT_PHI], s[TURNED] = leg + 1.0, np.nan, np.nan, 0.0
    s[COMPLETE] = 1.0 if int(s[LEGNO]) == n - 1 else 0.0
