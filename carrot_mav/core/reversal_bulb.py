"""The bulb turn: how the adaptive carrot law turns back onto a line that reverses the one
before it (the RTL line home after a last leg flown away from home).

A plain reversal turns a half circle of radius R off the line and comes back 2 R beside it.
The bulb instead flies a circle of radius R centred on the line, sqrt(3) R ahead of where the
reversal begins: the aircraft first turns 60 degrees away from the circle's side, joins the
circle tangentially, flies round it and leaves it heading back along the line, 60 degrees
off it, on the mirror point. The track never strays more than R from the line.

``bulb_orbit`` gives that circle for a reversal about to begin, ``bulb_done`` says when the
aircraft is round it and the line law may take over again. Pure: no clock, no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import PointNE
from carrot_mav.core.shapes import Line, Orbit

REVERSED_LINE_RAD = math.radians(165.0)
"""A line reverses the one before it when their bearings differ by more than this [rad]."""
JOINED_M = 1.0
"""The second line begins within this of the first one's end [m]."""
BULB_CENTRE_R = math.sqrt(3.0)
"""The bulb's centre lies this many turn radii ahead of where the reversal begins [-]."""
BULB_EXIT_RAD = math.radians(65.0)
"""The bulb is left once the course is within this of the line's bearing [rad], past its centre."""
BULB_MIN_BACK_R = 0.3
"""The bulb's centre must lie at least this many radii before the waypoint, back along the line [-]:
the circle is flown wider than R (roll lag, the carrot's lookahead), and one begun closer runs well past
the waypoint (DO_CHANGE_SPEED's mission.txt at 13 m/s: 60 m past it on a 164 m line home)."""
BULB_MAX_WIND_RATIO = 0.25
"""No bulb in a wind over this x the airspeed [-]: flown as a ground circle it must be as wide as the
turn radius at the airspeed plus the wind, and a plain reversal strays less than that."""
BULB_GIVE_UP_R = 4.0
"""The bulb is abandoned (the line law takes over) farther than this many radii from its centre [-]."""


def reverses(before: Line | None, line: Line) -> bool:
    """``line`` begins where ``before`` ends and runs back along it (within REVERSED_LINE_RAD)."""
    if before is None or before.length_m <= 0.0 or line.length_m <= 0.0:
        return False
    joined = math.hypot(line.start.north_m - before.end.north_m, line.start.east_m - before.end.east_m)
    return joined <= JOINED_M and abs(wrap_pi(line.bearing_rad - before.bearing_rad)) > REVERSED_LINE_RAD


def bulb_orbit(position: PointNE, line: Line, radius_m: float, side: float) -> Orbit | None:
    """The bulb's circle for a reversal beginning at ``position`` [m] onto ``line``: radius
    ``radius_m`` [m], centred on the line BULB_CENTRE_R radii back from the position's foot
    (against the line's direction, where the aircraft is heading), flown turning to ``side``
    (+1 right: clockwise); None when that centre would lie less than BULB_MIN_BACK_R radii from the
    line's start (the circle would reach more than 0.7 R past the waypoint, and it is flown wider
    still: a plain reversal strays less there)."""
    theta = line.bearing_rad
    u_n, u_e = math.cos(theta), math.sin(theta)
    along = (position.north_m - line.start.north_m) * u_n + (position.east_m - line.start.east_m) * u_e
    back = along - BULB_CENTRE_R * radius_m
    if back < BULB_MIN_BACK_R * radius_m:
        return None
    centre = PointNE(north_m=line.start.north_m + back * u_n, east_m=line.start.east_m + back * u_e)
    return Orbit(centre=centre, radius_m=radius_m, clockwise=side > 0.0)


def bulb_done(position: PointNE, course_rad: float, line: Line, orbit: Orbit) -> bool:
    """The aircraft at ``position`` [m] on ``course_rad`` [rad] is round the bulb (past its
    centre along ``line``, the course within BULB_EXIT_RAD of the line's) or lost from it."""
    c = orbit.centre
    off_n, off_e = position.north_m - c.north_m, position.east_m - c.east_m
    if math.hypot(off_n, off_e) > BULB_GIVE_UP_R * orbit.radius_m:
        return True
    theta = line.bearing_rad
    ahead = off_n * math.cos(theta) + off_e * math.sin(theta)
    return ahead > 0.0 and abs(wrap_pi(course_rad - theta)) <= BULB_EXIT_RAD
