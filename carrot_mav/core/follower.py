"""The companion's brain for one control step, pure: telemetry sample in, command out.

``Follower`` owns the sequencer and the law: each new position sample gives the active
leg, the law's output and the altitude and speed to hold. ``TurnRateLoop`` turns a
commanded turn (heading) rate into a bank angle for autopilots that take bank (ArduPlane):
phi = atan(V_air r (1 + trim) / g), where the trim integrates the relative error between
commanded and measured heading rate, within limits. (The law's output is the heading rate
that gives its course rate in wind, so the loop closes on the heading, not the course.) A real ArduPlane
turned at about 74 %
of the ideal coordinated rate at a held bank (AUTOPILOTS.md): the trim absorbs that.
No clock and no I/O: times are the vehicle's own (time_boot_ms), passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from carrot_mav.core.actions import DoCommand, HandOver
from carrot_mav.core.airframe_estimate import AirframeEstimator
from carrot_mav.core.geo import GRAVITY_M_S2, GeoPoint, PointNE
from carrot_mav.core.guidance import Guidance, NavState
from carrot_mav.core.leg import AltitudeTarget
from carrot_mav.core.legs import Leg
from carrot_mav.core.mission import Mission
from carrot_mav.core.pilot import LawChoice, airframe_plan_of, make_pilot, wind_hold_of
from carrot_mav.core.strong_wind import WindRecord
from carrot_mav.core.wind_estimate import WindEstimator, wind_triangle


@dataclass(frozen=True, kw_only=True, slots=True)
class Sample:
    """One telemetry sample in the local frame.

    time_s: vehicle boot time [s]; position: local north/east [m]; alt_m: altitude above
    the origin [m]; course_rad / ground_speed_m_s: from the GPS velocity; heading_rad:
    yaw [rad]; airspeed_m_s [m/s], None when the vehicle reports none (the ground speed
    stands in for it, and no wind is estimated); roll_rad: measured bank [rad] or None.
    """

    time_s: float
    position: PointNE
    alt_m: float
    course_rad: float
    ground_speed_m_s: float
    heading_rad: float
    airspeed_m_s: float | None
    roll_rad: float | None = None

    @property
    def airspeed_or_ground_m_s(self) -> float:
        """The airspeed [m/s], or the ground speed when the vehicle reports none."""
        return self.ground_speed_m_s if self.airspeed_m_s is None else self.airspeed_m_s

    def wind_estimate(self) -> tuple[float, float] | None:
        """This sample's raw wind (north, east) [m/s] = ground velocity - air velocity along the
        heading (carrot_mav.core.wind_estimate.wind_triangle); None without airspeed."""
        if self.airspeed_m_s is None:
            return None
        return wind_triangle(self.ground_speed_m_s * math.cos(self.course_rad),
                             self.ground_speed_m_s * math.sin(self.course_rad), self.airspeed_m_s, self.heading_rad)


@dataclass(frozen=True, kw_only=True, slots=True)
class StepOutput:
    """What one control step decided: the active leg, the law's output, the altitude and
    speed to hold, whether the mission is complete, the DO commands to execute now (of the
    legs entered in this step) and, when the active leg hands over, where to."""

    leg: Leg
    guidance: Guidance
    alt_m: float
    speed_m_s: float | None
    complete: bool
    """The mission is over (the final leg entered), whether or not every waypoint was
    reached: ``Follower.sequencer.complete`` says that."""
    actions: tuple[DoCommand, ...] = ()

    @property
    def altitude(self) -> AltitudeTarget | None:
        """The active leg's altitude in its item's own reference (None: ``alt_m`` above home)."""
        return self.leg.altitude

    @property
    def hand_over(self) -> HandOver | None:
        """The hand-over of the active leg (the autopilot flies from there), or None."""
        return self.leg.hand_over


class Follower:
    """Sequencer + law for a mission (any law of ``carrot_mav.core.pilot``), fed samples in time
    order; the legs start at item ``start_seq`` (after an autopilot's take-off, the item it was
    heading for)."""

    def __init__(self, mission: Mission, origin: GeoPoint, choice: LawChoice, *, start: PointNE,
                 start_alt_m: float, start_seq: int = 1) -> None:
        self.sequencer, self._steer = make_pilot(mission, origin, choice, start=start, start_alt_m=start_alt_m,
                                                 start_seq=start_seq)
        self.wind = WindRecord()
        self.wind_estimator = WindEstimator()

    def step(self, sample: Sample) -> StepOutput:
        """Advance the sequencer to ``sample`` and run the law on the active leg (the law and
        the sequencer get the filtered wind estimate, carrot_mav.core.wind_estimate)."""
        wind = self.wind_estimator.update(sample.time_s, sample.ground_speed_m_s * math.cos(sample.course_rad),
                                          sample.ground_speed_m_s * math.sin(sample.course_rad),
                                          sample.airspeed_m_s, sample.heading_rad)
        self.wind.observe(sample.time_s, wind, sample.airspeed_m_s)
        leg = self.sequencer.update(sample.position, sample.alt_m, sample.time_s, sample.ground_speed_m_s,
                                    wind_m_s=wind)
        nav = NavState(position=sample.position, course_rad=sample.course_rad,
                       ground_speed_m_s=sample.ground_speed_m_s, heading_rad=sample.heading_rad,
                       airspeed_m_s=sample.airspeed_or_ground_m_s, wind_m_s=wind, roll_rad=sample.roll_rad)
        guidance = self._steer(nav, leg, sample.time_s)
        return StepOutput(leg=leg, guidance=guidance, alt_m=leg.alt_m, speed_m_s=leg.speed_m_s,
                          complete=self.sequencer.finished, actions=tuple(self.sequencer.take_actions()))

    def note_bank_command(self, bank_rad: float) -> None:
        """The bank [rad] the output profile really sent for the last step (the adaptive law's
        roll fit uses it instead of the ideal bank of the commanded rate)."""
        plan = airframe_plan_of(self._steer)
        if plan is not None:
            plan.command_bank(bank_rad)

    def airframe_summary(self) -> dict[str, Any] | None:
        """The adaptive law's estimates (roll time constant, turn efficiency), None without it."""
        plan = airframe_plan_of(self._steer)
        return None if plan is None else plan.estimator.summary()

    def wind_summary(self) -> dict[str, Any]:
        """The flight's wind keys for the summary (carrot_mav.core.strong_wind.WindRecord.summary)."""
        return self.wind.summary(wind_hold_of(self._steer))


