"""What the airframe really does, learnt in flight: its roll response and its turn efficiency.

``AirframeEstimator`` is fed, sample by sample, the heading (yaw), the measured bank
(MAVLink ATTITUDE roll), the airspeed and the bank that was commanded since the last sample,
and keeps two estimates, each starting from a nominal value and bounded:

- **turn efficiency** eta = measured heading rate / (g tan(roll) / V_air), the achieved
  fraction of the ideal coordinated turn rate (a real ArduPlane: about 0.74). Learnt only
  while the (filtered) bank is over 10 degrees and the ratio is plausible (0.2-2), through a
  first-order filter of ``efficiency_learn_s``. This is the estimate the attitude profile's
  turn-rate loop (carrot_mav.core.follower.TurnRateLoop) has always trimmed its bank with;
  the planner (carrot_mav.core.airframe_plan) uses the same class.
- **roll time constant** tau of a first-order bank response, roll' = (command - roll) / tau:
  a least-squares fit of the bank's step change against the bank error, over a window of
  ``roll_window_s`` seconds of valid samples (the error over 3 degrees, the roll inside 90 % of the
  bank limit, where a command clamped at the limit still moves it, a regular sample interval). A pure delay shows up as
  a longer tau. The estimate moves only once the window holds enough excitation and 20 samples.

Heading rate and V_air are used, not course rate and ground speed, so the wind does not
enter the efficiency. Pure: times are the vehicle's, passed in; no clock, no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2

EFFICIENCY_BOUNDS = (0.4, 1.5)
"""The turn efficiency estimate stays inside these [-]."""
ROLL_TAU_BOUNDS_S = (0.05, 3.0)
"""The roll time constant estimate stays inside these [s]."""
_FILTER_S = 0.3  # rate and roll filter
_MIN_ROLL_RAD = math.radians(10.0)
_MIN_ERROR_RAD = math.radians(3.0)
_MAX_DT_S = 0.5
_MIN_EXCITATION = 4.0  # sum of (error / 3 deg)^2 over the window before tau moves
_MIN_ROLL_SAMPLES = 20  # and this many samples taken: a handful of big errors is no fit


class AirframeEstimator:
    """Online estimates of turn efficiency and roll time constant (see the module doc).

    roll_tau_s / turn_efficiency: the nominal values it starts from [s] / [-];
    bank_limit_rad: the bank limit the commands are clamped to [rad];
    efficiency_learn_s: filter time of the efficiency [s], > 0;
    roll_window_s: memory of the roll fit, in seconds of valid samples [s], > 0.
    """

    def __init__(self, *, roll_tau_s: float, turn_efficiency: float, bank_limit_rad: float,
                 efficiency_learn_s: float = 1.0, roll_window_s: float = 30.0) -> None:
        for name, value in (("roll_tau_s", roll_tau_s), ("turn_efficiency", turn_efficiency),
                            ("bank_limit_rad", bank_limit_rad), ("efficiency_learn_s", efficiency_learn_s),
                            ("roll_window_s", roll_window_s)):
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be a finite number > 0, got {value}")
        self.nominal_roll_tau_s = roll_tau_s
        self.nominal_turn_efficiency = turn_efficiency
        self.bank_limit_rad = bank_limit_rad
        self.efficiency_learn_s = efficiency_learn_s
        self.roll_window_s = roll_window_s
        self.turn_efficiency = _clip(turn_efficiency, EFFICIENCY_BOUNDS)
        self.roll_tau_s = _clip(roll_tau_s, ROLL_TAU_BOUNDS_S)
        self.measured_rate_rad_s = 0.0
        self.measured_roll_rad = 0.0
        self.efficiency_samples = 0
        self.roll_samples = 0
        self.roll_fitted = False
        """The roll time constant has been fitted at least once (before, it is the starting value)."""
        self._last: tuple[float, float, float | None] | None = None  # time, heading, roll
        self._command: float | None = None
        self._sxx = 0.0
        self._sxy = 0.0
        self._excitation = 0.0
        self._dt_mean = 0.0

    @property
    def last_time_s(self) -> float | None:
        """Vehicle time of the last sample observed [s], None before the first."""
        return None if self._last is None else self._last[0]

    def command(self, bank_rad: float) -> None:
        """The bank commanded from now until the next sample [rad] (clamped to the bank limit)."""
        if math.isfinite(bank_rad):
            self._command = min(max(bank_rad, -self.bank_limit_rad), self.bank_limit_rad)

    def observe(self, time_s: float, heading_rad: float, *, roll_rad: float | None,
                airspeed_m_s: float | None) -> None:
        """A new sample: vehicle time [s], heading [rad], measured bank [rad] and airspeed [m/s]
        (None when unknown: nothing is learnt). A repeated, reordered or late sample (over 0.5 s
        after the last) starts the differences again."""
        values = (time_s, heading_rad) + ((roll_rad,) if roll_rad is not None else ())
        if not all(math.isfinite(v) for v in values):
            return
        last, self._last = self._last, (time_s, heading_rad, roll_rad)
        if last is None:
            return
        dt = time_s - last[0]
        if dt <= 0.0 or dt > _MAX_DT_S:
            return
        raw = wrap_pi(heading_rad - last[1]) / dt
        alpha = dt / (_FILTER_S + dt)
        self.measured_rate_rad_s += alpha * (raw - self.measured_rate_rad_s)
        if roll_rad is None:
            return
        self.measured_roll_rad += alpha * (roll_rad - self.measured_roll_rad)
        if airspeed_m_s is not None and math.isfinite(airspeed_m_s):
            self._learn_efficiency(dt, airspeed_m_s)
        if last[2] is not None and self._command is not None:
            self._learn_roll(dt, last[2], roll_rad)

    def _learn_efficiency(self, dt: float, airspeed_m_s: float) -> None:
        roll = self.measured_roll_rad
        if abs(roll) < _MIN_ROLL_RAD or airspeed_m_s < 1.0:
            return
        ratio = self.measured_rate_rad_s / (GRAVITY_M_S2 * math.tan(roll) / airspeed_m_s)
        if not 0.2 < ratio < 2.0:
            return  # rolling through a reversal: the ratio means nothing
        self.turn_efficiency += min(1.0, dt / self.efficiency_learn_s) * (ratio - self.turn_efficiency)
        self.turn_efficiency = _clip(self.turn_efficiency, EFFICIENCY_BOUNDS)
        self.efficiency_samples += 1

    def _learn_roll(self, dt: float, roll_before: float, roll_now: float) -> None:
        assert self._command is not None
        error = self._command - roll_before
        limit = self.bank_limit_rad
        regular = self._dt_mean == 0.0 or 0.5 * self._dt_mean <= dt <= 2.0 * self._dt_mean
        # the sample interval is followed on every sample, taken or not: judged only against
        # the taken ones, one odd first interval would refuse every regular one after it
        self._dt_mean = dt if self._dt_mean == 0.0 else self._dt_mean + 0.05 * (dt - self._dt_mean)
        if abs(error) < _MIN_ERROR_RAD or max(abs(roll_before), abs(roll_now)) > 0.9 * limit or not regular:
            return
        keep = 1.0 - min(1.0, dt / self.roll_window_s)
        x = error * dt
        self._sxx = keep * self._sxx + x * x
        self._sxy = keep * self._sxy + x * (roll_now - roll_before)
        self._excitation = keep * self._excitation + (error / _MIN_ERROR_RAD) ** 2 * dt / 0.05
        self.roll_samples += 1
        if self._excitation < _MIN_EXCITATION or self.roll_samples < _MIN_ROLL_SAMPLES or self._sxx <= 0.0:
            return
        slope = self._sxy / self._sxx  # = (1 - exp(-dt / tau)) / dt
        fraction = slope * self._dt_mean
        if not 0.0 < fraction < 1.0:
            tau = ROLL_TAU_BOUNDS_S[0] if fraction >= 1.0 else ROLL_TAU_BOUNDS_S[1]
        else:
            tau = -self._dt_mean / math.log(1.0 - fraction)
        self.roll_tau_s = _clip(tau, ROLL_TAU_BOUNDS_S)
        self.roll_fitted = True

    def summary(self) -> dict[str, float | int]:
        """The estimates for a flight summary: ``roll_tau_s``, ``turn_efficiency`` and how many
        samples each learnt from."""
        return {"roll_tau_s": round(self.roll_tau_s, 4), "turn_efficiency": round(self.turn_efficiency, 4),
                "roll_samples": self.roll_samples, "efficiency_samples": self.efficiency_samples}


def _clip(value: float, bounds: tuple[float, float]) -> float:
    return min(max(value, bounds[0]), bounds[1])
