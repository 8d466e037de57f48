"""The companion's brain for one control step, pure: telemetry sample in, command out.

``Follower`` owns the sequencer and the law: each new position sample gives the active
leg, the law's output and the altitude and speed to hold. ``TurnRateLoop`` turns a
commanded course rate into a bank angle for autopilots that take bank (ArduPlane):
phi = atan(V_air r (1 + trim) / g), where the trim integrates the relative error between
commanded and measured course rate, within limits. A real ArduPlane turned at about 74 %
of the ideal coordinated rate at a held bank (AUTOPILOTS.md): the trim absorbs that.
No clock and no I/O: times are the vehicle's own (time_boot_ms), passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.geo import GeoPoint, PointNE
from carrot_mav.guidance import (
    GRAVITY_M_S2,
    CarrotGains,
    Guidance,
    NavState,
    follow_line,
    follow_orbit,
    wrap_pi,
)
from carrot_mav.mission import Mission
from carrot_mav.sequencer import Leg, Sequencer, SequencerSettings


@dataclass(frozen=True, kw_only=True, slots=True)
class Sample:
    """One telemetry sample in the local frame.

    time_s: vehicle boot time [s]; position: local north/east [m]; alt_m: altitude above
    the origin [m]; course_rad / ground_speed_m_s: from the GPS velocity; heading_rad:
    yaw [rad]; airspeed_m_s [m/s] (ground speed when the vehicle reports none).
    """

    time_s: float
    position: PointNE
    alt_m: float
    course_rad: float
    ground_speed_m_s: float
    heading_rad: float
    airspeed_m_s: float


@dataclass(frozen=True, kw_only=True, slots=True)
class StepOutput:
    """What one control step decided."""

    leg: Leg
    guidance: Guidance
    alt_m: float
    speed_m_s: float | None
    complete: bool


class Follower:
    """Sequencer + law for a mission, fed samples in time order."""

    def __init__(self, mission: Mission, origin: GeoPoint, gains: CarrotGains, settings: SequencerSettings,
                 *, start: PointNE, start_alt_m: float) -> None:
        self.gains = gains
        self.sequencer = Sequencer(mission, origin, settings, start=start, start_alt_m=start_alt_m)

    def step(self, sample: Sample) -> StepOutput:
        leg = self.sequencer.update(sample.position, sample.alt_m, sample.time_s, sample.ground_speed_m_s)
        nav = NavState(position=sample.position, course_rad=sample.course_rad,
                       ground_speed_m_s=sample.ground_speed_m_s, heading_rad=sample.heading_rad,
                       airspeed_m_s=sample.airspeed_m_s)
        if leg.line is not None:
            guidance = follow_line(nav, leg.line, self.gains)
        else:
            assert leg.orbit is not None
            guidance = follow_orbit(nav, leg.orbit, self.gains)
        return StepOutput(leg=leg, guidance=guidance, alt_m=leg.alt_m, speed_m_s=leg.speed_m_s,
                          complete=self.sequencer.complete)


class TurnRateLoop:
    """Course-rate command -> bank angle, with an integral trim on the measured rate.

    gain_per_s: integral gain on the relative rate error [1/s], >= 0 (0 = open loop)
    trim_limit: |trim| <= this (a fraction of the commanded rate), in [0, 1)
    bank_limit_rad: the bank command never exceeds this [rad]
    The trim only learns while the commanded rate is well away from zero (0.03 rad/s)
    and the bank is not at its limit, so straight flight and saturation do not wind it up.
    """

    _MIN_RATE_RAD_S = 0.03
    _FILTER_S = 0.3

    def __init__(self, *, gain_per_s: float, trim_limit: float, bank_limit_rad: float) -> None:
        if gain_per_s < 0.0 or not 0.0 <= trim_limit < 1.0 or not 0.0 < bank_limit_rad < 1.5:
            raise ValueError("gain_per_s >= 0, trim_limit in [0, 1), bank_limit_rad in (0, 1.5)")
        self.gain_per_s = gain_per_s
        self.trim_limit = trim_limit
        self.bank_limit_rad = bank_limit_rad
        self.trim = 0.0
        self.measured_rate_rad_s = 0.0
        self._last: tuple[float, float] | None = None  # (time_s, course_rad)
        self._last_command = 0.0
        self._saturated = False

    def observe(self, time_s: float, course_rad: float) -> None:
        """Feed the course over ground; updates the measured (filtered) course rate and the trim."""
        if self._last is not None:
            dt = time_s - self._last[0]
            if dt <= 0.0 or dt > 1.0:  # repeated, reordered or after a gap: start again
                self._last = (time_s, course_rad)
                return
            raw = wrap_pi(course_rad - self._last[1]) / dt
            alpha = dt / (self._FILTER_S + dt)
            self.measured_rate_rad_s += alpha * (raw - self.measured_rate_rad_s)
            commanded = self._last_command
            if abs(commanded) > self._MIN_RATE_RAD_S and not self._saturated:
                error = (commanded - self.measured_rate_rad_s) / commanded
                self.trim += self.gain_per_s * error * dt
                self.trim = min(max(self.trim, -self.trim_limit), self.trim_limit)
        self._last = (time_s, course_rad)

    def bank_for(self, rate_rad_s: float, airspeed_m_s: float) -> float:
        """The bank to command for this course rate [rad], within the bank limit."""
        self._last_command = rate_rad_s
        wanted = math.atan(max(airspeed_m_s, 0.0) * rate_rad_s * (1.0 + self.trim) / GRAVITY_M_S2)
        limit = self.bank_limit_rad
        self._saturated = abs(wanted) >= limit
        return min(max(wanted, -limit), limit)
