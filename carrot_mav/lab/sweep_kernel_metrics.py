"""The compiled sweep kernel's metrics for one lane and step: the distance to the planned path
(sweep_numpy._distance_to_path) and the record of the step (sweep_numpy._record_step), inlined
into the lane loop of carrot_mav.lab.sweep_kernel_loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from carrot_mav.core.metrics import CAPTURE_M
from carrot_mav.lab.sweep_kernel import (
    CAPTURE_TIME,
    CAPTURED,
    EFFORT,
    FASTMATH,
    FINAL_E,
    LANE_STEPS,
    LAST_T,
    P_COUNT,
    P_MAX,
    P_SUM2,
    X_COUNT,
    X_MAX,
    X_SUM2,
)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _distance(n, e, lines, circles):
    """sweep_numpy._distance_to_path at one point."""
    best2, circle = np.inf, np.inf
    for j in range(lines.shape[0]):
        a_n, a_e, d_n, d_e, inverse = lines[j, 0], lines[j, 1], lines[j, 2], lines[j, 3], lines[j, 4]
        q_n, q_e = n - a_n, e - a_e
        if inverse > 0.0:
            t = min(max((q_n * d_n + q_e * d_e) * inverse, 0.0), 1.0)
            q_n, q_e = q_n - t * d_n, q_e - t * d_e
        best2 = min(best2, q_n * q_n + q_e * q_e)
    best = math.sqrt(best2)
    for j in range(circles.shape[0]):  # the root only where the circle may be nearer than ``best``
        q_n, q_e, r = n - circles[j, 0], e - circles[j, 1], circles[j, 2]
        q2, inner = q_n * q_n + q_e * q_e, max(r - best, 0.0)
        if inner * inner <= q2 <= (r + best) * (r + best):
            circle = min(circle, abs(math.sqrt(q2) - r))
    return min(best, circle)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _record(S, i, t, u, e, dt, dist):
    """sweep_numpy._record_step and the path metric for one lane."""
    if abs(e) < CAPTURE_M:
        S[i, CAPTURED] = 1.0
    if S[i, CAPTURED] != 0.0:
        if math.isnan(S[i, CAPTURE_TIME]):
            S[i, CAPTURE_TIME] = t
        S[i, X_SUM2] += e * e
        S[i, X_MAX] = max(S[i, X_MAX], abs(e))
        S[i, X_COUNT] += 1.0
        S[i, P_SUM2] += dist * dist
        S[i, P_MAX] = max(S[i, P_MAX], dist)
        S[i, P_COUNT] += 1.0
    S[i, FINAL_E] = e
    S[i, EFFORT] += u * u * dt
    S[i, LAST_T] = t
    S[i, LANE_STEPS] += 1.0
