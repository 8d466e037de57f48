"""Vectorised closed loop: one mission, many lanes (gain sets x wind cases) at once.

Each lane is the scalar simulator (carrot_mav.lab.simulate, law ``carrot``) with its own
guidance gains, anticipation switches and wind: the same sequencer rules, the same
carrot law (every option of ``CarrotGains``), the same point-mass model
(carrot_mav.core.model.step) and the same summary metrics, as numpy arrays of shape (lanes,).
tests/test_sweep.py checks that the trajectories agree with the scalar loop within 1e-6 m.
Lanes that finish (settled on the final orbit) are frozen while the rest fly on.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from carrot_mav.files.config import Config
from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2
from carrot_mav.core.guidance import REVERSAL_ERROR_RAD as _REVERSAL_RAD
from carrot_mav.core.guidance import REVERSAL_MIN_CROSSWIND_M_S as _REVERSAL_WIND_M_S
from carrot_mav.core.guidance import CarrotGains
from carrot_mav.core.metrics import CAPTURE_M, planned_shapes
from carrot_mav.core.mission import Mission
from carrot_mav.core.leg_geometry import loiter_exit_bearing, orbit_follows
from carrot_mav.core.sequencer import LOITER_EXIT_LATE_RAD as _EXIT_LATE_RAD
from carrot_mav.core.shapes import Line
from carrot_mav.lab.simulate import model_params, start_aircraft_state, start_plan
from carrot_mav.core.model import Wind

_PI, _TWO_PI = math.pi, 2.0 * math.pi
_EXITS = {"end": 0, "turns": 1, "time": 2, "alt": 3, "never": 4}


def _wrap(a: np.ndarray) -> np.ndarray:
    w = np.fmod(a + _PI, _TWO_PI)
    w = np.where(w <= 0.0, w + _TWO_PI, w)
    return w - _PI


@dataclass(frozen=True, kw_only=True, slots=True)
class Lane:
    """One lane: the gains, the two anticipation switches and the wind."""

    gains: CarrotGains
    turn_anticipation: bool
    orbit_entry_anticipation: bool
    wind: Wind
    loiter_exit_alignment: bool = False


def lanes_from(config: Config, gain_sets: Sequence[dict], winds: Sequence[Wind]) -> list[Lane]:
    """Lanes for every (gain override, wind): overrides are CarrotGains fields plus
    ``turn_anticipation`` / ``orbit_entry_anticipation``; the rest comes from ``config``."""
    base, seq = config.gains, config.sequencer_settings
    lanes = []
    for over in gain_sets:
        over = dict(over)
        ta = bool(over.pop("turn_anticipation", seq.turn_anticipation))
        oe = bool(over.pop("orbit_entry_anticipation", seq.orbit_entry_anticipation))
        la = bool(over.pop("loiter_exit_alignment", seq.loiter_exit_alignment))
        gains = replace(base, **over)
        lanes.extend(Lane(gains=gains, turn_anticipation=ta, orbit_entry_anticipation=oe, wind=w,
                          loiter_exit_alignment=la) for w in winds)
    return lanes


class _Legs:
    """The planned legs as arrays indexed by leg number."""

    def __init__(self, legs, settings) -> None:
        n = len(legs)
        f = lambda: np.zeros(n)
        self.n = n
        self.is_line = np.array([leg.line is not None for leg in legs])
        self.a_n, self.a_e, self.b_n, self.b_e = f(), f(), f(), f()
        self.length, self.theta, self.cos, self.sin = f(), f(), f(), f()
        self.c_n, self.c_e, self.radius, self.dir = f(), f(), f(), f()
        self.acc, self.alt, self.speed = f(), f(), f()
        self.exit = np.array([_EXITS[leg.exit] for leg in legs])
        self.exit_value = np.array([leg.exit_value for leg in legs])
        self.turn_tan = f()  # tan(min(turn, cap) / 2) into the next line leg, 0 if none
        self.turn_tan_full = np.ones(n)  # tan(turn / 2)
        self.next_theta = f()
        self.entry = np.zeros(n, dtype=bool)  # next leg is this item's orbit
        self.entry_r = f()
        self.exit_bearing = np.full(n, np.nan)  # loiter_exit_alignment target, NaN = none
        for i, leg in enumerate(legs):
            self.alt[i] = leg.alt_m
            self.speed[i] = leg.speed_m_s or 0.0
            self.acc[i] = leg.acceptance_radius_m
            if leg.line is not None:
                ln = leg.line
                self.a_n[i], self.a_e[i], self.b_n[i], self.b_e[i] = (ln.start.north_m, ln.start.east_m,
                                                                      ln.end.north_m, ln.end.east_m)
                self.length[i], self.theta[i] = ln.length_m, ln.bearing_rad
                self.cos[i], self.sin[i] = math.cos(ln.bearing_rad), math.sin(ln.bearing_rad)
                nxt = legs[i + 1] if i + 1 < n else None
                if nxt is not None and nxt.line is not None and nxt.line.length_m >= 1e-6:
                    full = abs(wrap_pi(nxt.line.bearing_rad - ln.bearing_rad))
                    turn = min(full, settings.anticipation_max_turn_rad)
                    self.turn_tan[i] = math.tan(turn / 2.0)
                    self.turn_tan_full[i] = math.tan(full / 2.0)
                    self.next_theta[i] = nxt.line.bearing_rad
                if orbit_follows(leg, nxt):
                    self.entry[i] = True
                    self.c_n[i], self.c_e[i] = nxt.orbit.centre.north_m, nxt.orbit.centre.east_m
                    self.entry_r[i] = nxt.orbit.radius_m
            else:
                o = leg.orbit
                self.c_n[i], self.c_e[i], self.radius[i], self.dir[i] = (o.centre.north_m, o.centre.east_m,
                                                                         o.radius_m, o.direction)
                bearing = loiter_exit_bearing(o, legs[i + 1] if i + 1 < n else None)
                if bearing is not None:
                    self.exit_bearing[i] = bearing


@dataclass(frozen=True, kw_only=True)
class SweepResult:
    """Per-lane summary arrays (DESIGN.md keys) and, if recorded, the trajectories
    (steps x lanes, NaN once a lane has stopped)."""

    metrics: dict[str, np.ndarray]
    lanes: list[Lane]
    steps: int
    lane_steps: int
    north_m: np.ndarray | None = None
    east_m: np.ndarray | None = None


def _gain_arrays(lanes: Sequence[Lane]) -> dict[str, np.ndarray]:
    g = [lane.gains for lane in lanes]
    arr = lambda name: np.array([getattr(x, name) for x in g], dtype=float)
    out = {name: arr(name) for name in ("lookahead_m", "lookahead_time_s", "k1", "k2", "orbit_lookahead_rad",
                                        "intercept_limit_rad", "min_ground_speed_m_s")}
    out["limit"] = np.array([x.accel_limit_m_s2 for x in g])
    for name in ("curvature_feedforward", "orbit_tangent", "wind_rate_correction", "reversal_upwind"):
        out[name] = np.array([getattr(x, name) for x in g], dtype=bool)
    return out


def run_lanes(mission: Mission, config: Config, lanes: Sequence[Lane], *, record: bool = False,
              block_steps: int = 200, progress: Callable[[float], None] | None = None) -> SweepResult:
    """Fly every lane; ``config`` gives the model, the time step and the sequencer radii."""
    _, _, plan = start_plan(mission, config)
    settings = config.sequencer_settings
    if not plan.finite:
        raise ValueError("the mission repeats forever: set sequencer.max_jump_repeats")
    legs = list(plan.legs)
    table = _Legs(legs, settings)
    s0 = start_aircraft_state(mission, legs, config)
    dt = config.simulation.dt_s
    limit_s = mission.duration_s or config.simulation.max_time_s
    settle_s = config.simulation.settle_time_s
    steps = math.ceil(limit_s / dt - 1e-9)
    n = len(lanes)
    st = LaneState.start(s0, n, lanes, _gain_arrays(lanes), table, settings, model_params(config),
                         config.model.cruise_airspeed_m_s, dt)
    shapes = planned_shapes(legs)
    expected = min(steps, max(1.0, _expected_s(legs, config) / dt))  # for the progress bar only
    rec_n, rec_e = ([], []) if record else (None, None)
    buf_n, buf_e, buf_cap = [], [], []
    lane_steps = 0
    for k in range(steps + 1):
        t = k * dt
        act = st.active
        sequence_lanes(st, t)
        newly = act & st.complete & np.isnan(st.complete_at)
        st.complete_at[newly] = t
        g_u, g_rate, g_e = guide_lanes(st)
        _record_step(st, act, t, g_u, g_e, dt)
        lane_steps += int(np.count_nonzero(act))
        buf_n.append(np.where(act, st.north, np.nan))
        buf_e.append(np.where(act, st.east, np.nan))
        buf_cap.append(st.captured.copy())
        if record:
            rec_n.append(buf_n[-1])
            rec_e.append(buf_e[-1])
        if len(buf_n) >= block_steps:
            metrics_block(st, buf_n, buf_e, buf_cap, shapes)
            buf_n, buf_e, buf_cap = [], [], []
            if progress is not None:
                progress(min(k / expected, 0.99))
        if k == steps:
            break
        if mission.duration_s is None:
            st.active = act & ~(~np.isnan(st.complete_at) & (t - st.complete_at >= settle_s))
        if not st.active.any():
            break
        step_lanes(st, g_rate)
    if buf_n:
        metrics_block(st, buf_n, buf_e, buf_cap, shapes)
    if progress is not None:
        progress(1.0)
    return SweepResult(metrics=st.summary(), lanes=list(lanes), steps=k + 1, lane_steps=lane_steps,
                       north_m=np.array(rec_n) if record else None, east_m=np.array(rec_e) if record else None)


def _expected_s(legs, config: Config) -> float:
    """A rough flight time: lines and loiters at cruise speed, plus the settling time."""
    speed = config.model.cruise_airspeed_m_s
    total = config.simulation.settle_time_s
    for leg in legs:
        if leg.line is not None:
            total += leg.line.length_m / speed
        elif leg.exit == "turns":
            total += 2.0 * math.pi * leg.orbit.radius_m * leg.exit_value / speed
        elif leg.exit == "time":
            total += leg.exit_value
    return 1.2 * total


def _record_step(st, act: np.ndarray, t: float, u: np.ndarray, e: np.ndarray, dt: float) -> None:
    """Per-step bookkeeping on the active lanes: capture, cross-track sums, effort."""
    st.captured |= act & (np.abs(e) < CAPTURE_M)
    first = act & st.captured & np.isnan(st.capture_time)
    st.capture_time[first] = t
    on = act & st.captured
    st.x_sum2 += np.where(on, e * e, 0.0)
    st.x_max = np.where(on, np.maximum(st.x_max, np.abs(e)), st.x_max)
    st.x_count += on
    st.final_e = np.where(act, e, st.final_e)
    st.effort += np.where(act, u * u * dt, 0.0)
    st.last_t = np.where(act, t, st.last_t)




class LaneState:
    """Aircraft, sequencer and metric state of every lane (arrays of shape (lanes,))."""

    @classmethod
    def start(cls, s0, n: int, lanes: Sequence[Lane], gains: dict, table: _Legs, settings, params,
              cruise: float, dt: float) -> LaneState:
        """Every lane at the start state ``s0``, before the first step, with the per-lane
        switches and winds and the config's fixed settings."""
        st = cls()
        full = lambda v: np.full(n, float(v))
        st.n, st.table, st.g, st.params, st.cruise, st.dt = n, table, gains, params, cruise, dt
        st.rho_k = 1.0 / (GRAVITY_M_S2 * math.tan(settings.bank_limit_rad))
        st.bank_limit_rad = settings.bank_limit_rad
        st.alt_tol = settings.alt_tolerance_m
        st.wind_turns = settings.anticipation_wind
        st.lead_s = settings.anticipation_lead_s
        st.north, st.east, st.alt = full(s0.north_m), full(s0.east_m), full(s0.alt_m)
        st.heading, st.airspeed, st.bank = full(s0.heading_rad), full(s0.airspeed_m_s), full(s0.bank_rad)
        st.wn = np.array([lane.wind.north_m_s for lane in lanes], dtype=float)
        st.we = np.array([lane.wind.east_m_s for lane in lanes], dtype=float)
        st.ta = np.array([lane.turn_anticipation for lane in lanes], dtype=bool)
        st.oe = np.array([lane.orbit_entry_anticipation for lane in lanes], dtype=bool)
        st.la = np.array([lane.loiter_exit_alignment for lane in lanes], dtype=bool)
        st.leg = np.zeros(n, dtype=int)
        st.leg_start, st.orbit_phi, st.turned = full(np.nan), full(np.nan), full(0.0)
        st.active = np.ones(n, dtype=bool)
        st.complete = np.zeros(n, dtype=bool)
        st.complete_at, st.capture_time = full(np.nan), full(np.nan)
        st.captured = np.zeros(n, dtype=bool)
        st.x_sum2, st.x_max, st.x_count = full(0.0), full(0.0), np.zeros(n, dtype=int)
        st.p_sum2, st.p_max, st.p_count = full(0.0), full(0.0), np.zeros(n, dtype=int)
        st.final_e, st.effort, st.last_t = full(np.nan), full(0.0), full(0.0)
        st.lane_index = np.arange(n)
        if st.wind_turns:  # constant per (leg, lane): the lane's wind and the leg's airspeed
            st.wind_table = np.array([_wind_anticipation(st, np.full(n, i)) for i in range(table.n)])
        st.ground()
        return st

    def ground(self) -> None:
        """Recompute the ground velocity, ground speed and course from heading, airspeed and wind."""
        self.vn = self.airspeed * np.cos(self.heading) + self.wn
        self.ve = self.airspeed * np.sin(self.heading) + self.we
        self.gs = np.hypot(self.vn, self.ve)
        self.course = np.where(self.gs < 1e-9, self.heading, np.arctan2(self.ve, self.vn))

    def summary(self) -> dict[str, np.ndarray]:
        """The summary metrics of every lane, as arrays of shape (lanes,) (DESIGN.md keys, plus
        ``capture_time_s`` and ``effort``)."""
        endless = self.table.exit[self.leg] == _EXITS["never"]
        with np.errstate(invalid="ignore", divide="ignore"):
            xr = np.where(self.x_count > 0, np.sqrt(self.x_sum2 / np.maximum(self.x_count, 1)), np.nan)
            pr = np.where(self.p_count > 0, np.sqrt(self.p_sum2 / np.maximum(self.p_count, 1)), np.nan)
        return {"completed": self.complete.copy(), "legs_total": np.full(self.n, self.table.n),
                "legs_completed": self.leg + endless, "flight_time_s": self.last_t.copy(),
                "xtrack_rms_m": xr, "xtrack_max_m": np.where(self.x_count > 0, self.x_max, np.nan),
                "final_xtrack_m": self.final_e.copy(), "path_rms_m": pr,
                "path_max_m": np.where(self.p_count > 0, self.p_max, np.nan),
                "capture_time_s": self.capture_time.copy(), "effort": self.effort.copy()}


