"""What a companion measures, for the offline simulator: the model's truth with sensor noise.

The law and the sequencer in a simulated flight see what a companion would read over
MAVLink, not the model's state (``simulation.law_inputs: estimated``, the default):

- ground velocity (GLOBAL_POSITION_INT vx, vy): truth + white noise, sigma
  ``ground_velocity_sigma_m_s`` per axis, drawn anew every control step; the course and
  ground speed the law steers by are taken from this measured velocity;
- airspeed (VFR_HUD airspeed): truth + a bias drawn once per flight, uniform within
  +-``airspeed_bias_max_m_s``, + white noise ``airspeed_sigma_m_s`` (never below 0);
- heading (ATTITUDE yaw): truth + a bias drawn once per flight, uniform within
  +-``heading_bias_max_rad``, + white noise ``heading_sigma_rad`` (an autopilot's EKF yaw is
  smooth from sample to sample; its error is mostly the slowly varying offset);
- position and roll (ATTITUDE roll, which the adaptive law learns from): the truth (GPS position
  noise is not modelled; the metrics use the truth too).

The wind the law gets is carrot_mav.core.wind_estimate's estimate from these measurements,
the same estimator the companion runs. Every draw comes from one generator seeded with
``simulation.sensor_seed``, so a flight is repeatable and every law in ``compare`` meets the
same biases (the white noise follows the step count).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.model import AircraftState, Wind

_BLOCK = 4096  # white-noise samples drawn at a time


@dataclass(frozen=True, kw_only=True, slots=True)
class SensorNoise:
    """The noise model of the simulated companion's measurements (all >= 0).

    ground_velocity_sigma_m_s: GPS velocity noise per axis [m/s]; airspeed_sigma_m_s:
    airspeed noise [m/s]; airspeed_bias_max_m_s: per-flight airspeed bias bound [m/s];
    heading_sigma_rad: yaw noise [rad]; heading_bias_max_rad: per-flight yaw bias bound [rad].
    """

    ground_velocity_sigma_m_s: float = 0.2
    airspeed_sigma_m_s: float = 0.5
    airspeed_bias_max_m_s: float = 1.0
    heading_sigma_rad: float = math.radians(0.3)
    heading_bias_max_rad: float = math.radians(3.0)

    def __post_init__(self) -> None:
        for name in ("ground_velocity_sigma_m_s", "airspeed_sigma_m_s", "airspeed_bias_max_m_s",
                     "heading_sigma_rad", "heading_bias_max_rad"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")

    def as_dict(self) -> dict[str, float]:
        """The noise model for a summary (angles in degrees)."""
        return {"ground_velocity_sigma_m_s": self.ground_velocity_sigma_m_s,
                "airspeed_sigma_m_s": self.airspeed_sigma_m_s,
                "airspeed_bias_max_m_s": self.airspeed_bias_max_m_s,
                "heading_sigma_deg": round(math.degrees(self.heading_sigma_rad), 9),
                "heading_bias_max_deg": round(math.degrees(self.heading_bias_max_rad), 9)}


@dataclass(frozen=True, kw_only=True, slots=True)
class Measured:
    """One step's measurements: ground velocity (north, east) [m/s], airspeed [m/s], heading [rad]."""

    ground_north_m_s: float
    ground_east_m_s: float
    airspeed_m_s: float
    heading_rad: float

    @property
    def ground_speed_m_s(self) -> float:
        """Measured ground speed [m/s]."""
        return math.hypot(self.ground_north_m_s, self.ground_east_m_s)

    @property
    def course_rad(self) -> float:
        """Course of the measured ground velocity [rad] (the measured heading when it is ~0)."""
        if self.ground_speed_m_s < 1e-9:
            return self.heading_rad
        return math.atan2(self.ground_east_m_s, self.ground_north_m_s)


class Sensors:
    """The simulated companion's sensors for one flight: ``measure(state, wind)`` per step.

    ``airspeed_bias_m_s`` and ``heading_bias_rad``: this flight's biases (drawn from ``seed``).
    """

    def __init__(self, noise: SensorNoise, seed: int) -> None:
        self.noise = noise
        self._rng = np.random.default_rng(seed)
        self.airspeed_bias_m_s = float(self._rng.uniform(-1.0, 1.0)) * noise.airspeed_bias_max_m_s
        self.heading_bias_rad = float(self._rng.uniform(-1.0, 1.0)) * noise.heading_bias_max_rad
        self._block = np.empty((0, 4))
        self._next = 0

    def _white(self) -> np.ndarray:
        if self._next >= len(self._block):
            self._block = self._rng.standard_normal((_BLOCK, 4))
            self._next = 0
        row = self._block[self._next]
        self._next += 1
        return row

    def white_rows(self, count: int) -> np.ndarray:
        """The next ``count`` white-noise rows (count x 4 standard normals: ground north, ground
        east, airspeed, heading), the very rows the next ``count`` calls of ``measure`` would use."""
        out = np.empty((count, 4))
        filled = 0
        while filled < count:
            if self._next >= len(self._block):
                self._block = self._rng.standard_normal((_BLOCK, 4))
                self._next = 0
            take = min(count - filled, len(self._block) - self._next)
            out[filled:filled + take] = self._block[self._next:self._next + take]
            self._next += take
            filled += take
        return out

    def measure(self, state: AircraftState, wind: Wind) -> Measured:
        """What the companion would read now, for the model's ``state`` in ``wind``."""
        n = self.noise
        z = self._white()
        vn, ve = state.ground_velocity(wind)
        airspeed = state.airspeed_m_s + self.airspeed_bias_m_s + n.airspeed_sigma_m_s * float(z[2])
        heading = wrap_pi(state.heading_rad + self.heading_bias_rad + n.heading_sigma_rad * float(z[3]))
        return Measured(ground_north_m_s=vn + n.ground_velocity_sigma_m_s * float(z[0]),
                        ground_east_m_s=ve + n.ground_velocity_sigma_m_s * float(z[1]),
                        airspeed_m_s=max(airspeed, 0.0), heading_rad=heading)
