"""The lanes of the vectorised sweep and what they hold: the lane settings (``Lane``, built
by ``lanes_from`` from a config and the swept values) and every lane's aircraft, sequencer and
metric state (``LaneState``, arrays of shape (lanes,)) on the planned legs
(carrot_mav.lab.sweep_legs). The stepping lives in carrot_mav.lab.sweep_sequencing and
carrot_mav.lab.sweep_step; the loop in carrot_mav.lab.sweep.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from carrot_mav.core.angles import wrap_pi_array
from carrot_mav.core.geo import GRAVITY_M_S2
from carrot_mav.core.guidance import CarrotGains
from carrot_mav.core.model import ModelParams, Wind
from carrot_mav.files.config import Config
from carrot_mav.lab.sensors import SensorNoise
from carrot_mav.lab.sweep_legs import EXIT_CODES, LegTable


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
    lanes: list[Lane] = []
    for over in gain_sets:
        over = dict(over)
        ta = bool(over.pop("turn_anticipation", seq.turn_anticipation))
        oe = bool(over.pop("orbit_entry_anticipation", seq.orbit_entry_anticipation))
        la = bool(over.pop("loiter_exit_alignment", seq.loiter_exit_alignment))
        gains = replace(base, **over)
        lanes.extend(Lane(gains=gains, turn_anticipation=ta, orbit_entry_anticipation=oe, wind=w,
                          loiter_exit_alignment=la) for w in winds)
    return lanes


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


class SensorStream(Protocol):
    """What the lane state keeps of the sensor stream its lanes share
    (carrot_mav.lab.sweep_sensors.LaneSensors, which imports this module)."""

    noise: SensorNoise
    airspeed_bias_m_s: float
    heading_bias_rad: float
    white: np.ndarray


class LaneState:
    """Aircraft, sequencer and metric state of every lane (arrays of shape (lanes,)), set by
    ``start`` and carrot_mav.lab.sweep_sensors.start_law_inputs; the engines step it in place."""

    # the run's settings: lanes, legs, gain arrays (sweep_lanes.gain_arrays), step [s], sequencer settings
    n: int
    table: LegTable
    g: dict[str, np.ndarray]
    dt: float
    alt_tol: float
    wind_turns: bool
    lead_s: float
    wind_table: np.ndarray  # (legs, lanes) wind_anticipation in the lane's own wind; only with wind_turns
    # each lane's airframe (_airframes) and switches
    m_bank_limit: np.ndarray
    m_bank_tau: np.ndarray
    m_bank_lag: np.ndarray
    m_turn_eff: np.ndarray
    m_alt_lag: np.ndarray
    m_climb: np.ndarray
    m_speed_lag: np.ndarray
    cruise: np.ndarray
    bank_limit_rad: np.ndarray
    rho_k: np.ndarray
    accel: np.ndarray
    ta: np.ndarray
    oe: np.ndarray
    la: np.ndarray
    # the aircraft (the truth) in its wind, and the ground velocity ``ground`` derives
    north: np.ndarray
    east: np.ndarray
    alt: np.ndarray
    heading: np.ndarray
    bank: np.ndarray
    airspeed: np.ndarray
    wn: np.ndarray
    we: np.ndarray
    vn: np.ndarray
    ve: np.ndarray
    gs: np.ndarray
    course: np.ndarray
    # the sequencer and core.completion
    leg: np.ndarray
    pend: np.ndarray
    missed: np.ndarray
    leg_start: np.ndarray
    orbit_phi: np.ndarray
    turned: np.ndarray
    active: np.ndarray
    complete: np.ndarray
    complete_at: np.ndarray
    # the metrics
    capture_time: np.ndarray
    captured: np.ndarray
    x_sum2: np.ndarray
    x_max: np.ndarray
    x_count: np.ndarray
    p_sum2: np.ndarray
    p_max: np.ndarray
    p_count: np.ndarray
    final_e: np.ndarray
    effort: np.ndarray
    last_t: np.ndarray
    lane_index: np.ndarray
    # the law's inputs (sweep_sensors): the stream (None = the truth), the readings, the wind
    # estimate (None = the truth), the last reading's time [s], the strong-wind hold's filters
    sensors: SensorStream | None
    l_gs: np.ndarray
    l_course: np.ndarray
    l_heading: np.ndarray
    l_airspeed: np.ndarray
    l_wn: np.ndarray | None
    l_we: np.ndarray | None
    read_s: float | None
    h_wn: np.ndarray
    h_we: np.ndarray
    h_air: np.ndarray
    hold_at: np.ndarray
    # the numba engine's extra columns (sweep_numba sets its kernel-only ones by name)
    ch: np.ndarray
    sh: np.ndarray
    cos_icpt: np.ndarray
    sin_icpt: np.ndarray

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