def sequence_lanes(st: LaneState, t: float) -> None:
    """Sequencer.update for every active lane: apply every exit the position satisfies."""
    tb = st.table
    pending = st.active.copy()
    for _ in range(16):
        st.leg_start = np.where(pending & np.isnan(st.leg_start), t, st.leg_start)
        leg = st.leg
        pending &= tb.exit[leg] != _EXITS["never"]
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
        st.leg = np.where(pending, st.leg + 1, st.leg)
        st.leg_start = np.where(pending, np.nan, st.leg_start)
        st.orbit_phi = np.where(pending, np.nan, st.orbit_phi)
        st.turned = np.where(pending, 0.0, st.turned)
    st.complete = st.leg == tb.n - 1


def _line_done(st: LaneState, leg: np.ndarray) -> np.ndarray:
    tb = st.table
    to_n, to_e = tb.b_n[leg] - st.north, tb.b_e[leg] - st.east
    done = np.hypot(to_n, to_e) <= tb.acc[leg]
    done |= tb.length[leg] < 1e-6
    speed = np.where(st.gs != 0.0, st.gs, np.where(tb.speed[leg] > 0, tb.speed[leg], st.cruise))
    rho = speed * speed * st.rho_k
    entry = st.oe & tb.entry[leg]
    if entry.any():
        dist = np.hypot(st.north - tb.c_n[leg], st.east - tb.c_e[leg])
        done |= entry & (dist <= tb.entry_r[leg] + rho)
    remaining = to_n * tb.cos[leg] + to_e * tb.sin[leg]
    anticipation = rho * tb.turn_tan[leg]
    if st.wind_turns:
        wind = st.wind_table[leg, st.lane_index]
        anticipation = np.where(np.isnan(wind), anticipation, wind)
    if st.lead_s > 0.0:
        anticipation = st.lead_s * speed + anticipation
    anticipation = np.where(st.ta & (tb.turn_tan[leg] > 0), anticipation, 0.0)
    return done | (remaining <= anticipation)


