"""Where an aircraft inside a loiter circle meets it: the course the adaptive carrot law turns to
when the orbit's own course field would reverse it against the orbit's direction.

Inside the circle, the tangent law (carrot_mav.core.guidance, ``orbit_tangent``) steers to the
tangent at the aircraft's bearing from the centre, turned outward. Entered near the centre on a
course across the circle (a line home that ends at the centre), that desired course can lie
more than 90 degrees the wrong way: the aircraft turns back against the orbit's direction and,
upwind, crawls out to the circle. Flying on to where the present course leaves the circle and
turning there onto the tangent is always a turn the orbit's way, of less than 180 degrees.
Two exceptions keep the law's own course (measured on the evaluation grid): a turn back into
a crosswind of more than ``INSIDE_EXIT_CROSSWIND`` x the airspeed (flying on would take the
aircraft downwind, out past the circle), and an airframe whose turn radius is more than
``INSIDE_EXIT_MAX_TURN_RATIO`` x the orbit's (it cannot turn inside the circle either way).
Outside the circle, ``ahead_on_arc`` is where the aircraft will be a roll lag on along the arc it is
turning on: the adaptive law joins the circle from there (carrot_mav.core.pilot), so the bank reversal
of the S-turn onto it is not a roll lag late.
Pure geometry: no clock, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import replace

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import PointNE
from carrot_mav.core.guidance_values import NavState
from carrot_mav.core.shapes import Orbit

INSIDE_EXIT_CROSSWIND = 0.25
"""A turn back into a crosswind above this fraction of the airspeed keeps the law's course [-]."""
INSIDE_EXIT_MAX_TURN_RATIO = 0.6
"""Only orbits at least 1 / this times the airframe's turn radius are flown so [-]."""


def exit_tangent_course(position: PointNE, course_rad: float, orbit: Orbit) -> float | None:
    """The orbit's tangent course [rad] at the point where the ray from ``position`` along
    ``course_rad`` leaves the circle; None when ``position`` is not inside it."""
    d_n = position.north_m - orbit.centre.north_m
    d_e = position.east_m - orbit.centre.east_m
    r = orbit.radius_m
    inside = r * r - d_n * d_n - d_e * d_e
    if inside <= 0.0:
        return None
    u_n, u_e = math.cos(course_rad), math.sin(course_rad)
    b = d_n * u_n + d_e * u_e
    t = -b + math.sqrt(b * b + inside)
    phi = math.atan2(d_e + t * u_e, d_n + t * u_n)
    return wrap_pi(phi + orbit.direction * 0.5 * math.pi)


def inside_exit_course(position: PointNE, course_rad: float, orbit: Orbit, desired_rad: float,
                       crosswind_m_s: float, airspeed_m_s: float) -> float:
    """``desired_rad`` [rad], the law's course inside the circle, or the tangent where ``course_rad``
    leaves it when the law's course is more than 90 degrees against the orbit's direction and that
    turn does not head into a crosswind (``crosswind_m_s`` across ``course_rad``, + = blowing toward
    its right) of more than INSIDE_EXIT_CROSSWIND x ``airspeed_m_s``."""
    against = orbit.direction * wrap_pi(desired_rad - course_rad) < -0.5 * math.pi
    into_wind = orbit.direction * crosswind_m_s > INSIDE_EXIT_CROSSWIND * max(airspeed_m_s, 1.0)
    if not against or into_wind:
        return desired_rad
    exit_course = exit_tangent_course(position, course_rad, orbit)
    return desired_rad if exit_course is None else exit_course


def ahead_on_arc(nav: NavState, course_rate_rad_s: float, lead_s: float) -> NavState:
    """``nav`` as it will be ``lead_s`` [s] from now if the course keeps turning at ``course_rate_rad_s``
    [rad/s] (+ = right) at the present ground speed: the position along that arc, the course and heading
    turned by rate x lead. Flown from, a law leads the aircraft's roll lag instead of lagging it."""
    turn = course_rate_rad_s * lead_s
    psi, speed = nav.course_rad, nav.ground_speed_m_s
    if abs(turn) < 1e-6:
        d_n, d_e = speed * lead_s * math.cos(psi), speed * lead_s * math.sin(psi)
    else:
        radius = speed / course_rate_rad_s
        d_n = radius * (math.sin(psi + turn) - math.sin(psi))
        d_e = radius * (math.cos(psi) - math.cos(psi + turn))
    position = PointNE(north_m=nav.position.north_m + d_n, east_m=nav.position.east_m + d_e)
    return replace(nav, position=position, course_rad=wrap_pi(psi + turn), heading_rad=wrap_pi(nav.heading_rad + turn))
