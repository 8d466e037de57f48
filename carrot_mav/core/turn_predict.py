"""Where a turn at the limit goes: the adaptive carrot law's prediction of a turn onto a line.

A turn at lateral acceleration a from airspeed V is a circle of radius V^2 / a in the air, drifting
with the wind estimate over the ground; flown until the ground course is the next line's, its
excursion is the farthest it strays from the path (the line before the corner and the line after).
``turn_side`` picks the side of a reversal by it (carrot_mav.core.pilot), ``turn_excursion_m`` is
what carrot_mav.core.corner_turns compares (for the line rule of carrot_mav.core.switching) when
choosing where to turn a corner too sharp to fillet.
Pure: no clock, no I/O.
"""

from __future__ import annotations

import math

from carrot_mav.core.geo import PointNE
from carrot_mav.core.shapes import Line

SIDE_STEP_RAD = math.radians(10.0)
"""A predicted turn is sampled every this much heading [rad]."""
SIDE_MARGIN_R = 0.3
"""``turn_side`` overrides the side already chosen only when the other side's predicted excursion is
smaller by more than this x the turn radius [-]."""

Wind = tuple[float, float] | None


def turn_side(position: PointNE, heading_rad: float, airspeed_m_s: float, accel_m_s2: float, wind_m_s: Wind,
              path: tuple[Line, Line], chosen: float) -> float:
    """The side (+1 right, -1 left) to turn at ``accel_m_s2`` [m/s^2] from ``position`` [m] on ``heading_rad``
    [rad] at ``airspeed_m_s`` [m/s] onto the second line of ``path`` (the first is the line flown before it):
    ``chosen`` unless the other side's turn strays less from the path by more than ``SIDE_MARGIN_R`` x the
    turn radius."""
    strays = {side: turn_excursion_m(position, heading_rad, airspeed_m_s, accel_m_s2, wind_m_s, side, path)
              for side in (1.0, -1.0)}
    other = -chosen
    margin = SIDE_MARGIN_R * airspeed_m_s * airspeed_m_s / accel_m_s2
    return other if strays[other] < strays[chosen] - margin else chosen


def turn_excursion_m(position: PointNE, heading_rad: float, airspeed_m_s: float, accel_m_s2: float,
                     wind_m_s: Wind, side: float, path: tuple[Line, Line], lead_s: float = 0.0) -> float:
    """The farthest [m] from ``path`` a turn to ``side`` (+1 right) at ``accel_m_s2`` [m/s^2] goes, from
    ``position`` [m] on ``heading_rad`` [rad], after ``lead_s`` [s] straight (the roll-in), until the ground
    course is the bearing of ``path[1]``, the air circle drifting with ``wind_m_s`` (north, east) [m/s]
    (None: no wind)."""
    speed = max(airspeed_m_s, 1.0)
    wind = wind_m_s or (0.0, 0.0)
    position = PointNE(north_m=position.north_m + lead_s * (speed * math.cos(heading_rad) + wind[0]),
                       east_m=position.east_m + lead_s * (speed * math.sin(heading_rad) + wind[1]))
    target = path[1].bearing_rad
    across = wind[1] * math.cos(target) - wind[0] * math.sin(target)  # the wind's push to the line's right
    final = target - math.asin(across / speed) if abs(across) < speed else target
    radius = speed * speed / accel_m_s2
    angle = (side * (final - heading_rad)) % (2.0 * math.pi)
    c_n = position.north_m + radius * math.cos(heading_rad + side * 0.5 * math.pi)
    c_e = position.east_m + radius * math.sin(heading_rad + side * 0.5 * math.pi)
    worst, steps = 0.0, max(1, math.ceil(angle / SIDE_STEP_RAD))
    for k in range(steps + 1):
        turned = angle * k / steps
        h, t = heading_rad + side * turned - side * 0.5 * math.pi, turned * speed / accel_m_s2
        point = PointNE(north_m=c_n + radius * math.cos(h) + wind[0] * t,
                        east_m=c_e + radius * math.sin(h) + wind[1] * t)
        worst = max(worst, min(_to_segment_m(point, line) for line in path))
    return worst


def _to_segment_m(point: PointNE, line: Line) -> float:
    """Distance [m] from ``point`` to the segment ``line``."""
    d_n, d_e = line.end.north_m - line.start.north_m, line.end.east_m - line.start.east_m
    p_n, p_e = point.north_m - line.start.north_m, point.east_m - line.start.east_m
    length2 = d_n * d_n + d_e * d_e
    t = 0.0 if length2 <= 0.0 else min(1.0, max(0.0, (p_n * d_n + p_e * d_e) / length2))
    return math.hypot(p_n - t * d_n, p_e - t * d_e)
