"""The wind as a companion can know it: the wind triangle from measured ground velocity,
airspeed and heading, low-pass filtered on the vehicle's time.

One estimator for the companion (carrot_mav.core.follower, from GLOBAL_POSITION_INT vx/vy,
VFR_HUD airspeed and ATTITUDE yaw) and the offline simulator (carrot_mav.lab.simulate, from
the same quantities measured with noise, carrot_mav.lab.sensors):

    raw wind = ground velocity - airspeed (cos heading, sin heading)        [m/s, north/east]
    estimate' = (raw - estimate) / tau                                      (first order)

discretised as estimate += dt / (tau + dt) (raw - estimate). The first sample, and the first
after a gap longer than ``MAX_GAP_S``, starts the filter at the raw value; a sample without an
airspeed clears it (no estimate until airspeed comes back). A constant wind measured without
error is estimated exactly from the first sample on. With white measurement noise the
estimate's spread is about sigma sqrt(dt / (2 tau)); a constant airspeed bias b and heading bias
h leave an error of up to |b| + V_air |sin h| on straight legs, which turns round with the
heading (and so partly averages out) in turns.
Pure: times come in as arguments, no clock, no I/O.
"""

from __future__ import annotations

import math

WIND_TIME_CONSTANT_S = 3.0
"""Time constant of the companion's and the simulator's wind estimate [s]."""
MAX_GAP_S = 5.0
"""A longer gap between samples [s] restarts the filter."""


def wind_triangle(ground_north_m_s: float, ground_east_m_s: float, airspeed_m_s: float,
                  heading_rad: float) -> tuple[float, float]:
    """Wind (north, east) [m/s]: ground velocity minus the air velocity along the heading."""
    return (ground_north_m_s - airspeed_m_s * math.cos(heading_rad),
            ground_east_m_s - airspeed_m_s * math.sin(heading_rad))


def crab_angle(crosswind_m_s: float, airspeed_m_s: float) -> float | None:
    """The wind triangle's crab [rad]: how far to turn the heading from a course, toward the
    wind, so that the air velocity plus a wind ``crosswind_m_s`` [m/s] across that course
    (+ = blowing toward its right) points along it: asin(crosswind / V_air), the heading being
    course - crab. None when the crosswind exceeds the airspeed (by more than rounding)."""
    if not airspeed_m_s > 0.0 or abs(crosswind_m_s) > airspeed_m_s * (1.0 + 1e-9):
        return None
    return math.asin(min(max(crosswind_m_s / airspeed_m_s, -1.0), 1.0))


class LowPassWind:
    """First-order low-pass filter of a wind vector on the vehicle's time.

    time_constant_s: tau [s], > 0. ``update(time_s, wind)`` returns the filtered value, or
    None (and forgets) when ``wind`` is None; ``wind``: the present estimate or None.
    """

    def __init__(self, time_constant_s: float = WIND_TIME_CONSTANT_S) -> None:
        if not (math.isfinite(time_constant_s) and time_constant_s > 0.0):
            raise ValueError(f"time_constant_s must be > 0, got {time_constant_s}")
        self.time_constant_s = time_constant_s
        self.wind: tuple[float, float] | None = None
        self._time_s: float | None = None

    def update(self, time_s: float, wind_m_s: tuple[float, float] | None) -> tuple[float, float] | None:
        """Feed one raw wind (north, east) [m/s] at ``time_s`` [s]; the filtered wind."""
        if wind_m_s is None or not all(math.isfinite(w) for w in wind_m_s):
            self.wind, self._time_s = None, None
            return None
        dt = None if self._time_s is None else time_s - self._time_s
        if self.wind is None or dt is None or not 0.0 <= dt <= MAX_GAP_S:
            self.wind = (float(wind_m_s[0]), float(wind_m_s[1]))
        else:
            alpha = dt / (self.time_constant_s + dt)
            self.wind = (self.wind[0] + alpha * (wind_m_s[0] - self.wind[0]),
                         self.wind[1] + alpha * (wind_m_s[1] - self.wind[1]))
        self._time_s = time_s
        return self.wind


class WindEstimator:
    """The wind estimate from measured ground velocity, airspeed and heading.

    ``update(time_s, ground_north_m_s, ground_east_m_s, airspeed_m_s, heading_rad)`` ->
    the filtered wind (north, east) [m/s], or None while no airspeed is measured
    (``airspeed_m_s`` None). ``wind``: the present estimate.
    """

    def __init__(self, time_constant_s: float = WIND_TIME_CONSTANT_S) -> None:
        self._filter = LowPassWind(time_constant_s)

    @property
    def wind(self) -> tuple[float, float] | None:
        """The present estimate (north, east) [m/s], or None."""
        return self._filter.wind

    def update(self, time_s: float, ground_north_m_s: float, ground_east_m_s: float,
               airspeed_m_s: float | None, heading_rad: float) -> tuple[float, float] | None:
        """One set of measurements at ``time_s`` [s] -> the estimate (None without airspeed)."""
        if airspeed_m_s is None:
            return self._filter.update(time_s, None)
        raw = wind_triangle(ground_north_m_s, ground_east_m_s, airspeed_m_s, heading_rad)
        return self._filter.update(time_s, raw)
