"""What the law of every sweep lane is given (``simulation.law_inputs``), as the scalar
simulator's ``LawInputs`` gives it (carrot_mav.lab.sim_companion).

``truth``: the lane's exact course, ground speed, heading, airspeed and wind. ``estimated``
(the default): carrot_mav.lab.sensors' measurements and the companion's wind filter
(carrot_mav.core.wind_estimate) on them, lane by lane. ``simulate`` seeds every flight's
sensors with the same ``simulation.sensor_seed``, so every lane meets the same two biases and,
at step k, the same row k of white noise: one stream (``LaneSensors``) serves every lane, and a
lane that has stopped does not shift it. The strong-wind hold's own filters
(carrot_mav.core.strong_wind) run on the estimate too: the step a lane's law would start
flying headings is kept (``hold_at``), since the sweep engine does not fly the hold.
The model itself always flies on the truth.
"""

from __future__ import annotations

import math

import numpy as np

from carrot_mav.core.angles import wrap_pi_array
from carrot_mav.core.strong_wind import ENTER_RATIO, WIND_FILTER_S
from carrot_mav.core.wind_estimate import MAX_GAP_S, WIND_TIME_CONSTANT_S
from carrot_mav.lab.sensors import SensorNoise, Sensors
from carrot_mav.lab.sweep_lanes import LaneState

HOLD_MAX_GAP_S = 5.0
"""strong_wind's restart gap [s] (its ``_MAX_GAP_S``)."""


class LaneSensors:
    """The sensor stream every lane of a sweep shares: the flight's two biases and one white-noise
    row per control step (``white[k]``: step k's row), drawn by carrot_mav.lab.sensors itself."""

    def __init__(self, noise: SensorNoise, seed: int, steps: int) -> None:
        sensors = Sensors(noise, seed)
        self.noise = noise
        self.airspeed_bias_m_s = sensors.airspeed_bias_m_s
        self.heading_bias_rad = sensors.heading_bias_rad
        self.white = sensors.white_rows(steps + 1)

    def params(self) -> np.ndarray:
        """The biases, sigmas and filter constants as one float array, for the compiled kernel:
        airspeed bias, heading bias, ground-velocity sigma, airspeed sigma, heading sigma, the wind
        estimate's time constant and gap, the hold filter's time constant and gap, the hold ratio."""
        n = self.noise
        return np.array([self.airspeed_bias_m_s, self.heading_bias_rad, n.ground_velocity_sigma_m_s,
                         n.airspeed_sigma_m_s, n.heading_sigma_rad, WIND_TIME_CONSTANT_S, MAX_GAP_S,
                         WIND_FILTER_S, HOLD_MAX_GAP_S, ENTER_RATIO])


def start_law_inputs(st: LaneState, sensors: LaneSensors | None) -> None:
    """Give the lane state ``st`` its law inputs: ``sensors`` None = the truth."""
    st.sensors = sensors
    st.hold_at = np.full(st.n, np.nan)
    st.l_wn = st.l_we = None  # the law's wind estimate; None: the truth (ground velocity - air velocity)
    st.read_s = None  # the time of the last reading [s]
    read_truth(st)


def read_truth(st: LaneState) -> None:
    """The law sees the model's own state."""
    st.l_gs, st.l_course, st.l_heading, st.l_airspeed = st.gs, st.course, st.heading, st.airspeed


def read_lanes(st: LaneState, k: int, t: float) -> None:
    """Step ``k`` at ``t`` [s]: what every lane's law and sequencer see (``LawInputs.read``), and
    the strong-wind hold's filters on it for the active lanes."""
    s = st.sensors
    if s is None:
        read_truth(st)
        return
    n, z = s.noise, s.white[k]
    vn = st.vn + n.ground_velocity_sigma_m_s * z[0]
    ve = st.ve + n.ground_velocity_sigma_m_s * z[1]
    airspeed = np.maximum(st.airspeed + s.airspeed_bias_m_s + n.airspeed_sigma_m_s * z[2], 0.0)
    heading = wrap_pi_array(st.heading + s.heading_bias_rad + n.heading_sigma_rad * z[3])
    gs = np.hypot(vn, ve)
    st.l_gs, st.l_heading, st.l_airspeed = gs, heading, airspeed
    st.l_course = np.where(gs < 1e-9, heading, np.arctan2(ve, vn))
    raw_n, raw_e = vn - airspeed * np.cos(heading), ve - airspeed * np.sin(heading)
    gap = None if st.read_s is None else t - st.read_s
    st.read_s = t
    wn, we = st.l_wn, st.l_we
    if wn is None or we is None or gap is None or not 0.0 <= gap <= MAX_GAP_S:  # LowPassWind's start
        wn, we = raw_n, raw_e
    else:
        alpha = gap / (WIND_TIME_CONSTANT_S + gap)
        wn, we = wn + alpha * (raw_n - wn), we + alpha * (raw_e - we)
    st.l_wn, st.l_we = wn, we
    _hold_filters(st, gap, t, airspeed, wn, we)


def _hold_filters(st: LaneState, gap: float | None, t: float, airspeed: np.ndarray, wn: np.ndarray,
                  we: np.ndarray) -> None:
    """WindHold.apply's filtered wind and airspeed and its entry test, per lane, on the law's wind
    estimate ``wn``, ``we`` [m/s]."""
    if gap is None or not 0.0 <= gap <= HOLD_MAX_GAP_S:
        st.h_wn, st.h_we, st.h_air = wn, we, airspeed
    else:
        alpha = gap / (WIND_FILTER_S + gap)
        st.h_wn, st.h_we = st.h_wn + alpha * (wn - st.h_wn), st.h_we + alpha * (we - st.h_we)
        dt = min(max(gap, 0.0), HOLD_MAX_GAP_S)
        st.h_air = st.h_air + dt / (WIND_FILTER_S + dt) * (airspeed - st.h_air)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(st.h_air > 0.0, np.hypot(st.h_wn, st.h_we) / st.h_air, math.inf)
    held = st.active & (ratio >= ENTER_RATIO) & np.isnan(st.hold_at)
    st.hold_at = np.where(held, t, st.hold_at)
