"""The ``course`` output profile's sending: PX4 fixed-wing OFFBOARD steered by a position setpoint.

Each step a SET_POSITION_TARGET_GLOBAL_INT with a position only (mask 0xDF8; altitude in
frame 6, above home = the leg's altitude) at the point carrot_mav.core.course_setpoint puts
far ahead, so that PX4's own bearing tracking turns at the law's course rate while PX4 keeps
its own altitude and airspeed control. The global frame, not LOCAL_NED: PX4's local origin
(its EKF origin) need not be its home, and lat / lon need no agreement on it. The mission's
speed changes are not sent: PX4 flies OFFBOARD at its trim airspeed (FW_AIRSPD_TRIM).

PX4 enters OFFBOARD only while setpoints stream and goes to AUTO.RTL once they stop for
COM_OF_LOSS_T + ~0.6 s: ``hold`` streams a point straight ahead before the law runs (before
OFFBOARD is asked for), and ``keep_alive`` sends the last point again when nothing went out
for ``KEEP_ALIVE_S``, so that the stream never drops under 10 Hz while the companion is in
control and its telemetry fresh (it is never sent from stale telemetry: then PX4's own
failsafe takes over, as it should).
"""

from __future__ import annotations

import math

from carrot_mav.core.course_setpoint import CourseSetpoint, CourseSetpointParams
from carrot_mav.core.follower import Sample
from carrot_mav.core.geo import GeoPoint, PointNE, ne_to_geodetic

KEEP_ALIVE_S = 0.1
"""The last point is sent again when nothing was sent for this long (wall) [s]: 10 Hz."""


class CourseSender:
    """The course profile's point, sent through a link (``send_position``, ``now``)."""

    def __init__(self, link, origin: GeoPoint, params: CourseSetpointParams) -> None:
        self.link = link
        self.origin = origin
        self.setpoint = CourseSetpoint(params)
        self.sent = 0
        self._last: tuple[float, float, float] | None = None  # (lat, lon, alt) last sent
        self._last_wall_s = -math.inf

    def send(self, sample: Sample, rate_rad_s: float, alt_m: float) -> None:
        """The point that turns the autopilot at ``rate_rad_s`` (+ right), at ``alt_m`` above home."""
        self.setpoint.observe(sample.time_s, sample.course_rad)
        target = self.setpoint.point_for(sample.position, sample.course_rad, sample.ground_speed_m_s, rate_rad_s)
        self._send(target.point, alt_m)

    def hold(self, sample: Sample) -> None:
        """Before the law runs: a point far ahead on the present course at the present altitude
        (PX4 wants the stream before OFFBOARD; it flies straight on)."""
        ahead = self.setpoint.distance_m(sample.ground_speed_m_s)
        self._send(PointNE(north_m=sample.position.north_m + ahead * math.cos(sample.course_rad),
                           east_m=sample.position.east_m + ahead * math.sin(sample.course_rad)), sample.alt_m)

    def keep_alive(self) -> bool:
        """Send the last point again if nothing went out for KEEP_ALIVE_S; True when it was sent."""
        if self._last is None or self.link.now() - self._last_wall_s < KEEP_ALIVE_S:
            return False
        self.link.send_position(*self._last)
        self._last_wall_s = self.link.now()
        self.sent += 1
        return True

    def _send(self, point: PointNE, alt_m: float) -> None:
        lat, lon = ne_to_geodetic(point.north_m, point.east_m, self.origin)
        self._last = (float(lat), float(lon), alt_m)
        self.link.send_position(*self._last)
        self._last_wall_s = self.link.now()
        self.sent += 1
