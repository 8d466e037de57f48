"""The turns the carrot line rule (carrot_mav.core.switching) plans at the end of a line.

``turn_anticipation_m``: how far before a corner the turn onto the next line begins, the
fillet ``lead + V^2 / a tan(dchi/2)`` (the turn capped at ``anticipation_max_turn_rad``; through
the wind with ``anticipation_wind``, carrot_mav.core.leg_geometry), with the adaptive law's
``AirframePlan`` giving the acceleration and roll lead. ``corner_strays_less``: for a corner too
sharp to fillet within the cap, whether the turn begun at the corner itself strays less from
the two lines than the one begun from here (carrot_mav.core.turn_predict). ``turn_reaches``:
whether a turn toward a point at a given radius can reach it (``fly_back``).
``short_line_cap_m``: with the adaptive plan, the cap raised before a line too short to be flown
as a line (the lawnmower's U-turn ends), as far as the turn still passes the waypoint.
``slowing_m_s``: with the adaptive plan, a turn into a leg with a lower airspeed setpoint is planned
at the mean of the two airspeeds (the roll-in lead at the present speed).

Conventions (DESIGN.md): local north/east metres, courses from north clockwise. Pure
functions of their arguments: no clock, no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.airframe_plan import AirframePlan
from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.completion import finish_half_width_m
from carrot_mav.core.geo import GRAVITY_M_S2, PointNE
from carrot_mav.core.guidance import REVERSAL_ERROR_RAD
from carrot_mav.core.leg import Leg
from carrot_mav.core.leg_geometry import wind_turn_anticipation_m
from carrot_mav.core.sequencer_settings import SequencerSettings
from carrot_mav.core.turn_predict import turn_excursion_m

SHORT_LINE_MAX_TURN_RAD = math.radians(120.0)
"""``short_line_cap_m`` raises the cap only at a corner turning at most this [rad] (sharper, the turn
begun early swung past the waypoint: grid cells 30, 431, hairpins and a 169-degree reversal)."""
SHORT_LINE_PASS_D = 0.8
"""``short_line_cap_m``: the turn begun at the raised cap passes within this x D of the waypoint
(D = max(acceptance radius, 50 m), the completion rule's reach) [-]."""
CORNER_WIND_RATIO = 0.5
"""The corner turn is chosen by prediction only in a wind below this x the airspeed (above it the
prediction, a constant-bank turn, misled: grid cell 770, 0.53 -> 0.88 x L1) [-]."""


SLOWING_SHARE = 0.5
"""``slowing_m_s``: the turn into a slower leg is planned this share of the way from the present
airspeed to the next leg's (the aircraft slows while it turns; 0.5, the mean of the two: the 42
DO_CHANGE_SPEED / ap1 cells 0.747 -> 0.660 x L1; 0.75 and 1.0 of the way measured worse) [-]."""


def slowing_m_s(leg: Leg, after: Leg, cruise_m_s: float) -> float:
    """How much slower [m/s] the turn from ``leg`` onto ``after`` is planned than ``leg`` is flown:
    ``SLOWING_SHARE`` of the drop to ``after``'s airspeed setpoint when it is lower (a DO_CHANGE_SPEED
    between them; planned at the old speed a 162-degree corner was turned 390 m early, grid cell
    192), else 0; ``cruise_m_s``: the airspeed of a leg without a setpoint [m/s]."""
    before = leg.speed_m_s or cruise_m_s
    nxt = after.speed_m_s or cruise_m_s
    return SLOWING_SHARE * max(before - nxt, 0.0)


def turn_anticipation_m(leg: Leg, after: Leg, speed_m_s: float, wind_m_s: tuple[float, float] | None,
                        settings: SequencerSettings, plan: AirframePlan | None, slower_m_s: float = 0.0) -> float:
    """The distance before the corner the turn from line ``leg`` onto line ``after`` should begin,
    before the cap [m]; ``speed_m_s``: the ground speed to plan with [m/s]; ``slower_m_s``: the turn
    itself is flown this much slower (``slowing_m_s``; the roll-in lead at ``speed_m_s``) [m/s]."""
    assert leg.line is not None and after.line is not None
    turn = abs(wrap_pi(after.line.bearing_rad - leg.line.bearing_rad))
    capped = min(turn, settings.anticipation_max_turn_rad)
    accel = GRAVITY_M_S2 * math.tan(settings.bank_limit_rad)
    lead = settings.anticipation_lead_s * speed_m_s
    if plan is not None:
        caution = plan.corner_caution(wind_m_s, leg.speed_m_s or settings.cruise_speed_m_s)
        accel, lead = plan.accel_m_s2, plan.corner_lead_m(speed_m_s, caution)
    turning = max(speed_m_s - slower_m_s, 1.0)
    if settings.anticipation_wind and wind_m_s is not None:
        airspeed = max((leg.speed_m_s or settings.cruise_speed_m_s) - slower_m_s, 1.0)
        x = wind_turn_anticipation_m(leg.line.bearing_rad, after.line.bearing_rad, airspeed, accel,
                                     *wind_m_s)
        if x is not None:
            return lead + (x * math.tan(capped / 2.0) / math.tan(turn / 2.0) if turn > capped else x)
    return lead + turning * turning / accel * math.tan(capped / 2.0)


def corner_strays_less(leg: Leg, after: Leg, position: PointNE | None, course_rad: float | None,
                       ground_speed_m_s: float, airspeed_m_s: float, wind_m_s: tuple[float, float] | None,
                       plan: AirframePlan) -> bool:
    """A corner too sharp to fillet within the cap: the turn begun at the corner itself (on either side
    when it is a reversal) is predicted to stray less from the two lines than the one begun at
    ``position`` on ``course_rad`` (None = unknown: False), both after the plan's roll-in
    (carrot_mav.core.turn_predict; a margin of 0.3 turn radii measured worse on the grid); never in
    a wind over ``CORNER_WIND_RATIO`` x the airspeed."""
    assert leg.line is not None and after.line is not None
    wind = wind_m_s or (0.0, 0.0)
    if course_rad is None or position is None or math.hypot(*wind) > CORNER_WIND_RATIO * airspeed_m_s:
        return False
    ground, airspeed = ground_speed_m_s, airspeed_m_s
    heading = math.atan2(ground * math.sin(course_rad) - wind[1], ground * math.cos(course_rad) - wind[0])
    path = (leg.line, after.line)
    turn = wrap_pi(after.line.bearing_rad - leg.line.bearing_rad)
    inside = 1.0 if turn >= 0.0 else -1.0
    accel = plan.accel_m_s2
    lead_s = plan.lead_m(1.0)  # the roll-in [s]: lead_per_tau x tau
    now = turn_excursion_m(position, heading, airspeed, accel, wind_m_s, inside, path, lead_s)
    sides = (inside, -inside) if abs(turn) >= REVERSAL_ERROR_RAD else (inside,)
    along = math.atan2(airspeed * math.sin(leg.line.bearing_rad) - wind[1],
                       airspeed * math.cos(leg.line.bearing_rad) - wind[0])
    there = min(turn_excursion_m(leg.line.end, along, airspeed, accel, wind_m_s, side, path, lead_s)
                for side in sides)
    return there < now


def turn_reaches(point: PointNE, position: PointNE, course_rad: float | None, radius_m: float) -> bool:
    """A turn from ``position`` on ``course_rad`` (None = unknown: False) toward ``point`` on a circle
    of ``radius_m`` [m] reaches it: the point lies outside that circle (a point inside would take a
    loop of it, longer than a waypoint is worth)."""
    if course_rad is None:
        return False
    bearing = math.atan2(point.east_m - position.east_m, point.north_m - position.north_m)
    side = 1.0 if wrap_pi(bearing - course_rad) >= 0.0 else -1.0
    c_n = position.north_m + radius_m * math.cos(course_rad + side * 0.5 * math.pi)
    c_e = position.east_m + radius_m * math.sin(course_rad + side * 0.5 * math.pi)
    return math.hypot(point.north_m - c_n, point.east_m - c_e) >= radius_m


def short_line_cap_m(leg: Leg, after: Leg, radius_m: float, cap_m: float) -> float:
    """The anticipation cap [m] before the corner from line ``leg`` onto line ``after`` with the
    adaptive plan (turn radius ``radius_m`` [m]; ``cap_m``: leg_geometry.anticipation_cap_m).

    When ``after`` is shorter than the turn's diameter 2R it cannot be flown as a line: the turn takes
    in both of its corners, and half of it is too little room to begin the first (the lawnmower's
    pass ends, 130 m between 900 m passes: the U swung 60 m wide and skipped its second corner). The
    cap is then raised to at most half of ``leg`` and all of ``after``, but no farther than a turn
    of radius R begun there still passes within ``SHORT_LINE_PASS_D`` x D of the waypoint
    (``sqrt((R + kD)^2 - R^2)``: the completion rule then reaches it); only at a corner of at most
    ``SHORT_LINE_MAX_TURN_RAD`` and when ``after`` reaches its item (not a loiter's entry line)."""
    assert leg.line is not None and after.line is not None
    turn = abs(wrap_pi(after.line.bearing_rad - leg.line.bearing_rad))
    if after.line.length_m >= 2.0 * radius_m or turn > SHORT_LINE_MAX_TURN_RAD or not after.reaches_item:
        return cap_m
    pass_m = SHORT_LINE_PASS_D * finish_half_width_m(leg.acceptance_radius_m)
    reach = math.sqrt((radius_m + pass_m) ** 2 - radius_m * radius_m)
    return max(cap_m, min(0.5 * leg.line.length_m, after.line.length_m, reach))
