"""Wind at or above the airspeed: how the carrot law keeps the aircraft from flying away,
and the record of the wind a flight estimated.

The carrot law steers the course over ground. Once the wind nears the airspeed, the
course stops being something a heading can set freely: some courses cannot be made good
at all, and near them a small heading change swings the course through large angles; the
chase then turns circles that drift with the full wind (one flight ended 11 km away).
``WindHold`` wraps the law's output. While the estimated wind is at least
``ENTER_RATIO`` of the airspeed, until it falls below ``EXIT_RATIO`` (both filtered over
``WIND_FILTER_S``: a noisy airspeed sample must not tip the ratio when the filtered wind is
compared with it), it flies headings instead of course rates:

- while some heading closes on the leg's target (a line's end; on an orbit the law's
  carrot point) at ``MIN_PROGRESS_M_S`` or more (w . t + V_air, nose on the target), the
  heading that makes good the reachable course nearest the law's desired course (the wind
  triangle, the faster solution; beyond the airspeed only courses within asin(V_air / |w|)
  of downwind are reachable), or, if that course does not close on the target, the
  reachable course nearest the target's bearing;
- otherwise it **holds**: the nose into the wind, drifting downwind at |w| - V_air, the
  least any heading allows, until the target can be closed at ``RESUME_PROGRESS_M_S``.

The heading is flown with the law's k1: rate = k1 wrap(heading wanted - heading), within
the bank limit. Held, the aircraft stays within ``hold_drift_bound_m`` of where the hold
began: the drift the wind forces, (|w| - V_air) t, plus the turn round into the wind.

``WindRecord`` keeps running sums (memory does not grow with the flight): the mean wind
estimate, its largest speed, the time with the wind at or above the airspeed.
Pure: times come in as arguments, no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2, PointNE
from carrot_mav.core.guidance import Guidance, NavState
from carrot_mav.core.wind_estimate import LowPassWind, crab_angle

ENTER_RATIO = 1.0
"""Headings instead of course rates once the wind is this fraction of the airspeed [-]."""
EXIT_RATIO = 0.9
"""... and back to the law's own output below this fraction [-]."""
MIN_PROGRESS_M_S = 1.0
"""Hold (nose into the wind) when no heading closes on the target this fast [m/s] ..."""
RESUME_PROGRESS_M_S = 3.0
"""... and go on again once one closes this fast [m/s]."""
WIND_FILTER_S = 2.0
"""Time constant of the hold's own low-pass filter of the wind estimate [s]
(carrot_mav.core.wind_estimate.LowPassWind)."""
_MAX_GAP_S = 5.0  # a longer gap between steps restarts the filter


def make_good_heading(course_rad: float, wind_n_m_s: float, wind_e_m_s: float,
                      airspeed_m_s: float) -> tuple[float, float] | None:
    """The heading [rad] that makes good ``course_rad`` in this wind at this airspeed, and
    the ground speed along it [m/s] (the faster of the two solutions); None when the
    crosswind to the course exceeds the airspeed (by more than rounding)."""
    along = wind_n_m_s * math.cos(course_rad) + wind_e_m_s * math.sin(course_rad)
    across = -wind_n_m_s * math.sin(course_rad) + wind_e_m_s * math.cos(course_rad)  # + = toward the right
    crab = crab_angle(across, airspeed_m_s)
    if crab is None:
        return None
    return wrap_pi(course_rad - crab), along + airspeed_m_s * math.cos(crab)


def nearest_reachable_course(course_rad: float, wind_n_m_s: float, wind_e_m_s: float,
                             airspeed_m_s: float) -> float:
    """``course_rad`` if some heading makes it good, else the reachable course nearest it
    (the edge of the cone of courses within asin(V_air / |w|) of downwind) [rad]."""
    wind = math.hypot(wind_n_m_s, wind_e_m_s)
    if wind <= airspeed_m_s:
        return course_rad
    downwind = math.atan2(wind_e_m_s, wind_n_m_s)
    half = math.asin(airspeed_m_s / wind)
    off = wrap_pi(course_rad - downwind)
    return course_rad if abs(off) <= half else wrap_pi(downwind + math.copysign(half, off))


def hold_drift_bound_m(wind_speed_m_s: float, airspeed_m_s: float, bank_limit_rad: float,
                       seconds: float) -> float:
    """How far from where a hold began the aircraft can be after ``seconds`` [m]: the drift
    the wind forces, (|w| - V_air) t, plus what a half turn round into the wind at the bank
    limit takes: the wind over the turn's time, pi V_air / (g tan(bank)), and its diameter."""
    accel = GRAVITY_M_S2 * math.tan(bank_limit_rad)
    turn_s = math.pi * airspeed_m_s / accel
    return (max(wind_speed_m_s - airspeed_m_s, 0.0) * seconds + wind_speed_m_s * turn_s
            + 2.0 * airspeed_m_s * airspeed_m_s / accel)


