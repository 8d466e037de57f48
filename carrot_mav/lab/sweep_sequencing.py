"""The mission sequencer of the vectorised sweep: ``Sequencer.update`` (carrot_mav.core.
sequencer) for every lane at once, the same exit rules (acceptance radius, the perpendicular,
turn anticipation with or without wind and its cap, orbit entry, loiter turns, time, altitude
and exit alignment) and the same verdict on each ended leg (carrot_mav.core.completion) on the
lane arrays of carrot_mav.lab.sweep_lanes; the ground speed and the wind are the law's inputs
(carrot_mav.lab.sweep_sensors: measured and estimated, or the truth).
"""

from __future__ import annotations

import math

import numpy as np

from carrot_mav.core.angles import wrap_pi_array
from carrot_mav.core.completion import finish_half_width_m, finish_verdict
from carrot_mav.core.sequencer import LOITER_EXIT_LATE_RAD
from carrot_mav.lab.sweep_lanes import LaneState, wind_anticipation
from carrot_mav.lab.sweep_legs import EXIT_CODES


def sequence_lanes(st: LaneState, t: float) -> None:
    """Sequencer.update for every active lane: apply every exit the position satisfies."""
    tb = st.table
    pending = st.active.copy()
    _observe_pending(st, pending)
    for _ in range(16):
        st.leg_start = np.where(pending & np.isnan(st.leg_start), t, st.leg_start)
        leg = st.leg
        pending &= tb.exit[leg] != EXIT_CODES["never"]
        if not pending.any():
            break
        done = np.zeros(st.n, dtype=bool)
        lines = pending & tb.is_line[leg]
        if lines.any():
            done |= lines & _line_done(st, leg)
        orbits = pending & ~tb.is_line[leg]
        if orbits.any():
            done |= orbits & _orbit_done(st, leg, orbits, t)
        pending &= done
        if not pending.any():
            break
        _judge(st, pending, leg)
        st.leg = np.where(pending, st.leg + 1, st.leg)
        st.leg_start = np.where(pending, np.nan, st.leg_start)
        st.orbit_phi = np.where(pending, np.nan, st.orbit_phi)
        st.turned = np.where(pending, 0.0, st.turned)
    st.complete = st.leg == tb.n - 1


def _observe_pending(st: LaneState, lanes: np.ndarray) -> None:
    """core.completion.Completion.observe per lane: a pending waypoint within D is reached."""
    tb, p = st.table, np.maximum(st.pend, 0)
    near = np.hypot(tb.b_n[p] - st.north, tb.b_e[p] - st.east) <= finish_half_width_m(tb.acc[p])
    st.pend = np.where(lanes & (st.pend >= 0) & near, -1, st.pend)


def _judge(st: LaneState, ending: np.ndarray, leg: np.ndarray) -> None:
    """core.completion.Completion.leg_ended for the lanes whose ``leg`` ends now."""
    tb = st.table
    closing = ending & (st.pend >= 0)
    st.missed += closing
    speed = np.where(st.l_gs != 0.0, st.l_gs, np.where(tb.speed[leg] > 0, tb.speed[leg], st.cruise))
    reach = np.where(tb.entry[leg], tb.entry_r[leg] + np.maximum(finish_half_width_m(tb.acc[leg]),
                                                                 speed * speed * st.rho_k), 0.0)
    ok = finish_verdict(tb.b_n[leg] - st.north, tb.b_e[leg] - st.east, tb.cos[leg], tb.sin[leg], tb.cap[leg],
                        tb.acc[leg], tb.c_n[leg] - st.north, tb.c_e[leg] - st.east, reach)
    judged = ending & tb.is_line[leg] & ~ok
    last = tb.exit[np.minimum(leg + 1, tb.n - 1)] == EXIT_CODES["never"]
    st.missed += judged & last
    st.pend = np.where(judged & ~last, leg, np.where(closing, -1, st.pend))


def _line_done(st: LaneState, leg: np.ndarray) -> np.ndarray:
    tb = st.table
    to_n, to_e = tb.b_n[leg] - st.north, tb.b_e[leg] - st.east
    done = np.hypot(to_n, to_e) <= tb.acc[leg]
    done |= tb.length[leg] < 1e-6
    speed = np.where(st.l_gs != 0.0, st.l_gs, np.where(tb.speed[leg] > 0, tb.speed[leg], st.cruise))
    rho = speed * speed * st.rho_k
    entry = st.oe & tb.entry[leg]
    if entry.any():
        dist = np.hypot(st.north - tb.c_n[leg], st.east - tb.c_e[leg])
        done |= entry & (dist <= tb.entry_r[leg] + rho)
    remaining = to_n * tb.cos[leg] + to_e * tb.sin[leg]
    anticipation = rho * tb.turn_tan[leg]
    if st.wind_turns:
        anticipation = np.where(np.isnan(wind := _wind_rule(st, leg, remaining)), anticipation, wind)
    if st.lead_s > 0.0:
        anticipation = st.lead_s * speed + anticipation
    anticipation = np.minimum(anticipation, tb.cap[leg])
    anticipation = np.where(st.ta & (tb.turn_tan[leg] > 0), anticipation, 0.0)
    return done | (remaining <= anticipation)


def _wind_rule(st: LaneState, leg: np.ndarray, remaining: np.ndarray) -> np.ndarray:
    """The anticipation through the wind (NaN: the calm rule): in the lane's own wind from the
    table, or through the law's wind estimate, computed only where it can end the leg (within the cap)."""
    wn, we = st.l_wn, st.l_we
    if wn is None or we is None:  # set together (sweep_sensors)
        return st.wind_table[leg, st.lane_index]
    tb = st.table
    wind = np.full(st.n, np.nan)
    near = np.flatnonzero(st.ta & (tb.turn_tan[leg] > 0) & (remaining <= tb.cap[leg]))
    if near.size:
        wind[near] = wind_anticipation(st, leg[near], wn[near], we[near], near)
    return wind


def _orbit_done(st: LaneState, leg: np.ndarray, orbits: np.ndarray, t: float) -> np.ndarray:
    tb = st.table
    phi = np.arctan2(st.east - tb.c_e[leg], st.north - tb.c_n[leg])
    known = orbits & ~np.isnan(st.orbit_phi)
    st.turned = np.where(known, st.turned + tb.dir[leg] * wrap_pi_array(phi - np.where(known, st.orbit_phi, 0.0)),
                         st.turned)
    st.orbit_phi = np.where(orbits, phi, st.orbit_phi)
    kind, value = tb.exit[leg], tb.exit_value[leg]
    met = (((kind == EXIT_CODES["turns"]) & (st.turned >= math.tau * value - 1e-9))
           | ((kind == EXIT_CODES["time"]) & (t - st.leg_start >= value))
           | ((kind == EXIT_CODES["alt"]) & (np.abs(st.alt - value) <= st.alt_tol)))
    bearing = tb.exit_bearing[leg]
    align = st.la & ~np.isnan(bearing)
    if not (met & align).any():
        return met
    speed = np.where(st.l_gs != 0.0, st.l_gs, np.where(tb.speed[leg] > 0, tb.speed[leg], st.cruise))
    rho = speed * speed * st.rho_k
    ahead = wrap_pi_array(tb.dir[leg] * (np.where(align, bearing, 0.0) - phi))
    ahead_max = np.minimum(rho / np.maximum(tb.radius[leg], 1e-9), 0.5 * math.pi)
    aligned = (-LOITER_EXIT_LATE_RAD <= ahead) & (ahead <= ahead_max)
    return met & (~align | aligned)