def _wind_anticipation(st: LaneState, leg: np.ndarray) -> np.ndarray:
    """sequencer.wind_turn_anticipation_m (capped as there) per lane; NaN = use the calm rule."""
    tb = st.table
    c1, c2 = tb.theta[leg], tb.next_theta[leg]
    va = np.where(tb.speed[leg] > 0, tb.speed[leg], st.cruise)
    accel = GRAVITY_M_S2 * math.tan(st.bank_limit_rad)
    turn = _wrap(c2 - c1)
    det = np.sin(turn)
    cross1 = -st.wn * np.sin(c1) + st.we * np.cos(c1)
    cross2 = -st.wn * np.sin(c2) + st.we * np.cos(c2)
    ok = (tb.turn_tan[leg] > 0) & (np.abs(det) >= 1e-3) & (np.maximum(np.abs(cross1), np.abs(cross2)) < 0.95 * va)
    side = np.where(turn >= 0.0, 1.0, -1.0)
    psi1 = c1 - np.arcsin(np.clip(cross1 / va, -1.0, 1.0))
    psi2 = c2 - np.arcsin(np.clip(cross2 / va, -1.0, 1.0))
    dpsi = np.mod(side * (psi2 - psi1), _TWO_PI)
    radius = va * va / accel
    duration = dpsi * va / accel
    psi_end = psi1 + side * dpsi
    d_n = side * radius * (np.sin(psi_end) - np.sin(psi1)) + st.wn * duration
    d_e = side * radius * (np.cos(psi1) - np.cos(psi_end)) + st.we * duration
    with np.errstate(divide="ignore", invalid="ignore"):
        along = np.maximum((d_n * np.sin(c2) - d_e * np.cos(c2)) / det, 0.0)
        along = along * tb.turn_tan[leg] / tb.turn_tan_full[leg]
    return np.where(ok, along, np.nan)


