"""The orbit at a mission's end in a wind too strong for its downwind arc: the adaptive carrot law
turns into the wind before it is carried past the circle.

In a wind over ``WIND_RATIO`` x the airspeed (beyond carrot_mav.core.airframe_plan.wind_bias_m's 0.7)
a circle's downwind arc cannot be held: the ground speed there is V + w and the turn it needs is
wider than the bank limit gives. An aircraft near the circle with its ground course downwind is
carried on while it turns round, half an air circle (pi V / a seconds) at w: a drift of w pi V / a.
Downwind of the circle it then crawls back at V - w (the gripper mission's home loiter at 15.9 m/s
in 13.1 m/s of wind: 140 m past the centre, 20 s back), where upwind of it the wind brings it back
at once. So, near the end orbit (within r + ``NEAR_DRIFT`` x that drift of its centre), upwind of its
centre, with the course within ``DOWNWIND_RAD`` of downwind, the law turns the orbit's way at the
limit, and keeps turning until the course is more than ``UPWIND_RAD`` from downwind; the orbit law then
joins the circle on its upwind side. Once per leg. Measured on the evaluation grid: begun up to 60
degrees off downwind, or downwind of the centre, the turn swung loops the orbit law alone did not.
Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import replace

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.guidance_values import Guidance, NavState
from carrot_mav.core.shapes import Orbit

WIND_RATIO = 0.75
"""Only in a wind estimate over this x the airspeed [-] (at 0.7 the slow square, flown at 12 m/s, in 7.5 m/s
of wind turned a loop there: grid seed-2 cell 911 0.49 -> 1.21 x L1)."""
DOWNWIND_RAD = math.radians(30.0)
"""The turn begins with the ground course within this of downwind [rad]."""
UPWIND_RAD = math.radians(120.0)
"""The turn ends with the ground course more than this from downwind [rad]."""
NEAR_DRIFT = 0.5
"""The turn begins within the orbit's radius plus this x the half-turn's drift of its centre [-]."""


class UpwindTurn:
    """The turn into the wind on an end orbit (see the module doc): ``apply`` gives the law's output,
    or while the turn is under way the orbit's way at the limit."""

    def __init__(self) -> None:
        self._leg: int | None = None  # the leg the turn was begun on (at most once per leg)
        self._turning = False

    def apply(self, nav: NavState, orbit: Orbit, leg_index: int, guidance: Guidance, accel_limit_m_s2: float,
              accel_m_s2: float) -> Guidance:
        """``guidance`` on the orbit ``orbit`` of leg ``leg_index``, or the orbit's way at ``accel_limit_m_s2``
        [m/s^2] while the turn into the wind is due; ``accel_m_s2`` [m/s^2] the turn the airframe gives."""
        if self._leg != leg_index:
            self._turning = False
            if not _due(nav, orbit, accel_m_s2):
                return guidance
            self._leg, self._turning = leg_index, True
        if not self._turning:
            return guidance
        assert nav.wind_m_s is not None
        if abs(wrap_pi(nav.course_rad - math.atan2(nav.wind_m_s[1], nav.wind_m_s[0]))) > UPWIND_RAD:
            self._turning = False
            return guidance
        u = orbit.direction * accel_limit_m_s2
        rate = (guidance.yaw_rate_rad_s * u / guidance.lateral_accel_m_s2 if guidance.lateral_accel_m_s2 != 0.0
                else u / max(nav.ground_speed_m_s, 1.0))
        return replace(guidance, lateral_accel_m_s2=u, yaw_rate_rad_s=rate)


def _due(nav: NavState, orbit: Orbit, accel_m_s2: float) -> bool:
    """The wind is strong, the course downwind and the aircraft near the circle (see the module doc)."""
    if nav.wind_m_s is None or accel_m_s2 <= 0.0:
        return False
    wind = math.hypot(*nav.wind_m_s)
    airspeed = max(nav.airspeed_m_s, 1.0)
    if wind <= WIND_RATIO * airspeed:
        return False
    if abs(wrap_pi(nav.course_rad - math.atan2(nav.wind_m_s[1], nav.wind_m_s[0]))) > DOWNWIND_RAD:
        return False
    d_n, d_e = nav.position.north_m - orbit.centre.north_m, nav.position.east_m - orbit.centre.east_m
    if d_n * nav.wind_m_s[0] + d_e * nav.wind_m_s[1] >= 0.0:
        return False  # level with the centre or downwind of it: the orbit law turns on its own
    return math.hypot(d_n, d_e) <= orbit.radius_m + NEAR_DRIFT * wind * math.pi * airspeed / accel_m_s2