class WindHold:
    """The strong-wind wrapper of the carrot law's output (see the module doc).

    k1: heading gain [1/s]; accel_limit_m_s2: g tan(bank limit) [m/s^2].
    ``active``: flying headings now; ``holding``: nose into the wind now; ``hold_s``,
    ``active_s``: time spent so [s]; ``hold_began_s``: when the present (or last) hold began.
    """

    def __init__(self, *, k1: float, accel_limit_m_s2: float) -> None:
        self.k1 = k1
        self.accel_limit_m_s2 = accel_limit_m_s2
        self.active = False
        self.holding = False
        self.active_s = 0.0
        self.hold_s = 0.0
        self.hold_began_s: float | None = None
        self._filter = LowPassWind(WIND_FILTER_S)
        self._airspeed_m_s: float | None = None  # the airspeed, low-passed as the wind is
        self._last_s: float | None = None

    def apply(self, nav: NavState, guidance: Guidance, time_s: float, target: PointNE | None = None) -> Guidance:
        """The law's ``guidance`` for ``nav`` at ``time_s`` [s], or the strong-wind heading
        command; ``target``: the point the leg leads to (None: the law's carrot point)."""
        gap = None if self._last_s is None else time_s - self._last_s
        dt = 0.0 if gap is None else min(max(gap, 0.0), _MAX_GAP_S)
        self._last_s = time_s
        if self.active:
            self.active_s += dt
            self.hold_s += dt if self.holding else 0.0
        wind = self._filter.update(time_s, nav.wind_m_s)
        airspeed = nav.airspeed_m_s
        if (self._airspeed_m_s is None or gap is None or not 0.0 <= gap <= _MAX_GAP_S
                or not math.isfinite(self._airspeed_m_s)):
            self._airspeed_m_s = airspeed
        else:
            self._airspeed_m_s += dt / (WIND_FILTER_S + dt) * (airspeed - self._airspeed_m_s)
        filtered = self._airspeed_m_s
        ratio = 0.0 if wind is None else (math.hypot(*wind) / filtered if filtered > 0.0 else math.inf)
        self.active = wind is not None and ratio >= (EXIT_RATIO if self.active else ENTER_RATIO)
        if wind is None or not self.active:
            self.holding = False
            return guidance
        wanted = self._heading(nav, guidance, wind, target if target is not None else guidance.vtp, time_s)
        limit = self.accel_limit_m_s2 / max(airspeed, 1.0)
        rate = min(max(self.k1 * wrap_pi(wanted - nav.heading_rad), -limit), limit)
        return replace(guidance, yaw_rate_rad_s=rate, lateral_accel_m_s2=rate * max(airspeed, 1.0))

    def _heading(self, nav: NavState, guidance: Guidance, wind: tuple[float, float], target: PointNE,
                 time_s: float) -> float:
        """The heading to fly [rad], and whether that is a hold (kept in ``holding``)."""
        airspeed, p = nav.airspeed_m_s, nav.position
        to_n, to_e = target.north_m - p.north_m, target.east_m - p.east_m
        bearing = math.atan2(to_e, to_n) if math.hypot(to_n, to_e) > 1e-6 else guidance.desired_course_rad
        closing = wind[0] * math.cos(bearing) + wind[1] * math.sin(bearing) + airspeed  # nose on the target
        holding = closing < (RESUME_PROGRESS_M_S if self.holding else MIN_PROGRESS_M_S)
        if holding and not self.holding:
            self.hold_began_s = time_s
        self.holding = holding
        if holding:
            return math.atan2(-wind[1], -wind[0])
        for wanted in (guidance.desired_course_rad, bearing):
            course = nearest_reachable_course(wanted, wind[0], wind[1], airspeed)
            solution = make_good_heading(course, wind[0], wind[1], airspeed)
            if solution is not None and solution[1] * math.cos(course - bearing) > 0.0:
                return solution[0]
        return bearing


@dataclass(slots=True)
class WindRecord:
    """What a flight learnt about the wind, in running sums (constant memory).

    Fed every step with the wind estimate (north, east) [m/s] or None and the airspeed
    [m/s] or None; ``summary()`` gives the summary keys.
    """

    samples: int = 0
    sum_north_m_s: float = 0.0
    sum_east_m_s: float = 0.0
    max_speed_m_s: float = 0.0
    exceeds_s: float = 0.0
    exceeded: bool = False
    _last_s: float | None = None

    def observe(self, time_s: float, wind_m_s: tuple[float, float] | None, airspeed_m_s: float | None) -> None:
        """One step at ``time_s`` [s] (the time since the last step with an estimate counts)."""
        if wind_m_s is None or airspeed_m_s is None:
            self._last_s = None
            return
        gap = None if self._last_s is None else time_s - self._last_s
        dt = 0.0 if gap is None else min(max(gap, 0.0), _MAX_GAP_S)
        self._last_s = time_s
        speed = math.hypot(*wind_m_s)
        self.samples += 1
        self.sum_north_m_s += wind_m_s[0]
        self.sum_east_m_s += wind_m_s[1]
        self.max_speed_m_s = max(self.max_speed_m_s, speed)
        if speed >= airspeed_m_s:
            self.exceeded = True
            self.exceeds_s += dt

    def summary(self, hold: WindHold | None = None) -> dict[str, Any]:
        """``wind_exceeds_airspeed``, ``wind_exceeds_airspeed_s``, ``wind_hold_s`` (the carrot
        law's hold, 0 for the other laws) and ``wind_estimate`` (the mean estimate, None if
        there was none: no airspeed)."""
        estimate = None
        if self.samples:
            north, east = self.sum_north_m_s / self.samples, self.sum_east_m_s / self.samples
            estimate = {"north_m_s": round(north, 3), "east_m_s": round(east, 3),
                        "speed_m_s": round(math.hypot(north, east), 3),
                        "max_speed_m_s": round(self.max_speed_m_s, 3)}
        return {"wind_exceeds_airspeed": self.exceeded, "wind_exceeds_airspeed_s": round(self.exceeds_s, 3),
                "wind_hold_s": round(hold.hold_s, 3) if hold is not None else 0.0, "wind_estimate": estimate}