class TurnRateLoop:
    """Turn-rate command -> bank angle, with an integral trim on the measured rate.

    gain_per_s: integral gain on the relative rate error [1/s], >= 0 (0 = open loop)
    trim_limit: |trim| <= this (a fraction of the commanded rate), in [0, 1)
    bank_limit_rad: the bank command never exceeds this [rad]
    estimator: the airframe estimator it learns the turn efficiency with (default: its own,
        from efficiency 1 and roll time constant 0.5 s); ``estimator.command`` is told every bank.
    The trim only learns while the commanded rate is well away from zero (0.03 rad/s)
    and the bank is not at its limit, so straight flight and saturation do not wind it up.
    """

    _MIN_RATE_RAD_S = 0.03

    def __init__(self, *, gain_per_s: float, trim_limit: float, bank_limit_rad: float,
                 estimator: AirframeEstimator | None = None) -> None:
        if gain_per_s < 0.0 or not 0.0 <= trim_limit < 1.0 or not 0.0 < bank_limit_rad < 1.5:
            raise ValueError("gain_per_s >= 0, trim_limit in [0, 1), bank_limit_rad in (0, 1.5)")
        self.gain_per_s = gain_per_s
        self.trim_limit = trim_limit
        self.bank_limit_rad = bank_limit_rad
        self.estimator = estimator if estimator is not None else AirframeEstimator(
            roll_tau_s=0.5, turn_efficiency=1.0, bank_limit_rad=bank_limit_rad)
        self.trim = 0.0
        self._last_command = 0.0
        self._saturated = False

    @property
    def measured_rate_rad_s(self) -> float:
        """The filtered measured heading rate [rad/s] (the estimator's)."""
        return self.estimator.measured_rate_rad_s

    @property
    def measured_roll_rad(self) -> float:
        """The filtered measured bank [rad] (the estimator's)."""
        return self.estimator.measured_roll_rad

    def observe(self, time_s: float, heading_rad: float, *, roll_rad: float | None = None,
                airspeed_m_s: float | None = None) -> None:
        """Feed the heading (yaw) and, when known, the measured roll and airspeed.

        The trim learns from the measured turn rate: with roll and airspeed, directly from
        the airframe's turn efficiency eta = r V / (g tan(roll)) that the estimator learns
        whenever the bank is over 10 degrees (trim = 1/eta - 1; this works at the bank limit
        too); otherwise by integrating the relative error between commanded and measured rate.
        """
        estimator = self.estimator
        before = estimator.efficiency_samples
        last = estimator.last_time_s
        estimator.observe(time_s, heading_rad, roll_rad=roll_rad, airspeed_m_s=airspeed_m_s)
        if last is None or not 0.0 < time_s - last <= 1.0:
            return
        if roll_rad is not None and airspeed_m_s is not None:
            if estimator.efficiency_samples > before and self.gain_per_s > 0.0:
                target = 1.0 / estimator.turn_efficiency - 1.0
                self.trim = min(max(target, -self.trim_limit), self.trim_limit)
        else:
            self._learn_from_command(time_s - last)

    def _learn_from_command(self, dt: float) -> None:
        commanded = self._last_command
        if abs(commanded) > self._MIN_RATE_RAD_S and not self._saturated:
            error = (commanded - self.measured_rate_rad_s) / commanded
            self.trim += self.gain_per_s * error * dt
            self.trim = min(max(self.trim, -self.trim_limit), self.trim_limit)

    def bank_for(self, rate_rad_s: float, airspeed_m_s: float) -> float:
        """The bank to command for this course rate [rad], within the bank limit."""
        self._last_command = rate_rad_s
        wanted = math.atan(max(airspeed_m_s, 0.0) * rate_rad_s * (1.0 + self.trim) / GRAVITY_M_S2)
        limit = self.bank_limit_rad
        self._saturated = abs(wanted) >= limit
        bank = min(max(wanted, -limit), limit)
        self.estimator.command(bank)
        return bank
