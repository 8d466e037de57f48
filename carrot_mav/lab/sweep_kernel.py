"""The compiled sweep kernel (numba; the optional ``fast`` extra): one lane's whole flight as a
scalar loop, lanes shared among threads. Step for step the numpy engine (the reference):
the law inputs of carrot_mav.lab.sweep_sensors (carrot_mav.lab.sweep_kernel_sensors), the
sequencer of carrot_mav.lab.sweep_sequencing, the law and the model of
carrot_mav.lab.sweep_step, the metrics of carrot_mav.lab.sweep_numpy, in the same order. Five
shortcuts, each within rounding: square roots for hypot; the heading's cosine and sine turned
by a short series each step (recomputed every 64 steps) instead of four library calls, and the
measured heading's turned from them by the heading error; cos(course - heading) from the
velocity; on a line leg the course error as one atan2 in the leg's frame instead of the
course, the bearing to the carrot and three wraps (``_line_error``). The two engines agree to
about 1e-12 (tests/test_sweep_numba.py). The law and the sequencer read their inputs through
a view (``TRUTH_VIEW`` or ``MEASURED_VIEW``: which columns hold them); the model reads the truth.

Lane state, lane settings and legs are rows of float matrices; the column numbers are the
names below. Imported only through carrot_mav.lab.sweep_numba, when numba is installed.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from carrot_mav.core.completion import REACH_MIN_M
from carrot_mav.core.sequencer import LOITER_EXIT_LATE_RAD

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
"""LLVM's fast-math flags the kernel is compiled with: reassociation, reciprocals, fused
multiply-add, approximate library functions, no signed zeros; not "nnan" / "ninf", since the
kernel keeps NaN as its "not yet" marker. About 20 % more lane-steps per CPU second
(bench/sweep_throughput.py), agreement with the scalar simulator still within 1e-13 m."""

STATE = ("north", "east", "alt", "heading", "airspeed", "bank", "gs", "course", "vn", "ve", "ch", "sh", "leg",
         "pend", "missed", "leg_start", "orbit_phi", "turned", "complete", "complete_at", "capture_time", "captured",
         "x_sum2", "x_max", "x_count", "p_sum2", "p_max", "p_count", "final_e", "effort", "last_t", "lane_steps",
         "m_gs", "m_vn", "m_ve", "m_heading", "m_ch", "m_sh", "m_airspeed", "est_n", "est_e", "hold_n", "hold_e",
         "hold_air", "hold_at", "tan_bank")
"""The lane state's columns; ``m_*``: this step's measurements, ``est_*``: the wind estimate,
``hold_*``: the strong-wind hold's filters (law inputs ``estimated``, carrot_mav.lab.sweep_sensors);
``tan_bank``: tan of the bank (turned with it, recomputed every 64 steps)."""
LANE = ("lookahead_m", "lookahead_time_s", "k1", "k2", "orbit_lookahead_rad", "intercept_limit_rad",
        "min_ground_speed_m_s", "limit", "curvature_feedforward", "orbit_tangent", "wind_rate_correction",
        "reversal_upwind", "ta", "oe", "la", "wn", "we", "m_bank_limit", "m_bank_tau", "m_bank_lag",
        "m_turn_eff", "m_alt_lag", "m_climb", "m_speed_lag", "cruise", "rho_k", "cos_icpt", "sin_icpt", "accel",
        "m_tan_limit")
LEG = ("is_line", "a_n", "a_e", "b_n", "b_e", "length", "theta", "cos", "sin", "c_n", "c_e", "radius", "dir",
       "acc", "alt", "speed", "exit", "exit_value", "turn_tan", "cap", "entry", "entry_r", "exit_bearing",
       "next_theta", "turn_tan_full", "next_cos", "next_sin", "turn", "det")
(NORTH, EAST, ALT, HEADING, AIRSPEED, BANK, GS, COURSE, VN, VE, CH, SH, LEGNO, PEND, MISSED, LEG_START, ORBIT_PHI,
 TURNED, COMPLETE, COMPLETE_AT, CAPTURE_TIME, CAPTURED, X_SUM2, X_MAX, X_COUNT, P_SUM2, P_MAX, P_COUNT, FINAL_E,
 EFFORT, LAST_T, LANE_STEPS, M_GS, M_VN, M_VE, M_HEADING, M_CH, M_SH, M_AIRSPEED, EST_N, EST_E, HOLD_N, HOLD_E,
 HOLD_AIR, HOLD_AT, TAN_BANK) = range(len(STATE))
(LOOK_M, LOOK_T, K1, K2, ORB_LAM, ICPT, MIN_GS, LIMIT, CFF, TANGENT, WRC, REV, TA, OE, LA, WN, WE,
 M_BANK_LIMIT, M_BANK_TAU, M_BANK_LAG, M_TURN_EFF, M_ALT_LAG, M_CLIMB, M_SPEED_LAG, CRUISE, RHO_K, COS_ICPT,
 SIN_ICPT, ACCEL, M_TAN_LIMIT) = range(len(LANE))
(IS_LINE, A_N, A_E, B_N, B_E, LENGTH, THETA, COS, SIN, C_N, C_E, RADIUS, DIR, ACC, L_ALT, SPEED, EXIT,
 EXIT_VALUE, TURN_TAN, CAP, ENTRY, ENTRY_R, EXIT_BEARING, NEXT_THETA, TURN_TAN_FULL, NEXT_COS, NEXT_SIN, TURN,
 DET) = range(len(LEG))
LEG_DERIVED = 4
"""The last columns of LEG, not in the leg table: the next leg's cos and sin, the turn onto it
(wrapped) and its sine (sweep_numba computes them)."""
TRUTH_VIEW = (GS, VN, VE, HEADING, CH, SH, AIRSPEED)
MEASURED_VIEW = (M_GS, M_VN, M_VE, M_HEADING, M_CH, M_SH, M_AIRSPEED)
"""The columns the law and the sequencer read (ground speed, ground velocity, heading, its cosine
and sine, airspeed): the model's own (``truth``) or this step's measurements (``estimated``)."""
C_GS, C_VN, C_VE, C_HEADING, C_CH, C_SH, C_AIRSPEED = range(7)
TURNS, TIME, ALTITUDE, NEVER = 1.0, 2.0, 3.0, 4.0  # sweep_lanes.EXIT_CODES
PI, TWO_PI, HALF_PI = math.pi, 2.0 * math.pi, 0.5 * math.pi


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _wrap(a):
    """angles.wrap_pi_array, bit for bit: fmod(w, 2 pi) is w itself, or w -/+ 2 pi exactly,
    for w within (-2 pi, 4 pi], so the library call is made only outside that."""
    w = a + PI
    if 0.0 < w <= TWO_PI:
        return w - PI
    if TWO_PI < w <= 2.0 * TWO_PI:
        return (w - TWO_PI) - PI
    if -TWO_PI < w <= 0.0:
        return (w + TWO_PI) - PI
    w = np.fmod(w, TWO_PI)
    if w <= 0.0:
        w += TWO_PI
    return w - PI


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _half(acc):
    return acc if acc >= REACH_MIN_M else REACH_MIN_M


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _norm(x, y):
    """hypot without its overflow care (the kernel's lengths are far from overflow)."""
    return math.sqrt(x * x + y * y)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _within(x, y, r):
    """hypot(x, y) <= r, on squares (no square root; the same but at rounding's distance of r)."""
    return r >= 0.0 and x * x + y * y <= r * r


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _small_sin_cos(x):
    """sin x, cos x for |x| <= 0.1 by their series (to x^9 and x^10: below 1e-18). The series
    here are summed in pairs of terms (Estrin's scheme): fewer dependent steps than Horner's."""
    w = x * x
    w2 = w * w
    w4 = w2 * w2
    sin = x * ((1.0 - w * (1.0 / 6.0)) + w2 * ((1.0 / 120.0 - w * (1.0 / 5040.0)) + w2 * (1.0 / 362880.0)))
    cos = ((1.0 - w * 0.5) + w2 * (1.0 / 24.0 - w * (1.0 / 720.0))
           + w4 * (1.0 / 40320.0 - w * (1.0 / 3628800.0)))
    return sin, cos


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _small_tan(x):
    """tan x for |x| <= 0.1 by its series (to x^13: the rest below 2e-17 of it)."""
    w = x * x
    w2 = w * w
    low = (1.0 + w * (1.0 / 3.0)) + w2 * (2.0 / 15.0 + w * (17.0 / 315.0))
    high = (62.0 / 2835.0 + w * (1382.0 / 155925.0)) + w2 * (21844.0 / 6081075.0)
    return x * (low + (w2 * w2) * high)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _small_atan(x):
    """atan x for |x| <= 0.1 by its series (to x^15: the rest below 1e-17 of it)."""
    w = x * x
    w2 = w * w
    low = (1.0 - w * (1.0 / 3.0)) + w2 * (1.0 / 5.0 - w * (1.0 / 7.0))
    high = (1.0 / 9.0 - w * (1.0 / 11.0)) + w2 * (1.0 / 13.0 - w * (1.0 / 15.0))
    return x * (low + (w2 * w2) * high)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _atan2(y, x):
    """math.atan2 within rounding: the series of atan(y / x) where that is within 0.1 (x > 0)."""
    if x > 0.0 and abs(y) <= 0.1 * x:
        return _small_atan(y / x)
    return math.atan2(y, x)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _ground(S, P, i):
    """LaneState.ground, from the heading's cosine and sine (CH, SH); the course only where
    the law asks for it (``_course``)."""
    vn = S[i, AIRSPEED] * S[i, CH] + P[i, WN]
    ve = S[i, AIRSPEED] * S[i, SH] + P[i, WE]
    S[i, VN], S[i, VE], S[i, GS] = vn, ve, _norm(vn, ve)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _course(S, i, view):
    """The course the law sees (the columns ``view``: TRUTH_VIEW or MEASURED_VIEW)."""
    return S[i, view[C_HEADING]] if S[i, view[C_GS]] < 1e-9 else math.atan2(S[i, view[C_VE]], S[i, view[C_VN]])


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _seq_speed(S, P, i, legs, g, view):
    if S[i, view[C_GS]] != 0.0:
        return S[i, view[C_GS]]
    return legs[g, SPEED] if legs[g, SPEED] > 0 else P[i, CRUISE]


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _mod_two_pi(x):
    """x % (2 pi) as Python computes it, for |x| < 4 pi without the library call (exact steps)."""
    if 0.0 <= x < TWO_PI:
        return x
    if TWO_PI <= x < 2.0 * TWO_PI:
        return x - TWO_PI
    if -TWO_PI <= x < 0.0:
        return x + TWO_PI
    return x % TWO_PI


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _wind_turn(P, i, legs, g, wn, we):
    """sweep_lanes.wind_anticipation for one lane in the wind ``wn``, ``we`` [m/s]; NaN = the calm
    rule. The legs' cosines and sines from the leg matrix; those of the crab-corrected headings
    psi = theta - asin(x) as cos theta sqrt(1 - x^2) + sin theta x and so on (within rounding)."""
    c1, c2 = legs[g, THETA], legs[g, NEXT_THETA]
    va = legs[g, SPEED] if legs[g, SPEED] > 0 else P[i, CRUISE]
    det = legs[g, DET]
    s1, k1, s2, k2 = legs[g, SIN], legs[g, COS], legs[g, NEXT_SIN], legs[g, NEXT_COS]
    cross1, cross2 = -wn * s1 + we * k1, -wn * s2 + we * k2
    if not (legs[g, TURN_TAN] > 0 and abs(det) >= 1e-3 and max(abs(cross1), abs(cross2)) < 0.95 * va):
        return np.nan
    side = 1.0 if legs[g, TURN] >= 0.0 else -1.0
    x1, x2 = min(max(cross1 / va, -1.0), 1.0), min(max(cross2 / va, -1.0), 1.0)
    dpsi = _mod_two_pi(side * ((c2 - math.asin(x2)) - (c1 - math.asin(x1))))
    accel = P[i, ACCEL]
    radius, duration = va * va / accel, dpsi * va / accel
    r1, r2 = math.sqrt(1.0 - x1 * x1), math.sqrt(1.0 - x2 * x2)
    sin1, cos1 = s1 * r1 - k1 * x1, k1 * r1 + s1 * x1  # of psi1
    sin2, cos2 = s2 * r2 - k2 * x2, k2 * r2 + s2 * x2  # of psi2, the end heading (psi1 + side dpsi)
    d_n = side * radius * (sin2 - sin1) + wn * duration
    d_e = side * radius * (cos1 - cos2) + we * duration
    along = max((d_n * s2 - d_e * k2) / det, 0.0)
    return along * legs[g, TURN_TAN] / legs[g, TURN_TAN_FULL]


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _line_done(S, P, i, legs, g, wind, lead_s, view, est_wind):
    """``wind``: the lane's anticipation in its own wind (NaN: the calm rule); with ``est_wind``
    computed here from the wind estimate instead, only where it can end the leg (within the cap)."""
    to_n, to_e = legs[g, B_N] - S[i, NORTH], legs[g, B_E] - S[i, EAST]
    done = _within(to_n, to_e, legs[g, ACC]) or legs[g, LENGTH] < 1e-6
    speed = _seq_speed(S, P, i, legs, g, view)
    rho = speed * speed * P[i, RHO_K]
    if P[i, OE] != 0.0 and legs[g, ENTRY] != 0.0:
        done = done or _within(S[i, NORTH] - legs[g, C_N], S[i, EAST] - legs[g, C_E], legs[g, ENTRY_R] + rho)
    remaining = to_n * legs[g, COS] + to_e * legs[g, SIN]
    anticipation = 0.0
    if P[i, TA] != 0.0 and legs[g, TURN_TAN] > 0 and remaining <= legs[g, CAP]:
        if est_wind:
            wind = _wind_turn(P, i, legs, g, S[i, EST_N], S[i, EST_E])
        anticipation = rho * legs[g, TURN_TAN] if math.isnan(wind) else wind
        if lead_s > 0.0:
            anticipation = lead_s * speed + anticipation
        anticipation = min(anticipation, legs[g, CAP])
    return done or remaining <= anticipation


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _orbit_done(S, P, i, legs, g, t, alt_tol, view):
    phi = math.atan2(S[i, EAST] - legs[g, C_E], S[i, NORTH] - legs[g, C_N])
    if not math.isnan(S[i, ORBIT_PHI]):
        S[i, TURNED] = S[i, TURNED] + legs[g, DIR] * _wrap(phi - S[i, ORBIT_PHI])
    S[i, ORBIT_PHI] = phi
    kind, value = legs[g, EXIT], legs[g, EXIT_VALUE]
    met = ((kind == TURNS and S[i, TURNED] >= TWO_PI * value - 1e-9) or (kind == TIME and t - S[i, LEG_START] >= value)
           or (kind == ALTITUDE and abs(S[i, ALT] - value) <= alt_tol))
    if not met or P[i, LA] == 0.0 or math.isnan(legs[g, EXIT_BEARING]):
        return met
    speed = _seq_speed(S, P, i, legs, g, view)
    rho = speed * speed * P[i, RHO_K]
    ahead = _wrap(legs[g, DIR] * (legs[g, EXIT_BEARING] - phi))
    ahead_max = min(rho / max(legs[g, RADIUS], 1e-9), HALF_PI)
    return -LOITER_EXIT_LATE_RAD <= ahead and ahead <= ahead_max


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _judge(S, P, i, legs, g, last, view):
    closing = S[i, PEND] >= 0
    if closing:
        S[i, MISSED] += 1.0
    speed = _seq_speed(S, P, i, legs, g, view)
    reach = legs[g, ENTRY_R] + max(_half(legs[g, ACC]), speed * speed * P[i, RHO_K]) if legs[g, ENTRY] != 0.0 else 0.0
    to_n, to_e = legs[g, B_N] - S[i, NORTH], legs[g, B_E] - S[i, EAST]
    o_n, o_e = legs[g, C_N] - S[i, NORTH], legs[g, C_E] - S[i, EAST]
    half = _half(legs[g, ACC])
    remaining = to_n * legs[g, COS] + to_e * legs[g, SIN]
    across = to_n * legs[g, SIN] - to_e * legs[g, COS]
    ok = ((remaining <= legs[g, CAP] and remaining >= -half and abs(across) <= half)
          or to_n * to_n + to_e * to_e <= half * half or (reach > 0.0 and o_n * o_n + o_e * o_e <= reach * reach))
    judged = legs[g, IS_LINE] != 0.0 and not ok
    if judged and last:
        S[i, MISSED] += 1.0
    if judged and not last:
        S[i, PEND] = S[i, LEGNO]
    elif closing:
        S[i, PEND] = -1.0


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _sequence(S, P, i, legs, W, t, alt_tol, lead_s, view, est_wind):
    """sweep_sequencing.sequence_lanes for one lane, on the law's inputs (the columns ``view``)."""
    n = legs.shape[0]
    if S[i, PEND] >= 0:
        q = int(S[i, PEND])
        if _within(legs[q, B_N] - S[i, NORTH], legs[q, B_E] - S[i, EAST], _half(legs[q, ACC])):
            S[i, PEND] = -1.0
    for _ in range(16):
        if math.isnan(S[i, LEG_START]):
            S[i, LEG_START] = t
        g = int(S[i, LEGNO])
        if legs[g, EXIT] == NEVER:
            break
        if legs[g, IS_LINE] != 0.0:
            done = _line_done(S, P, i, legs, g, W[i, g], lead_s, view, est_wind)
        else:
            done = _orbit_done(S, P, i, legs, g, t, alt_tol, view)
        if not done:
            break
        _judge(S, P, i, legs, g, legs[min(g + 1, n - 1), EXIT] == NEVER, view)
        S[i, LEGNO], S[i, LEG_START], S[i, ORBIT_PHI], S[i, TURNED] = g + 1.0, np.nan, np.nan, 0.0
    S[i, COMPLETE] = 1.0 if int(S[i, LEGNO]) == n - 1 else 0.0
