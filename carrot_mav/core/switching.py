"""When a leg ends: the sequencer's hooks for the rules that end legs, and the carrot laws'
own line rule.

``LineSwitching`` (when a line leg is finished) and ``LoiterExit`` (when a loiter whose exit
condition is met may be left) are what ``Sequencer(..., switching=, loiter_exit=)`` takes;
ArduPlane's rules are carrot_mav.core.l1_pilot's. ``CarrotSwitching`` is the default: a line
ends inside its acceptance radius or past the perpendicular at its end, moved earlier by turn
anticipation, ``r tan(dchi/2)`` (at most half the shorter of the two lines at the corner;
through the wind when ``anticipation_wind``), and within a turn radius of the orbit it leads
into (``orbit_entry_anticipation``). With the adaptive carrot law's ``AirframePlan``
(carrot_mav.core.airframe_plan) the turn radius and lead come from the learnt roll lag and
turn efficiency, a line's end is anticipated only once the line is captured (near it and
flying along it, not crossing it at an angle), except at a corner too sharp to fillet within the
cap, which is turned as soon as the aircraft is in the line's finish zone, and, once captured, from
the cap or at the corner itself, whichever turn is predicted to stray less from the two lines
(carrot_mav.core.turn_predict), with the cap raised before a line shorter than the turn's
diameter (carrot_mav.core.corner_turns.short_line_cap_m), a turn into a slower leg planned at the
mean of the two airspeeds (``slowing_m_s``); and (``fly_back``)
a line that would end with its waypoint not reached (carrot_mav.core.completion's verdict)
while a turn can still reach it is held instead: ``returning`` names it and the sequencer
flies the aircraft back to its end. An orbit's entry is anticipated only while the aircraft
closes on its centre, and not at all into a loiter to an altitude round a point (an orbit widened
from below a quarter of R, ``AirframePlan.tiny``).

This module owns the line rule and its state (the last line captured); the turns it plans are
carrot_mav.core.corner_turns, which leg is active is carrot_mav.core.sequencer. Pure: no clock,
no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

from carrot_mav.core.airframe_plan import AirframePlan
from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.completion import finish_half_width_m, finish_verdict, orbit_reach_m
from carrot_mav.core.corner_turns import (
    corner_strays_less,
    short_line_cap_m,
    slowing_m_s,
    turn_anticipation_m,
    turn_reaches,
)
from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg import Leg
from carrot_mav.core.leg_geometry import anticipation_cap_m, orbit_follows, turn_radius_m
from carrot_mav.core.sequencer_settings import SequencerSettings

FLY_BACK_BUDGET_R = 12.0
FLY_BACK_BUDGET_M = 300.0
"""``fly_back`` gives up (the waypoint missed) after flying this many turn radii plus this many
metres plus three times the distance to the waypoint when the way back began."""


FLY_BACK_TURN_MARGIN = 1.2
"""``fly_back``: a waypoint is flown back to only when it lies outside this x the planned turn
circle toward it [-]."""
CAPTURE_COURSE_RAD = math.radians(60.0)
"""With an ``AirframePlan`` a line counts as captured only while the course (the direction of the
last move) is within this of the line's [rad]: crossing it at an angle is not capturing it."""
TRACK_JUMP_M = 100.0
"""A move longer than this [m] between two calls is a jump: the course is unknown until the next."""
ORBIT_ENTRY_CLOSING_RAD = math.radians(60.0)
"""With an ``AirframePlan``, orbit-entry anticipation ends a line only while the course points
within this of the orbit's centre [rad]: a line home that begins with a reversal (the RTL after
a last waypoint flown away from home) is flown, not skipped."""


class LineSwitching(Protocol):
    """The rule that says when a line leg is finished: the sequencer's hook for laws that
    switch waypoints their own way (``Sequencer(..., switching=...)``)."""

    def line_done(self, leg: Leg, position: PointNE, ground_speed_m_s: float | None,
                  following: Callable[[], Leg | None], wind_m_s: tuple[float, float] | None) -> bool:
        """True once the aircraft at ``position`` [m] has finished line ``leg``.

        ground_speed_m_s: present ground speed [m/s] or None (unknown); following(): the
        leg after this one, built on first call (None after an endless leg); wind_m_s:
        the wind estimate (north, east) [m/s] or None.
        """
        ...


