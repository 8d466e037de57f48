"""The ``course`` output profile's point: a turn-rate command carried by a position setpoint.

PX4 in fixed-wing OFFBOARD flies to a position setpoint with its own lateral loop and keeps
its own altitude and airspeed control (AUTOPILOTS.md); fed a point moved every step along
a desired course it steers that course. To get the law's course rate rather than just its
course, the point is placed where the autopilot's bearing loop turns at that rate: with
the loop modelled as first order, course rate = (bearing to the point - course) / tau, the
point's bearing is ``course + tau r (1 + trim)``, within +-``max_lead_rad``. ``tau`` was
measured on the fake vehicle's px4 personality (2.0 s, which matches PX4 SITL's 5.7 s to
within 5 degrees of a course step); the trim, learnt from the measured course rate as the
attitude profile's turn-rate loop does, takes up the difference on a real autopilot.

The point is ``distance_m`` ahead: max(``min_distance_m``, ``lead_time_s`` of ground speed,
``turn_radii`` turn radii at the bank limit), so that the autopilot never reaches it (it
would circle it, as PX4 does a fixed point) even if the stream stops until its own loss
timeout (1.6 s on PX4) takes over. Pure: no clock, no I/O; time comes in as an argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2, PointNE

_MIN_RATE_RAD_S = 0.03  # the trim learns only from clear turns
_FILTER_S = 0.3


@dataclass(frozen=True, kw_only=True, slots=True)
class CourseSetpointParams:
    """Where the ``course`` profile puts its point.

    time_constant_s: tau of the autopilot's bearing loop [s], > 0
    min_distance_m: the point is at least this far ahead [m], > 0
    lead_time_s: ... and at least this many seconds of ground speed [s], >= 0
    turn_radii: ... and at least this many turn radii at ``bank_limit_rad`` [-], >= 0
    max_lead_rad: largest angle between the present course and the point's bearing [rad],
        (0, pi)
    bank_limit_rad: the autopilot's bank limit, for the turn radius [rad], (0, 1.4]
    trim_gain_per_s: integral gain of the trim on the relative course-rate error [1/s], >= 0
    trim_limit: |trim| <= this [-], [0, 1)
    """

    time_constant_s: float = 2.0
    min_distance_m: float = 500.0
    lead_time_s: float = 30.0
    turn_radii: float = 10.0
    max_lead_rad: float = math.radians(150.0)
    bank_limit_rad: float = math.radians(50.0)
    trim_gain_per_s: float = 0.5
    trim_limit: float = 0.6

    def __post_init__(self) -> None:
        checks = {
            "time_constant_s": self.time_constant_s > 0.0, "min_distance_m": self.min_distance_m > 0.0,
            "lead_time_s": self.lead_time_s >= 0.0, "turn_radii": self.turn_radii >= 0.0,
            "max_lead_rad": 0.0 < self.max_lead_rad < math.pi,
            "bank_limit_rad": 0.0 < self.bank_limit_rad <= 1.4,
            "trim_gain_per_s": self.trim_gain_per_s >= 0.0, "trim_limit": 0.0 <= self.trim_limit < 1.0,
        }
        for name, ok in checks.items():
            if not ok or math.isnan(getattr(self, name)):
                raise ValueError(f"{name} out of range, got {getattr(self, name)}")


@dataclass(frozen=True, kw_only=True, slots=True)
class CoursePoint:
    """One step's setpoint: the point (local metres), its bearing [rad] and distance [m]."""

    point: PointNE
    bearing_rad: float
    distance_m: float


class CourseSetpoint:
    """Turn-rate command -> the point to send, with a trim learnt from the measured course rate."""

    def __init__(self, params: CourseSetpointParams) -> None:
        self.params = params
        self.trim = 0.0
        self.measured_rate_rad_s = 0.0
        self._last: tuple[float, float] | None = None  # (time_s, course_rad)
        self._last_command = 0.0
        self._saturated = False

    def distance_m(self, ground_speed_m_s: float) -> float:
        """How far ahead the point goes at this ground speed [m]."""
        p = self.params
        speed = max(ground_speed_m_s, 0.0)
        radius = speed * speed / (GRAVITY_M_S2 * math.tan(p.bank_limit_rad))
        return max(p.min_distance_m, p.lead_time_s * speed, p.turn_radii * radius)

    def observe(self, time_s: float, course_rad: float) -> None:
        """Feed the course over ground [rad] at ``time_s`` [s]; learns the trim from the
        measured rate while the last command was a clear, unsaturated turn."""
        if self._last is not None:
            dt = time_s - self._last[0]
            if dt <= 0.0 or dt > 1.0:  # repeated, reordered or after a gap: start again
                self._last = (time_s, course_rad)
                return
            raw = wrap_pi(course_rad - self._last[1]) / dt
            self.measured_rate_rad_s += dt / (_FILTER_S + dt) * (raw - self.measured_rate_rad_s)
            commanded = self._last_command
            if abs(commanded) > _MIN_RATE_RAD_S and not self._saturated:
                error = (commanded - self.measured_rate_rad_s) / commanded
                limit = self.params.trim_limit
                self.trim = min(max(self.trim + self.params.trim_gain_per_s * error * dt, -limit), limit)
        self._last = (time_s, course_rad)

    def point_for(self, position: PointNE, course_rad: float, ground_speed_m_s: float,
                  rate_rad_s: float) -> CoursePoint:
        """The setpoint that makes the autopilot turn at ``rate_rad_s`` (+ right) from ``course_rad``."""
        p = self.params
        self._last_command = rate_rad_s
        lead = p.time_constant_s * rate_rad_s * (1.0 + self.trim)
        self._saturated = abs(lead) >= p.max_lead_rad
        lead = min(max(lead, -p.max_lead_rad), p.max_lead_rad)
        bearing = wrap_pi(course_rad + lead)
        dist = self.distance_m(ground_speed_m_s)
        point = PointNE(north_m=position.north_m + dist * math.cos(bearing),
                        east_m=position.east_m + dist * math.sin(bearing))
        return CoursePoint(point=point, bearing_rad=bearing, distance_m=dist)
