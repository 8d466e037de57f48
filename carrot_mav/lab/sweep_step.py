"""One control step of the vectorised sweep for every lane: the carrot law (every option of
``CarrotGains``, as carrot_mav.core.guidance) gives the turn rate from the law's inputs
(carrot_mav.lab.sweep_sensors: measured and estimated, or the truth), and the point-mass model
(carrot_mav.core.model.step) moves the aircraft on the truth, on the lane arrays of
carrot_mav.lab.sweep_lanes.
"""

from __future__ import annotations

import math

import numpy as np

from carrot_mav.core.angles import wrap_pi_array
from carrot_mav.core.geo import GRAVITY_M_S2
from carrot_mav.core.guidance import REVERSAL_MIN_CROSSWIND_M_S, UPWIND_ERROR_RAD
from carrot_mav.lab.sweep_lanes import LaneState


def guide_lanes(st: LaneState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The carrot law for every lane: (u, rate, cross-track)."""
    tb, g = st.table, st.g
    leg = st.leg
    fast = st.l_gs >= g["min_ground_speed_m_s"]
    psi = np.where(fast, st.l_course, st.l_heading)
    speed = np.where(fast, st.l_gs, np.maximum(np.maximum(st.l_airspeed, st.l_gs), 0.0))
    psi_d, e, ff = np.empty(st.n), np.zeros(st.n), np.zeros(st.n)
    line = tb.is_line[leg]
    idx = np.flatnonzero(line)
    if idx.size:
        psi_d[idx], e[idx] = _line_law(st, leg[idx], idx, psi[idx], speed[idx])
    idx = np.flatnonzero(~line)
    if idx.size:
        psi_d[idx], e[idx], ff[idx] = _orbit_law(st, leg[idx], idx, psi[idx], speed[idx])
    error = wrap_pi_array(psi_d - psi)
    rev = g["reversal_upwind"] & (np.abs(error) > UPWIND_ERROR_RAD)
    if rev.any():  # guidance._upwind_turn: the crosswind across the desired course
        wind_n, wind_e = st.l_wn, st.l_we  # the filtered estimate, else the truth's triangle
        if wind_n is None or wind_e is None:  # set together (sweep_sensors)
            wind_n = st.gs * np.cos(st.course) - st.airspeed * np.cos(st.heading)
            wind_e = st.gs * np.sin(st.course) - st.airspeed * np.sin(st.heading)
        cross = -wind_n * np.sin(psi_d) + wind_e * np.cos(psi_d)
        error = np.where(rev & (cross < -REVERSAL_MIN_CROSSWIND_M_S) & (error > 0.0), error - math.tau, error)
        error = np.where(rev & (cross > REVERSAL_MIN_CROSSWIND_M_S) & (error < 0.0), error + math.tau, error)
    u = g["k1"] * error * speed - g["k2"] * e + ff
    u = np.minimum(np.maximum(u, -g["limit"]), g["limit"])
    crab_cos = np.maximum(np.cos(st.l_course - st.l_heading), 0.5)
    rate = np.where(g["wind_rate_correction"] & fast, u / (np.maximum(st.l_airspeed, 1.0) * crab_cos),
                    u / np.maximum(speed, 1.0))
    return u, rate, e


def _line_law(st, leg, idx, psi, speed):
    tb, g = st.table, st.g
    p_n, p_e = st.north[idx], st.east[idx]
    a_n, a_e, c, s = tb.a_n[leg], tb.a_e[leg], tb.cos[leg], tb.sin[leg]
    d_n, d_e = p_n - a_n, p_e - a_e
    along = d_n * c + d_e * s
    e = -d_n * s + d_e * c
    delta = np.maximum(g["lookahead_m"][idx], g["lookahead_time_s"][idx] * speed)
    reach = along + delta
    psi_d = np.arctan2((a_e + reach * s) - p_e, (a_n + reach * c) - p_n)
    lim, theta = g["intercept_limit_rad"][idx], tb.theta[leg]
    capped = wrap_pi_array(theta + np.minimum(np.maximum(wrap_pi_array(psi_d - theta), -lim), lim))
    psi_d = np.where(lim < math.pi, capped, psi_d)
    short = tb.length[leg] < 1e-6
    if short.any():
        to_n, to_e = tb.b_n[leg] - p_n, tb.b_e[leg] - p_e
        point = np.where(np.hypot(to_n, to_e) > 1e-6, np.arctan2(to_e, to_n), psi)
        psi_d, e = np.where(short, point, psi_d), np.where(short, 0.0, e)
    return psi_d, e


def _orbit_law(st, leg, idx, psi, speed):
    tb, g = st.table, st.g
    d, r = tb.dir[leg], tb.radius[leg]
    c_n, c_e = tb.c_n[leg], tb.c_e[leg]
    p_n, p_e = st.north[idx], st.east[idx]
    d_n, d_e = p_n - c_n, p_e - c_e
    dist = np.hypot(d_n, d_e)
    away = dist > 1e-6
    e = d * (r - dist)
    # the angle-lookahead law
    lam = g["orbit_lookahead_rad"][idx]
    phi = np.where(away, np.arctan2(d_e, d_n), psi)
    target = np.where(away, phi + d * lam, psi)
    psi_v = np.arctan2((c_e + r * np.sin(target)) - p_e, (c_n + r * np.cos(target)) - p_n)
    cff = g["curvature_feedforward"][idx]
    psi_v = np.where(cff, wrap_pi_array(psi_v - d * 0.5 * lam), psi_v)
    ff_v = np.where(cff, d * speed * speed / r, 0.0)
    # the tangent law
    phi_t = np.where(away, phi, psi - d * 0.5 * math.pi)
    tangent = phi_t + d * 0.5 * math.pi
    delta = np.maximum(g["lookahead_m"][idx], g["lookahead_time_s"][idx] * speed)
    lim = g["intercept_limit_rad"][idx]
    intercept = np.maximum(np.minimum(np.arctan2(dist - r, delta) * 1.0, lim), -lim)
    psi_t = wrap_pi_array(tangent + d * intercept)
    v_t = np.maximum(speed * np.cos(psi - tangent), 0.0)
    ff_t = np.where(cff, d * speed * v_t / np.maximum(0.5 * r, dist), 0.0)
    tan_law = g["orbit_tangent"][idx]
    return np.where(tan_law, psi_t, psi_v), e, np.where(tan_law, ff_t, ff_v)


def step_lanes(st: LaneState, rate: np.ndarray) -> None:
    """carrot_mav.core.model.step for the active lanes (frozen lanes keep their state), each
    lane with its own airframe."""
    dt, tb = st.dt, st.table
    act = st.active
    v = st.airspeed
    bank_cmd = np.arctan(np.maximum(v, 0.0) * rate / GRAVITY_M_S2)
    bank_cmd = np.minimum(np.maximum(bank_cmd, -st.m_bank_limit), st.m_bank_limit)
    bank = np.where(st.m_bank_tau > 0, bank_cmd + (st.bank - bank_cmd) * st.m_bank_lag, bank_cmd)
    with np.errstate(divide="ignore", invalid="ignore"):
        turn = np.where(v < 1e-3, 0.0, st.m_turn_eff * GRAVITY_M_S2 * np.tan(bank) / v)
    mid = st.heading + 0.5 * turn * dt
    heading = wrap_pi_array(st.heading + turn * dt)
    north = st.north + (v * np.cos(mid) + st.wn) * dt
    east = st.east + (v * np.sin(mid) + st.we) * dt
    alt_target = tb.alt[st.leg]
    lagged = alt_target + (st.alt - alt_target) * st.m_alt_lag
    max_change = st.m_climb * dt
    alt = st.alt + np.minimum(np.maximum(lagged - st.alt, -max_change), max_change)
    target = np.where(tb.speed[st.leg] > 0, tb.speed[st.leg], st.cruise)
    airspeed = target + (v - target) * st.m_speed_lag
    every = bool(act.all())
    for name, new in (("bank", bank), ("heading", heading), ("north", north), ("east", east), ("alt", alt),
                      ("airspeed", airspeed)):
        setattr(st, name, new if every else np.where(act, new, getattr(st, name)))
    st.ground()