def _orbit_done(st: LaneState, leg: np.ndarray, orbits: np.ndarray, t: float) -> np.ndarray:
    tb = st.table
    phi = np.arctan2(st.east - tb.c_e[leg], st.north - tb.c_n[leg])
    known = orbits & ~np.isnan(st.orbit_phi)
    st.turned = np.where(known, st.turned + tb.dir[leg] * _wrap(phi - np.where(known, st.orbit_phi, 0.0)),
                         st.turned)
    st.orbit_phi = np.where(orbits, phi, st.orbit_phi)
    kind, value = tb.exit[leg], tb.exit_value[leg]
    met = (((kind == _EXITS["turns"]) & (st.turned >= _TWO_PI * value - 1e-9))
           | ((kind == _EXITS["time"]) & (t - st.leg_start >= value))
           | ((kind == _EXITS["alt"]) & (np.abs(st.alt - value) <= st.alt_tol)))
    bearing = tb.exit_bearing[leg]
    align = st.la & ~np.isnan(bearing)
    if not (met & align).any():
        return met
    speed = np.where(st.gs != 0.0, st.gs, np.where(tb.speed[leg] > 0, tb.speed[leg], st.cruise))
    rho = speed * speed * st.rho_k
    ahead = _wrap(tb.dir[leg] * (np.where(align, bearing, 0.0) - phi))
    aligned = (-_EXIT_LATE_RAD <= ahead) & (ahead <= np.minimum(rho / np.maximum(tb.radius[leg], 1e-9), 0.5 * _PI))
    return met & (~align | aligned)


