"""Honest completion: which legs were really flown and which waypoints really reached,
judged on the flown track, the same for every law (simulate, compare, sweep, fly).

The rule:

- A line leg's waypoint W is **reached** when the flown track comes within
  ``D = max(acceptance radius, REACH_MIN_M)`` of W at any time from the leg's start until
  the leg after it ends (until this one ends when the next is the endless last leg), or
  when the leg ends with the aircraft in its **finish zone**: within D of the leg's line,
  and along it from the anticipation cap before W to D past W (so "crossed the end line
  within D of the leg", or a turn begun where anticipation may begin it). A line that
  leads into an orbit (a loiter's entry line, the line into the orbit round its end) is
  also reached when it ends within the orbit's radius plus ``max(D, turn radius)`` of the
  centre: one turn from the circle.
- Turn anticipation may take at most half the shorter of the two lines that meet at a
  corner (``leg_geometry.anticipation_cap_m``): the finish zone lies in the second half
  of the leg, past the previous corner's turn, so anticipation never begins before the
  previous waypoint is behind and never skips a leg.
- An orbit leg is done when its exit (turns, time, altitude: counted on the track) is met;
  the endless last leg once entered. A line leg that is not reached is **missed**.
- ``legs_completed`` counts the legs done; ``complete`` = the last leg entered and nothing
  missed. The sequencer moves on past a missed waypoint (as an autopilot does) and says so.

``finish_verdict`` is written with arithmetic and ``&`` / ``|`` only, so the vectorised
sweep (numpy arrays of lanes) applies the very same expression. Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg_geometry import anticipation_cap_m, orbit_follows, turn_radius_m
from carrot_mav.core.legs import Leg

REACH_MIN_M = 50.0
"""A waypoint is reached within ``D = max(acceptance radius, REACH_MIN_M)`` of it, and its
finish zone is D either side of the leg's line and reaches D past the waypoint [m]."""


def finish_half_width_m(acceptance_radius_m: Any) -> Any:
    """D = max(acceptance radius, ``REACH_MIN_M``) [m] (a float or an array of them)."""
    wider = acceptance_radius_m >= REACH_MIN_M
    return acceptance_radius_m * wider + REACH_MIN_M * (acceptance_radius_m < REACH_MIN_M)


def finish_verdict(to_n: Any, to_e: Any, cos_t: Any, sin_t: Any, cap_m: Any, acceptance_m: Any,
                   orbit_n: Any, orbit_e: Any, orbit_reach_m: Any) -> Any:
    """True where a line leg that ends here is reached (see the module doc).

    to_n, to_e: from the aircraft to the leg's end W [m]; cos_t, sin_t: of the leg's
    bearing; cap_m: the anticipation cap before W [m]; acceptance_m: the acceptance
    radius [m]; orbit_n, orbit_e: from the aircraft to the centre of the orbit the line
    leads into [m], with orbit_reach_m its radius plus max(D, turn radius) [m], <= 0 when
    there is none. Floats or numpy arrays alike.
    """
    half = finish_half_width_m(acceptance_m)
    remaining = to_n * cos_t + to_e * sin_t  # along the leg to W; negative past it
    across = to_n * sin_t - to_e * cos_t
    in_zone = (remaining <= cap_m) & (remaining >= -half) & (abs(across) <= half)
    inside = to_n * to_n + to_e * to_e <= half * half
    circle = (orbit_reach_m > 0.0) & (orbit_n * orbit_n + orbit_e * orbit_e <= orbit_reach_m * orbit_reach_m)
    return in_zone | inside | circle


def orbit_reach_m(leg: Leg, following: Leg | None, speed_m_s: float, bank_limit_rad: float,
                  turn_radius: Callable[[float], float] | None = None) -> float:
    """For a line into an orbit: that orbit's radius + max(D, turn radius at this speed) [m]; else 0.
    ``turn_radius``: speed [m/s] -> turn radius [m] when the law plans with another than the
    bank limit's (the adaptive law's learnt one)."""
    if not orbit_follows(leg, following):
        return 0.0
    assert following is not None and following.orbit is not None
    rho = turn_radius_m(speed_m_s, bank_limit_rad) if turn_radius is None else turn_radius(speed_m_s)
    return following.orbit.radius_m + max(finish_half_width_m(leg.acceptance_radius_m), rho)


class Completion:
    """The verdict on every finished leg, as the sequencer reports its ends (see the module doc);
    ``turn_radius``: as for ``orbit_reach_m``.

    reached / missed: the item seqs of waypoints reached / missed, in flying order (a
    repeat of the last one is not listed twice); legs_done, legs_missed: counts. At most one
    finished line is pending at a time (not reached at its end, its window still open).
    """

    def __init__(self, bank_limit_rad: float, turn_radius: Callable[[float], float] | None = None) -> None:
        self.bank_limit_rad = bank_limit_rad
        self.turn_radius = turn_radius
        self.reached: list[int] = []
        self.missed: list[int] = []
        self.legs_done = 0
        self.legs_missed = 0
        self._pending: Leg | None = None

    @property
    def pending(self) -> Leg | None:
        """The finished line whose waypoint the track may still pass, or None."""
        return self._pending

    def observe(self, position: PointNE) -> None:
        """A new position [m]: the pending waypoint is reached if it is within D of it."""
        leg = self._pending
        if leg is None:
            return
        end = leg.end_point
        d_n, d_e = end.north_m - position.north_m, end.east_m - position.east_m
        if d_n * d_n + d_e * d_e <= finish_half_width_m(leg.acceptance_radius_m) ** 2:
            self._pending = None
            self._credit(leg)

    def leg_ended(self, leg: Leg, following: Leg | None, position: PointNE, speed_m_s: float) -> None:
        """``leg`` ended at ``position`` [m] (``following``: the leg after it; ``speed_m_s``:
        the ground speed for the turn radius [m/s]). Closes the window of the pending line."""
        if self._pending is not None:
            self._miss(self._pending)
            self._pending = None
        if leg.line is None:
            self._credit(leg)
            return
        line = leg.line
        centre = following.orbit.centre if following is not None and following.orbit is not None else line.end
        theta = line.bearing_rad
        ok = finish_verdict(line.end.north_m - position.north_m, line.end.east_m - position.east_m,
                            math.cos(theta), math.sin(theta), anticipation_cap_m(leg, following),
                            leg.acceptance_radius_m, centre.north_m - position.north_m,
                            centre.east_m - position.east_m,
                            orbit_reach_m(leg, following, speed_m_s, self.bank_limit_rad, self.turn_radius))
        if ok:
            self._credit(leg)
        elif following is not None and following.endless:
            self._miss(leg)
        else:
            self._pending = leg

    def entered_endless(self) -> None:
        """The endless last leg was entered: it counts as done."""
        self.legs_done += 1

    def _credit(self, leg: Leg) -> None:
        self.legs_done += 1
        if leg.reaches_item and (not self.reached or self.reached[-1] != leg.item_seq):
            self.reached.append(leg.item_seq)

    def _miss(self, leg: Leg) -> None:
        self.legs_missed += 1
        if leg.reaches_item and (not self.missed or self.missed[-1] != leg.item_seq):
            self.missed.append(leg.item_seq)
