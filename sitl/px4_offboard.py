"""PX4's OFFBOARD mode on a fixed-wing, as measured (AUTOPILOTS.md): which setpoints count,
when the stream is live, and how the aircraft flies each kind.

Setpoints (decoded from the messages in sitl/px4.py) are of one ``kind``:

- ``position``: a horizontal position (and the altitude, if given): flown to by bearing,
  see ``bearing_bank``; a point that stays put is circled tightly at the bank limit;
- ``velocity``: entered, then ignored: wings level, straight on;
- ``attitude``: roll and pitch held, thrust as given (THROTTLE_IGNORE = zero thrust);
- ``partial``: only z, yaw or yaw rate: PX4 counts it as a stream (DO_SET_MODE is ACKed
  ACCEPTED) but the mode stays where it was.

``OffboardStream`` keeps the arrival times. The stream is live (OFFBOARD may be entered)
when at least ``LIVE_MIN_COUNT`` (2) usable setpoints arrived in the last ``LIVE_WINDOW_S``
(1 s) and the newest is at most 0.5 s old: about 2 Hz over the last second, PX4's documented
minimum. In OFFBOARD, the stream is lost once the newest usable setpoint is older than
COM_OF_LOSS_T plus ``FAILSAFE_DELAY_S`` (0.6 s): PX4 SITL went to AUTO.RTL 1.6 s after the
last setpoint with COM_OF_LOSS_T 1 s.

The lateral response to a position (``bearing_bank``) models PX4's NPFG flying toward a
point simply: the course is turned toward the bearing of the point as a first-order loop,
course rate = wrap(bearing - course) / ``BEARING_TAU_S``, turned into a coordinated bank
within FW_R_LIM. With the model's 0.5 s roll lag at 15 m/s, a 135 degree step of the
desired course is within 5 degrees after 5.8 s with a 48 degree peak bank (PX4 SITL: 5.7 s
and 50 degrees, from a step not recorded; a 90 degree step here takes 4.8 s and 41
degrees); the steady course error is nil. Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import PointNE
from carrot_mav.core.model import AircraftState, Wind, bank_for_accel

KINDS = ("position", "velocity", "attitude", "partial")
USABLE = frozenset({"position", "velocity", "attitude"})
LIVE_WINDOW_S = 1.0
"""The stream is judged over this much of the latest time [s]."""
LIVE_MIN_COUNT = 2
"""Setpoints needed within LIVE_WINDOW_S for the stream to be live (~2 Hz)."""
LIVE_MAX_AGE_S = 0.5
"""The newest setpoint may be at most this old [s] for the stream to be live."""
FAILSAFE_DELAY_S = 0.6
"""Measured delay between COM_OF_LOSS_T running out and AUTO.RTL [s]."""
BEARING_TAU_S = 2.0
"""Time constant of the bearing loop toward a position setpoint [s] (see the module doc)."""


@dataclass(frozen=True, kw_only=True, slots=True)
class OffboardSetpoint:
    """One decoded offboard setpoint.

    kind: one of KINDS; point: the horizontal position (local north / east of home, m) of a
    ``position``; alt_m: the altitude asked for above home [m], or None; roll_rad, pitch_rad
    [rad] and thrust [0, 1] of an ``attitude``; time_s: simulated arrival time [s].
    """

    kind: str
    time_s: float
    point: PointNE | None = None
    alt_m: float | None = None
    roll_rad: float = 0.0
    pitch_rad: float = 0.0
    thrust: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        if self.kind == "position" and self.point is None:
            raise ValueError("a position setpoint needs its point")


class OffboardStream:
    """Arrival times of the setpoint stream and its latest usable setpoint."""

    def __init__(self) -> None:
        self._usable_s: deque[float] = deque(maxlen=64)
        self._partial_s: deque[float] = deque(maxlen=64)
        self.latest: OffboardSetpoint | None = None
        self.received = 0
        self.first_usable_s: float | None = None

    def feed(self, setpoint: OffboardSetpoint) -> None:
        """One setpoint arrived."""
        self.received += 1
        if setpoint.kind in USABLE:
            if self.first_usable_s is None:
                self.first_usable_s = setpoint.time_s
            self._usable_s.append(setpoint.time_s)
            self.latest = setpoint
        else:
            self._partial_s.append(setpoint.time_s)

    @staticmethod
    def _live(times: deque[float], now_s: float) -> bool:
        if not times or now_s - times[-1] > LIVE_MAX_AGE_S:
            return False
        return sum(1 for t in times if now_s - t <= LIVE_WINDOW_S) >= LIVE_MIN_COUNT

    def recent_count(self, now_s: float) -> int:
        """Usable setpoints that arrived in the last LIVE_WINDOW_S."""
        return sum(1 for t in self._usable_s if now_s - t <= LIVE_WINDOW_S)

    def live(self, now_s: float) -> bool:
        """A usable stream is arriving at about 2 Hz or more: OFFBOARD may be entered."""
        return self._live(self._usable_s, now_s)

    def partial_live(self, now_s: float) -> bool:
        """Only z / yaw / yaw-rate setpoints are arriving (PX4 ACKs OFFBOARD, the mode stays)."""
        return self._live(self._partial_s, now_s)

    def lost(self, now_s: float, loss_timeout_s: float) -> bool:
        """In OFFBOARD: the newest usable setpoint is older than COM_OF_LOSS_T + FAILSAFE_DELAY_S."""
        if not self._usable_s:
            return True
        return now_s - self._usable_s[-1] > loss_timeout_s + FAILSAFE_DELAY_S


def bearing_bank(state: AircraftState, wind: Wind, target: PointNE, bank_limit_rad: float,
                 turn_efficiency: float = 1.0) -> tuple[float, float, float]:
    """(bank [rad], bearing to ``target`` [rad], distance [m]) of the bearing loop.

    Course rate wrap(bearing - course) / BEARING_TAU_S, as the coordinated bank that gives
    it (corrected for the airframe's turn efficiency, as the autopilot knows it) within
    ``bank_limit_rad``. On the target itself: wings level.
    """
    d_n, d_e = target.north_m - state.north_m, target.east_m - state.east_m
    dist = math.hypot(d_n, d_e)
    course = state.course_rad(wind)
    if dist < 1e-6:
        return 0.0, course, 0.0
    bearing = math.atan2(d_e, d_n)
    rate = wrap_pi(bearing - course) / BEARING_TAU_S
    accel = state.ground_speed_m_s(wind) * rate
    return bank_for_accel(accel / turn_efficiency, bank_limit_rad), bearing, dist
