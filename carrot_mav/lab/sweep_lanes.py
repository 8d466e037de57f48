"""The lanes of the vectorised sweep and what they hold: the lane settings (``Lane``, built
by ``lanes_from`` from a config and the swept values), the planned legs as arrays
(``LegTable``), and every lane's aircraft, sequencer and metric state (``LaneState``, arrays
of shape (lanes,)). The stepping lives in carrot_mav.lab.sweep_sequencing and
carrot_mav.lab.sweep_step; the loop in carrot_mav.lab.sweep.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from carrot_mav.core.angles import wrap_pi, wrap_pi_array
from carrot_mav.core.geo import GRAVITY_M_S2
from carrot_mav.core.guidance import CarrotGains
from carrot_mav.core.leg_geometry import anticipation_cap_m, loiter_exit_bearing, orbit_follows
from carrot_mav.core.model import ModelParams, Wind
from carrot_mav.files.config import Config

EXIT_CODES = {"end": 0, "turns": 1, "time": 2, "alt": 3, "never": 4}
"""A leg's exit condition (``Leg.exit``) as the integer ``LegTable.exit`` holds."""


@dataclass(frozen=True, kw_only=True, slots=True)
class Lane:
    """One lane: the gains, the anticipation switches and the wind; optionally its own airframe.

    ``model``: the airframe the point-mass model flies (bank limit, roll time constant, turn
    efficiency, altitude and airspeed responses); None = the config's (``simulate.model_params``).
    ``cruise_airspeed_m_s``: the start airspeed (unless the mission gives one), the airspeed flown
    without DO_CHANGE_SPEED and the sequencer's cruise speed; None = ``model.cruise_airspeed_m_s``.
    ``planning_bank_limit_rad``: the bank limit the sequencer plans with (anticipation radius,
    orbit entry, completion); None = the config's. The law's own limit is ``gains.bank_limit_rad``.
    A lane with all three set as a config sets them flies that config's ``simulate``.
    """

    gains: CarrotGains
    turn_anticipation: bool
    orbit_entry_anticipation: bool
    wind: Wind
    loiter_exit_alignment: bool = False
    model: ModelParams | None = None
    cruise_airspeed_m_s: float | None = None
    planning_bank_limit_rad: float | None = None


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


class LegTable:
    """The planned legs as arrays indexed by leg number."""

    def __init__(self, legs, settings) -> None:
        n = len(legs)
        def f() -> np.ndarray:
            return np.zeros(n)

        self.n = n
        self.is_line = np.array([leg.line is not None for leg in legs])
        self.a_n, self.a_e, self.b_n, self.b_e = f(), f(), f(), f()
        self.length, self.theta, self.cos, self.sin = f(), f(), f(), f()
        self.c_n, self.c_e, self.radius, self.dir = f(), f(), f(), f()
        self.acc, self.alt, self.speed = f(), f(), f()
        self.exit = np.array([EXIT_CODES[leg.exit] for leg in legs])
        self.exit_value = np.array([leg.exit_value for leg in legs])
        self.turn_tan = f()  # tan(min(turn, cap) / 2) into the next line leg, 0 if none
        self.turn_tan_full = np.ones(n)  # tan(turn / 2)
        self.cap = f()  # leg_geometry.anticipation_cap_m
        self.next_theta = f()
        self.entry = np.zeros(n, dtype=bool)  # next leg is this item's orbit
        self.entry_r = f()
        self.exit_bearing = np.full(n, np.nan)  # loiter_exit_alignment target, NaN = none
        for i, leg in enumerate(legs):
            self.alt[i] = leg.alt_m
            self.speed[i] = leg.speed_m_s or 0.0
            self.acc[i] = leg.acceptance_radius_m
            nxt = legs[i + 1] if i + 1 < n else None
            if leg.line is not None:
                self._line_row(i, leg, nxt, settings)
            else:
                self._orbit_row(i, leg, nxt)

    def _line_row(self, i: int, leg, nxt, settings) -> None:
        """Row ``i`` for a line leg: its geometry, the turn into the next line, the orbit it leads into."""
        ln = leg.line
        self.a_n[i], self.a_e[i], self.b_n[i], self.b_e[i] = (ln.start.north_m, ln.start.east_m,
                                                              ln.end.north_m, ln.end.east_m)
        self.length[i], self.theta[i] = ln.length_m, ln.bearing_rad
        self.cos[i], self.sin[i] = math.cos(ln.bearing_rad), math.sin(ln.bearing_rad)
        self.cap[i] = anticipation_cap_m(leg, nxt)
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

    def _orbit_row(self, i: int, leg, nxt) -> None:
        """Row ``i`` for an orbit leg: its circle and the loiter-exit bearing toward the next leg."""
        o = leg.orbit
        self.c_n[i], self.c_e[i], self.radius[i], self.dir[i] = (o.centre.north_m, o.centre.east_m,
                                                                 o.radius_m, o.direction)
        bearing = loiter_exit_bearing(o, nxt)
        if bearing is not None:
            self.exit_bearing[i] = bearing