class LoiterExit(Protocol):
    """When a loiter whose exit condition has been met may be left: the sequencer's hook for
    laws that leave loiters their own way (``Sequencer(..., loiter_exit=...)``)."""

    def loiter_done(self, leg: Leg, position: PointNE, course_rad: float | None, turned_since_met_rad: float,
                    following: Leg | None) -> bool:
        """True once the aircraft at ``position`` [m] on course ``course_rad`` [rad] (None =
        unknown) may leave orbit ``leg``; ``turned_since_met_rad``: angle flown round the
        centre since the exit condition was met [rad]; ``following``: the next leg or None."""
        ...


class CarrotSwitching:
    """The carrot laws' line rule: inside the acceptance radius, or past the perpendicular
    at the end, moved earlier by turn anticipation (``turn_anticipation``,
    ``anticipation_*``) and ended within a turn radius of the orbit the line leads into
    (``orbit_entry_anticipation``) when ``settings`` ask for it. With an ``AirframePlan``
    (the adaptive law) the turns are planned from the airframe's estimates, and a line's end
    is anticipated only after the line was captured (no chaining from corner to corner)."""

    def __init__(self, settings: SequencerSettings, plan: AirframePlan | None = None) -> None:
        self.settings = settings
        self.plan = plan
        self._captured: int | None = None  # index of the last line captured
        self.returning: int | None = None
        """Index of the line whose unreached end the aircraft is flying back to, or None."""
        self._budget_m = 0.0  # what may still be flown on the way back before giving up [m]
        self._last: PointNE | None = None
        self._seen: PointNE | None = None  # the position of the last call
        self._course: float | None = None  # the direction of the last move [rad], None = not yet known

    def _track(self, position: PointNE) -> None:
        """The course from the last call's position; unknown after a jump (the first call, or a
        line after an orbit, when this was not called for a while)."""
        seen = self._seen
        moved = 0.0 if seen is None else math.hypot(position.north_m - seen.north_m, position.east_m - seen.east_m)
        if seen is None or moved > TRACK_JUMP_M:
            self._course = None
        elif moved > 1e-3:
            self._course = math.atan2(position.east_m - seen.east_m, position.north_m - seen.north_m)
        self._seen = position

    def line_done(self, leg: Leg, position: PointNE, ground_speed_m_s: float | None,
                  following: Callable[[], Leg | None], wind_m_s: tuple[float, float] | None) -> bool:
        """See ``LineSwitching.line_done``."""
        self._track(position)
        if self.returning is not None and self.returning == leg.index:
            return self._back(leg, position)
        done = self._line_rule(leg, position, ground_speed_m_s, following, wind_m_s)
        if done and self._flies_back(leg, following(), position, ground_speed_m_s):
            speed = self._speed_m_s(leg, ground_speed_m_s)
            assert self.plan is not None and leg.line is not None
            end = leg.line.end
            away = math.hypot(end.north_m - position.north_m, end.east_m - position.east_m)
            self.returning, self._last = leg.index, position
            self._budget_m = FLY_BACK_BUDGET_R * self.plan.turn_radius_m(speed) + 3.0 * away + FLY_BACK_BUDGET_M
            return False
        return done

    def _flies_back(self, leg: Leg, following: Leg | None, position: PointNE, ground_speed_m_s: float | None) -> bool:
        """``fly_back`` and this line, ending here, would leave its waypoint not reached."""
        if self.plan is None or not self.plan.settings.fly_back or not leg.reaches_item or leg.line is None:
            return False
        line = leg.line
        if line.length_m < 1e-6:
            return False
        centre = following.orbit.centre if following is not None and following.orbit is not None else line.end
        theta = line.bearing_rad
        speed = self._speed_m_s(leg, ground_speed_m_s)
        reach = orbit_reach_m(leg, following, speed, self.settings.bank_limit_rad, self.plan.turn_radius_m)
        ok = finish_verdict(line.end.north_m - position.north_m, line.end.east_m - position.east_m,
                            math.cos(theta), math.sin(theta), anticipation_cap_m(leg, following),
                            leg.acceptance_radius_m, centre.north_m - position.north_m,
                            centre.east_m - position.east_m, reach)
        radius = FLY_BACK_TURN_MARGIN * self.plan.turn_radius_m(speed) + self.plan.lead_m(speed)
        return not bool(ok) and turn_reaches(line.end, position, self._course, radius)

    def _back(self, leg: Leg, position: PointNE) -> bool:
        """Flying back to the end of ``leg``: done within D of it (reached), or when the budget
        is spent (the waypoint is then missed, as without ``fly_back``)."""
        assert leg.line is not None and self._last is not None
        end = leg.line.end
        self._budget_m -= math.hypot(position.north_m - self._last.north_m, position.east_m - self._last.east_m)
        self._last = position
        near = math.hypot(end.north_m - position.north_m, end.east_m - position.east_m)
        if near <= finish_half_width_m(leg.acceptance_radius_m) or self._budget_m <= 0.0:
            self.returning = None
            return True
        return False

    def _line_rule(self, leg: Leg, position: PointNE, ground_speed_m_s: float | None,
                   following: Callable[[], Leg | None], wind_m_s: tuple[float, float] | None) -> bool:
        """The line rule itself (see the class doc), before ``fly_back``."""
        line = leg.line
        assert line is not None
        to_n, to_e = line.end.north_m - position.north_m, line.end.east_m - position.east_m
        if math.hypot(to_n, to_e) <= leg.acceptance_radius_m:
            return True
        length = line.length_m
        if length < 1e-6:
            return True
        if self.settings.orbit_entry_anticipation and self._near_orbit_entry(leg, following(), position,
                                                                             ground_speed_m_s):
            return True
        theta = line.bearing_rad
        remaining = to_n * math.cos(theta) + to_e * math.sin(theta)
        across = to_n * math.sin(theta) - to_e * math.cos(theta)
        if self.plan is not None and self._captured != leg.index:
            aligned = self._course is not None and abs(wrap_pi(self._course - theta)) <= CAPTURE_COURSE_RAD
            if abs(across) > self.plan.capture_m(self._speed_m_s(leg, ground_speed_m_s)) or not aligned:
                # not captured yet (or only crossed): no anticipation, but a corner too sharp to fillet
                # within the legs is turned as soon as the aircraft is in its finish zone
                return remaining <= 0.0 or self._late_for_sharp(leg, following, ground_speed_m_s, wind_m_s,
                                                                remaining, across)
            self._captured = leg.index
        if self.plan is not None and remaining > 0.0:
            # an anticipated end only inside the finish zone (within D of the line): ended farther
            # out, the completion rule counts the waypoint as skipped; until then the line is flown
            if abs(across) > finish_half_width_m(leg.acceptance_radius_m):
                return False
        return remaining <= self._anticipation_m(leg, following, ground_speed_m_s, wind_m_s)

    def _late_for_sharp(self, leg: Leg, following: Callable[[], Leg | None], ground_speed_m_s: float | None,
                        wind_m_s: tuple[float, float] | None, remaining: float, across: float) -> bool:
        """An uncaptured line may still end here when the corner at its end cannot be filleted
        within the cap (the turn it wants begins before the cap) and the aircraft is in the
        finish zone (within the cap before the end and D of the line): any later, the turn only
        swings wider. Judged at the present speed, not slowed for a slower next leg (slowed, a
        180-degree corner after a slow-down was turned at the line's end: grid cell 629, 0.98 -> 1.17)."""
        if not self.settings.turn_anticipation or leg.line is None:
            return False
        after = following()
        if after is None or after.line is None or after.line.length_m < 1e-6:
            return False
        speed = self._speed_m_s(leg, ground_speed_m_s)
        cap = self._cap_m(leg, after, speed)
        if remaining > cap or abs(across) > finish_half_width_m(leg.acceptance_radius_m):
            return False
        return turn_anticipation_m(leg, after, speed, wind_m_s, self.settings, self.plan) > cap

    def _speed_m_s(self, leg: Leg, ground_speed_m_s: float | None) -> float:
        return ground_speed_m_s or leg.speed_m_s or self.settings.cruise_speed_m_s

    def _near_orbit_entry(self, leg: Leg, following: Leg | None, position: PointNE,
                          ground_speed_m_s: float | None) -> bool:
        if not orbit_follows(leg, following):
            return False
        assert following is not None and following.orbit is not None
        if self.plan is not None and following.exit == "alt" and self.plan.tiny(following):
            # a loiter to an altitude round a point (AirframePlan.tiny): the line is flown to the point and
            # the circle of R begun there, leaving as soon as its exit lines up, not joined by an S-turn
            return False
        centre = following.orbit.centre
        radius = self._turn_radius_m(self._speed_m_s(leg, ground_speed_m_s))
        dist = math.hypot(position.north_m - centre.north_m, position.east_m - centre.east_m)
        if dist > following.orbit.radius_m + radius:
            return False
        return self.plan is None or self._closing(position, centre)

    def _closing(self, position: PointNE, centre: PointNE) -> bool:
        """The course (the last move) points within ORBIT_ENTRY_CLOSING_RAD of ``centre``."""
        if self._course is None:
            return False
        bearing = math.atan2(centre.east_m - position.east_m, centre.north_m - position.north_m)
        return abs(wrap_pi(bearing - self._course)) <= ORBIT_ENTRY_CLOSING_RAD

    def _anticipation_m(self, leg: Leg, following: Callable[[], Leg | None], ground_speed_m_s: float | None,
                        wind_m_s: tuple[float, float] | None) -> float:
        if not self.settings.turn_anticipation or leg.line is None:
            return 0.0
        after = following()
        if after is None or after.line is None or after.line.length_m < 1e-6:
            return 0.0
        speed = self._speed_m_s(leg, ground_speed_m_s)
        slower = self._slower_m_s(leg, after)
        wanted = turn_anticipation_m(leg, after, speed, wind_m_s, self.settings, self.plan, slower)
        cap = self._cap_m(leg, after, speed)
        if self.plan is not None and wanted > cap and corner_strays_less(
                leg, after, self._seen, self._course, speed, leg.speed_m_s or self.settings.cruise_speed_m_s,
                wind_m_s, self.plan):
            return min(self.plan.lead_m(speed), cap)
        return min(wanted, cap)

    def _slower_m_s(self, leg: Leg, after: Leg) -> float:
        """With an AirframePlan, how much slower the turn onto ``after`` is flown (corner_turns.slowing_m_s)."""
        return 0.0 if self.plan is None else slowing_m_s(leg, after, self.settings.cruise_speed_m_s)

    def _cap_m(self, leg: Leg, after: Leg, speed_m_s: float) -> float:
        """leg_geometry.anticipation_cap_m; with an AirframePlan raised before a line too short to be
        flown as a line (corner_turns.short_line_cap_m; the turn's radius at the ground speed or the
        airspeed, whichever is higher: in a headwind the turn downwind swings out on the air circle)."""
        cap = anticipation_cap_m(leg, after)
        if self.plan is None:
            return cap
        speed = max(speed_m_s, leg.speed_m_s or self.settings.cruise_speed_m_s)
        return short_line_cap_m(leg, after, self.plan.turn_radius_m(speed), cap)

    def _turn_radius_m(self, speed_m_s: float) -> float:
        if self.plan is not None:
            return self.plan.turn_radius_m(speed_m_s)
        return turn_radius_m(speed_m_s, self.settings.bank_limit_rad)
