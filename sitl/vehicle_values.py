"""The values that cross between the simulated vehicle and its MAVLink face.

Inward: the guided setpoints the vehicle is given (``AttitudeSetpoint``, ``HeadingHold``).
Outward: what it reports (``NavOutput``, the NAV_CONTROLLER_OUTPUT figures) and what it
wants to say (``StatusText``, ``ItemReached``), queued as events. Plain frozen records,
SI units and radians; the MAVLink encoding of each lives in sitl/telemetry.py.
"""

from __future__ import annotations

from dataclasses import dataclass

SEVERITY_WARNING, SEVERITY_NOTICE, SEVERITY_INFO = 4, 5, 6
"""MAV_SEVERITY values the vehicle's STATUSTEXT uses."""


@dataclass(frozen=True, kw_only=True, slots=True)
class StatusText:
    """A STATUSTEXT the vehicle wants sent: MAV_SEVERITY and at most 50 characters of text."""

    severity: int
    text: str


@dataclass(frozen=True, kw_only=True, slots=True)
class ItemReached:
    """A MISSION_ITEM_REACHED the vehicle wants sent: the seq of the item reached in AUTO."""

    seq: int


VehicleEvent = StatusText | ItemReached
"""Anything the vehicle queues in ``Vehicle.events``."""


@dataclass(frozen=True, kw_only=True, slots=True)
class AttitudeSetpoint:
    """A SET_ATTITUDE_TARGET as ArduPlane reads it: roll always; pitch (None = the
    autopilot's own) and thrust in [0, 1] (None = the autopilot's own throttle);
    ``time_s`` is the simulated time it arrived."""

    roll_rad: float
    pitch_rad: float | None
    thrust: float | None
    time_s: float


@dataclass(frozen=True, kw_only=True, slots=True)
class HeadingHold:
    """GUIDED_CHANGE_HEADING: hold a course (``use_course``) or heading [rad], turning with
    at most ``accel_limit_m_s2`` of lateral acceleration."""

    target_rad: float
    use_course: bool
    accel_limit_m_s2: float


@dataclass(frozen=True, kw_only=True, slots=True)
class NavOutput:
    """What NAV_CONTROLLER_OUTPUT reports [rad, m]: bank and pitch asked for, desired
    course, bearing and distance to the target, cross-track error."""

    bank_rad: float = 0.0
    pitch_rad: float = 0.0
    desired_course_rad: float = 0.0
    target_bearing_rad: float = 0.0
    target_dist_m: float = 0.0
    xtrack_m: float = 0.0
