"""The compiled sweep kernel's law inputs (``simulation.law_inputs: estimated``): one lane's
measurements, wind estimate and strong-wind hold filters at one step, as
carrot_mav.lab.sweep_sensors.read_lanes computes them for every lane (the numpy reference).
Imported only through carrot_mav.lab.sweep_numba, when numba is installed.
"""

from __future__ import annotations

import math

from numba import njit

from carrot_mav.lab.sweep_kernel import (
    AIRSPEED,
    CH,
    EST_E,
    EST_N,
    FASTMATH,
    HEADING,
    HOLD_AIR,
    HOLD_AT,
    HOLD_E,
    HOLD_N,
    M_AIRSPEED,
    M_CH,
    M_GS,
    M_HEADING,
    M_SH,
    M_VE,
    M_VN,
    SH,
    VE,
    VN,
    _norm,
    _small_sin_cos,
    _wrap,
)

(AIR_BIAS, HEADING_BIAS, GV_SIGMA, AIR_SIGMA, HEADING_SIGMA, WIND_TAU, WIND_GAP, HOLD_TAU, HOLD_GAP,
 HOLD_RATIO) = range(10)
"""The entries of ``LaneSensors.params()`` (carrot_mav.lab.sweep_sensors)."""


@njit(cache=True, fastmath=FASTMATH, error_model="numpy", inline="always")
def _measure(S, i, k, t, dt, z, nz):
    """Step ``k`` at ``t`` [s] of lane ``i``: the measured ground velocity, airspeed and heading
    (row ``k`` of the white noise ``z``, the biases and sigmas of ``nz``; the measured heading's
    cosine and sine as the truth's turned by the heading error, as the model's step turns them), the filtered wind
    estimate (started at the first sample, k = 0) and the hold's filters and entry test."""
    vn = S[i, VN] + nz[GV_SIGMA] * z[k, 0]
    ve = S[i, VE] + nz[GV_SIGMA] * z[k, 1]
    air = max(S[i, AIRSPEED] + nz[AIR_BIAS] + nz[AIR_SIGMA] * z[k, 2], 0.0)
    off = nz[HEADING_SIGMA] * z[k, 3]
    heading = _wrap(S[i, HEADING] + nz[HEADING_BIAS] + off)
    off += nz[HEADING_BIAS]
    if abs(off) <= 0.1:  # the truth's cosine and sine turned by the error (a series: within rounding)
        so, co = _small_sin_cos(off)
        ch, sh = S[i, CH] * co - S[i, SH] * so, S[i, SH] * co + S[i, CH] * so
    else:
        ch, sh = math.cos(heading), math.sin(heading)
    S[i, M_VN], S[i, M_VE], S[i, M_GS] = vn, ve, _norm(vn, ve)
    S[i, M_HEADING], S[i, M_CH], S[i, M_SH], S[i, M_AIRSPEED] = heading, ch, sh, air
    raw_n, raw_e = vn - air * ch, ve - air * sh
    gap = t - (k - 1) * dt
    if k == 0 or not 0.0 <= gap <= nz[WIND_GAP]:
        S[i, EST_N], S[i, EST_E] = raw_n, raw_e
    else:
        alpha = gap / (nz[WIND_TAU] + gap)
        S[i, EST_N] = S[i, EST_N] + alpha * (raw_n - S[i, EST_N])
        S[i, EST_E] = S[i, EST_E] + alpha * (raw_e - S[i, EST_E])
    if k == 0 or not 0.0 <= gap <= nz[HOLD_GAP]:
        S[i, HOLD_N], S[i, HOLD_E], S[i, HOLD_AIR] = S[i, EST_N], S[i, EST_E], air
    else:
        alpha = gap / (nz[HOLD_TAU] + gap)  # the airspeed's too: its clipped step is the gap here
        S[i, HOLD_N] = S[i, HOLD_N] + alpha * (S[i, EST_N] - S[i, HOLD_N])
        S[i, HOLD_E] = S[i, HOLD_E] + alpha * (S[i, EST_E] - S[i, HOLD_E])
        S[i, HOLD_AIR] = S[i, HOLD_AIR] + alpha * (air - S[i, HOLD_AIR])
    if math.isnan(S[i, HOLD_AT]):  # |hold wind| / hold airspeed >= the ratio, squared (no root, no division)
        bound = nz[HOLD_RATIO] * S[i, HOLD_AIR]
        hold2 = S[i, HOLD_N] * S[i, HOLD_N] + S[i, HOLD_E] * S[i, HOLD_E]
        if not S[i, HOLD_AIR] > 0.0 or nz[HOLD_RATIO] <= 0.0 or hold2 >= bound * bound:
            S[i, HOLD_AT] = t
