"""How consecutive legs meet: which line leads into an orbit, where a loiter's next line
leaves its circle, the turn radius at a bank, where a turn through the wind must start and
how much of the legs turn anticipation may take.

Pure geometry on ``Leg`` values (local north/east metres, courses from north, clockwise
positive), shared by the sequencer's switching rules and the vectorised sweep. No clock,
no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GRAVITY_M_S2
from carrot_mav.core.legs import Leg
from carrot_mav.core.shapes import Orbit


def turn_radius_m(speed_m_s: float, bank_rad: float) -> float:
    """Radius of a coordinated turn at this speed [m/s] and bank [rad]: V^2 / (g tan(bank)) [m]."""
    return speed_m_s * speed_m_s / (GRAVITY_M_S2 * math.tan(bank_rad))


def anticipation_cap_m(leg: Leg, following: Leg | None) -> float:
    """The most turn anticipation may take before the end of line ``leg`` [m]: half the
    shorter of the two lines that meet there (each line gives at most half of itself to
    each of its corners, so the turns at its two ends never overlap); 0 when ``following``
    is not a line."""
    if leg.line is None or following is None or following.line is None:
        return 0.0
    return 0.5 * min(leg.line.length_m, following.line.length_m)


def orbit_follows(leg: Leg, following: Leg | None) -> bool:
    """The leg after this line is an orbit it leads into: its own item's loiter or RTL
    orbit, or the final orbit around the line's end."""
    if leg.line is None or following is None or following.orbit is None:
        return False
    if following.reaches_item and following.item_seq == leg.item_seq:
        return True
    centre, end = following.orbit.centre, leg.line.end
    return following.endless and math.hypot(centre.north_m - end.north_m, centre.east_m - end.east_m) < 1e-6


def loiter_exit_bearing(orbit: Orbit, following: Leg | None) -> float | None:
    """Bearing from the centre of the point where the next line leaves the circle, when
    that line starts at the centre and reaches beyond the circle; else None."""
    if following is None or following.line is None:
        return None
    line, centre = following.line, orbit.centre
    if (math.hypot(line.start.north_m - centre.north_m, line.start.east_m - centre.east_m) > 1e-6
            or line.length_m <= orbit.radius_m):
        return None
    return line.bearing_rad


def wind_turn_anticipation_m(course1_rad: float, course2_rad: float, airspeed_m_s: float, accel_m_s2: float,
                             wind_north_m_s: float, wind_east_m_s: float) -> float | None:
    """How far before the corner a turn from course 1 to course 2 at ``accel`` must start
    in this wind so that it ends on the second line: the heading turns at accel / V_air from
    the crab angle of one leg to the other's; the ground track is that air-frame arc plus the
    drift; split it into a part along leg 1 (returned, >= 0) and one along leg 2. None when
    the wind is too strong for the legs or the legs are nearly parallel. Calm air gives
    r tan(turn / 2), r = V_air^2 / accel."""
    va = airspeed_m_s
    turn = wrap_pi(course2_rad - course1_rad)
    det = math.sin(turn)
    cross1 = -wind_north_m_s * math.sin(course1_rad) + wind_east_m_s * math.cos(course1_rad)
    cross2 = -wind_north_m_s * math.sin(course2_rad) + wind_east_m_s * math.cos(course2_rad)
    if abs(det) < 1e-3 or va <= 0.0 or max(abs(cross1), abs(cross2)) >= 0.95 * va:
        return None
    side = 1.0 if turn >= 0.0 else -1.0
    psi1 = course1_rad - math.asin(cross1 / va)
    psi2 = course2_rad - math.asin(cross2 / va)
    dpsi = (side * (psi2 - psi1)) % (2.0 * math.pi)
    radius = va * va / accel_m_s2
    duration = dpsi * va / accel_m_s2
    psi_end = psi1 + side * dpsi
    d_n = side * radius * (math.sin(psi_end) - math.sin(psi1)) + wind_north_m_s * duration
    d_e = side * radius * (math.cos(psi1) - math.cos(psi_end)) + wind_east_m_s * duration
    along1 = (d_n * math.sin(course2_rad) - d_e * math.cos(course2_rad)) / det
    return max(along1, 0.0)