def gain_arrays(lanes: Sequence[Lane]) -> dict[str, np.ndarray]:
    """The lanes' CarrotGains field by field, as arrays of shape (lanes,) (``limit`` is the
    acceleration limit)."""
    g = [lane.gains for lane in lanes]
    if any(x.slow_wind_heading for x in g):
        raise ValueError("the sweep does not fly slow_wind_heading (the adaptive law's option)")
    def arr(name: str) -> np.ndarray:
        return np.array([getattr(x, name) for x in g], dtype=float)

    out = {name: arr(name) for name in ("lookahead_m", "lookahead_time_s", "k1", "k2", "orbit_lookahead_rad",
                                        "intercept_limit_rad", "min_ground_speed_m_s")}
    out["limit"] = np.array([x.accel_limit_m_s2 for x in g])
    for name in ("curvature_feedforward", "orbit_tangent", "wind_rate_correction", "reversal_upwind"):
        out[name] = np.array([getattr(x, name) for x in g], dtype=bool)
    return out


class LaneState:
    """Aircraft, sequencer and metric state of every lane (arrays of shape (lanes,))."""

    @classmethod
    def start(cls, s0, n: int, lanes: Sequence[Lane], gains: dict, table: LegTable, settings, params,
              cruise: float, dt: float, *, start_airspeed_given: bool = True) -> LaneState:
        """Every lane at the start state ``s0``, before the first step, with the per-lane
        switches, winds and airframes (``params``, ``cruise`` and ``settings.bank_limit_rad``
        where a lane leaves its own unset) and the config's fixed settings. Without
        ``start_airspeed_given`` a lane starts at its own cruise airspeed."""
        st = cls()
        def full(v: float) -> np.ndarray:
            return np.full(n, float(v))

        st.n, st.table, st.g, st.dt = n, table, gains, dt
        _airframes(st, lanes, params, cruise, settings.bank_limit_rad, dt)
        st.alt_tol = settings.alt_tolerance_m
        st.wind_turns = settings.anticipation_wind
        st.lead_s = settings.anticipation_lead_s
        st.north, st.east, st.alt = full(s0.north_m), full(s0.east_m), full(s0.alt_m)
        st.heading, st.bank = full(s0.heading_rad), full(s0.bank_rad)
        st.airspeed = full(s0.airspeed_m_s) if start_airspeed_given else st.cruise.copy()
        st.wn = np.array([lane.wind.north_m_s for lane in lanes], dtype=float)
        st.we = np.array([lane.wind.east_m_s for lane in lanes], dtype=float)
        st.ta = np.array([lane.turn_anticipation for lane in lanes], dtype=bool)
        st.oe = np.array([lane.orbit_entry_anticipation for lane in lanes], dtype=bool)
        st.la = np.array([lane.loiter_exit_alignment for lane in lanes], dtype=bool)
        st.leg = np.zeros(n, dtype=int)
        st.pend, st.missed = np.full(n, -1), np.zeros(n, dtype=int)  # core.completion, per lane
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
            st.wind_table = np.array([wind_anticipation(st, np.full(n, i), st.wn, st.we) for i in range(table.n)])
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
        ``capture_time_s``, ``effort`` and ``wind_hold_at_s``: when the law would have begun its
        strong-wind hold, NaN = never; carrot_mav.lab.sweep_sensors)."""
        endless = self.table.exit[self.leg] == EXIT_CODES["never"]
        with np.errstate(invalid="ignore", divide="ignore"):
            xr = np.where(self.x_count > 0, np.sqrt(self.x_sum2 / np.maximum(self.x_count, 1)), np.nan)
            pr = np.where(self.p_count > 0, np.sqrt(self.p_sum2 / np.maximum(self.p_count, 1)), np.nan)
        return {"completed": self.complete & (self.missed == 0), "legs_total": np.full(self.n, self.table.n),
                "legs_completed": self.leg + endless - self.missed - (self.pend >= 0),
                "flight_time_s": self.last_t.copy(),
                "xtrack_rms_m": xr, "xtrack_max_m": np.where(self.x_count > 0, self.x_max, np.nan),
                "final_xtrack_m": self.final_e.copy(), "path_rms_m": pr,
                "path_max_m": np.where(self.p_count > 0, self.p_max, np.nan),
                "capture_time_s": self.capture_time.copy(), "effort": self.effort.copy(),
                "wind_hold_at_s": self.hold_at.copy()}


def _airframes(st: LaneState, lanes: Sequence[Lane], params: ModelParams, cruise: float, bank_limit_rad: float,
               dt: float) -> None:
    """Each lane's airframe as arrays: the model's parameters (with the lag factors of its time
    constants, computed as core.model does), its cruise airspeed and the planning bank limit."""
    models = [lane.model or params for lane in lanes]
    def arr(values) -> np.ndarray:
        return np.array(list(values), dtype=float)

    st.m_bank_limit = arr(m.bank_limit_rad for m in models)
    st.m_bank_tau = arr(m.bank_tau_s for m in models)
    st.m_bank_lag = arr(math.exp(-dt / m.bank_tau_s) if m.bank_tau_s > 0 else 0.0 for m in models)
    st.m_turn_eff = arr(m.turn_efficiency for m in models)
    st.m_alt_lag = arr(math.exp(-dt / m.alt_tau_s) for m in models)
    st.m_climb = arr(m.climb_rate_max_m_s for m in models)
    st.m_speed_lag = arr(math.exp(-dt / m.airspeed_tau_s) for m in models)
    st.cruise = arr(cruise if lane.cruise_airspeed_m_s is None else lane.cruise_airspeed_m_s for lane in lanes)
    st.bank_limit_rad = arr(bank_limit_rad if lane.planning_bank_limit_rad is None else lane.planning_bank_limit_rad
                            for lane in lanes)
    st.rho_k = arr(1.0 / (GRAVITY_M_S2 * math.tan(b)) for b in st.bank_limit_rad)
    st.accel = arr(GRAVITY_M_S2 * math.tan(b) for b in st.bank_limit_rad)


def wind_anticipation(st: LaneState, leg: np.ndarray, wn: np.ndarray, we: np.ndarray,
                      lanes: np.ndarray | slice = slice(None)) -> np.ndarray:
    """sequencer.wind_turn_anticipation_m (capped as there) for the ``lanes`` (default all) on
    their ``leg``, in the wind ``wn``, ``we`` [m/s] (the lane's own, or the law's estimate); NaN =
    use the calm rule."""
    tb = st.table
    c1, c2 = tb.theta[leg], tb.next_theta[leg]
    va = np.where(tb.speed[leg] > 0, tb.speed[leg], st.cruise[lanes])
    accel = st.accel[lanes]
    turn = wrap_pi_array(c2 - c1)
    det = np.sin(turn)
    cross1 = -wn * np.sin(c1) + we * np.cos(c1)
    cross2 = -wn * np.sin(c2) + we * np.cos(c2)
    ok = (tb.turn_tan[leg] > 0) & (np.abs(det) >= 1e-3) & (np.maximum(np.abs(cross1), np.abs(cross2)) < 0.95 * va)
    side = np.where(turn >= 0.0, 1.0, -1.0)
    psi1 = c1 - np.arcsin(np.clip(cross1 / va, -1.0, 1.0))
    psi2 = c2 - np.arcsin(np.clip(cross2 / va, -1.0, 1.0))
    dpsi = np.mod(side * (psi2 - psi1), math.tau)
    radius = va * va / accel
    duration = dpsi * va / accel
    psi_end = psi1 + side * dpsi
    d_n = side * radius * (np.sin(psi_end) - np.sin(psi1)) + wn * duration
    d_e = side * radius * (np.cos(psi1) - np.cos(psi_end)) + we * duration
    with np.errstate(divide="ignore", invalid="ignore"):
        along = np.maximum((d_n * np.sin(c2) - d_e * np.cos(c2)) / det, 0.0)
        along = along * tb.turn_tan[leg] / tb.turn_tan_full[leg]
    return np.where(ok, along, np.nan)