def guide_lanes(st: LaneState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The carrot law for every lane: (u, rate, cross-track)."""
    tb, g = st.table, st.g
    leg = st.leg
    fast = st.gs >= g["min_ground_speed_m_s"]
    psi = np.where(fast, st.course, st.heading)
    speed = np.where(fast, st.gs, np.maximum(np.maximum(st.airspeed, st.gs), 0.0))
    psi_d, e, ff = np.empty(st.n), np.zeros(st.n), np.zeros(st.n)
    line = tb.is_line[leg]
    idx = np.flatnonzero(line)
    if idx.size:
        psi_d[idx], e[idx] = _line_law(st, leg[idx], idx, psi[idx], speed[idx])
    idx = np.flatnonzero(~line)
    if idx.size:
        psi_d[idx], e[idx], ff[idx] = _orbit_law(st, leg[idx], idx, psi[idx], speed[idx])
    error = _wrap(psi_d - psi)
    rev = g["reversal_upwind"] & (np.abs(error) > _REVERSAL_RAD)
    if rev.any():
        wind_n = st.gs * np.cos(st.course) - st.airspeed * np.cos(st.heading)
        wind_e = st.gs * np.sin(st.course) - st.airspeed * np.sin(st.heading)
        cross = -wind_n * np.sin(psi) + wind_e * np.cos(psi)
        error = np.where(rev & (cross > _REVERSAL_WIND_M_S) & (error > 0.0), error - _TWO_PI, error)
        error = np.where(rev & (cross < -_REVERSAL_WIND_M_S) & (error < 0.0), error + _TWO_PI, error)
    u = g["k1"] * error * speed - g["k2"] * e + ff
    u = np.minimum(np.maximum(u, -g["limit"]), g["limit"])
    crab_cos = np.maximum(np.cos(st.course - st.heading), 0.5)
    rate = np.where(g["wind_rate_correction"] & fast, u / (np.maximum(st.airspeed, 1.0) * crab_cos),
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
    capped = _wrap(theta + np.minimum(np.maximum(_wrap(psi_d - theta), -lim), lim))
    psi_d = np.where(lim < _PI, capped, psi_d)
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
    psi_v = np.where(cff, _wrap(psi_v - d * 0.5 * lam), psi_v)
    ff_v = np.where(cff, d * speed * speed / r, 0.0)
    # the tangent law
    phi_t = np.where(away, phi, psi - d * 0.5 * _PI)
    tangent = phi_t + d * 0.5 * _PI
    delta = np.maximum(g["lookahead_m"][idx], g["lookahead_time_s"][idx] * speed)
    lim = g["intercept_limit_rad"][idx]
    intercept = np.maximum(np.minimum(np.arctan2(dist - r, delta) * 1.0, lim), -lim)
    psi_t = _wrap(tangent + d * intercept)
    v_t = np.maximum(speed * np.cos(psi - tangent), 0.0)
    ff_t = np.where(cff, d * speed * v_t / np.maximum(0.5 * r, dist), 0.0)
    tan_law = g["orbit_tangent"][idx]
    return np.where(tan_law, psi_t, psi_v), e, np.where(tan_law, ff_t, ff_v)


def step_lanes(st: LaneState, rate: np.ndarray) -> None:
    """carrot_mav.core.model.step for the active lanes (frozen lanes keep their state)."""
    p, dt, tb = st.params, st.dt, st.table
    act = st.active
    v = st.airspeed
    bank_cmd = np.arctan(np.maximum(v, 0.0) * rate / GRAVITY_M_S2)
    bank_cmd = np.minimum(np.maximum(bank_cmd, -p.bank_limit_rad), p.bank_limit_rad)
    bank = bank_cmd + (st.bank - bank_cmd) * math.exp(-dt / p.bank_tau_s) if p.bank_tau_s > 0 else bank_cmd
    with np.errstate(divide="ignore", invalid="ignore"):
        turn = np.where(v < 1e-3, 0.0, p.turn_efficiency * GRAVITY_M_S2 * np.tan(bank) / v)
    mid = st.heading + 0.5 * turn * dt
    heading = _wrap(st.heading + turn * dt)
    north = st.north + (v * np.cos(mid) + st.wn) * dt
    east = st.east + (v * np.sin(mid) + st.we) * dt
    alt_target = tb.alt[st.leg]
    lagged = alt_target + (st.alt - alt_target) * math.exp(-dt / p.alt_tau_s)
    max_change = p.climb_rate_max_m_s * dt
    alt = st.alt + np.minimum(np.maximum(lagged - st.alt, -max_change), max_change)
    target = np.where(tb.speed[st.leg] > 0, tb.speed[st.leg], st.cruise)
    airspeed = target + (v - target) * math.exp(-dt / p.airspeed_tau_s)
    every = bool(act.all())
    for name, new in (("bank", bank), ("heading", heading), ("north", north), ("east", east), ("alt", alt),
                      ("airspeed", airspeed)):
        setattr(st, name, new if every else np.where(act, new, getattr(st, name)))
    st.ground()


def metrics_block(st: LaneState, buf_n, buf_e, buf_cap, shapes) -> None:
    """Distance to the planned path for a block of steps, into the per-lane sums."""
    n, e, cap = np.array(buf_n), np.array(buf_e), np.array(buf_cap)
    dist = _distance_to_path(n, e, shapes)
    on = cap & ~np.isnan(n)
    dist = np.where(on, dist, 0.0)
    st.p_sum2 += np.sum(dist * dist, axis=0)
    st.p_max = np.maximum(st.p_max, np.max(dist, axis=0))
    st.p_count += np.sum(on, axis=0)


def _distance_to_path(n: np.ndarray, e: np.ndarray, shapes) -> np.ndarray:
    """metrics.distance_to_path, on squared distances for the segments (one square root)."""
    best2 = np.full(n.shape, np.inf)
    circle = np.full(n.shape, np.inf)
    for shape in shapes:
        if isinstance(shape, Line):
            a_n, a_e = shape.start.north_m, shape.start.east_m
            d_n, d_e = shape.end.north_m - a_n, shape.end.east_m - a_e
            length2 = d_n * d_n + d_e * d_e
            r_n, r_e = n - a_n, e - a_e
            if length2 < 1e-12:
                q_n, q_e = r_n, r_e
            else:
                t = np.clip((r_n * d_n + r_e * d_e) / length2, 0.0, 1.0)
                q_n, q_e = r_n - t * d_n, r_e - t * d_e
            np.minimum(best2, q_n * q_n + q_e * q_e, out=best2)
        else:
            np.minimum(circle, np.abs(np.hypot(n - shape.centre.north_m, e - shape.centre.east_m) - shape.radius_m),
                       out=circle)
    return np.minimum(np.sqrt(best2), circle)
