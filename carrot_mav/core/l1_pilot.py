"""The L1 law flown over our legs the way ArduPlane flies mission items.

``L1Pilot`` steers each leg with carrot_mav.core.l1's controller: a line with
``follow_line``, an orbit with the loiter law, and a line that leads into an orbit of the
same item (loiter entry, RTL's line home) as ArduPlane's ``Plane::update_loiter`` flies
the item in AUTO: the waypoint law from the previous waypoint to the centre while more
than ``LOITER_WAYPOINT_LAW_RADII`` radii from the centre, the loiter law inside that. The
end of a mission (``Leg.end``: ArduPlane's RTL mode after the last item) is flown with
the loiter law all the way, as RTL mode does. Cross-track errors are reported as the
carrot law reports them.

Waypoint switching (ArduPlane ``verify_nav_wp``), ``ArduPlaneSwitching``: a waypoint is
reached inside ``min(WP_RADIUS, L1)`` scaled by turn / 90 degrees below a 90-degree turn
(or inside the item's own acceptance radius when it gives one), or past the finish line
through B; a line into an orbit of the same item ends on reaching the circle.
Leaving a loiter (ArduPlane ``verify_loiter_heading`` and ``ModeLoiter::isHeadingLinedUp``),
``ArduPlaneLoiterExit``: once the loiter's condition is met the aircraft stays on the circle
until its ground course is within 10 degrees of the bearing to the next waypoint, plus 10
degrees for each full circle flown since the condition was met; it leaves at once when there
is no next waypoint or the next one is within 1.05 radii of the centre.
``L1Sequencer`` is the sequencer with both rules. Pure: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from carrot_mav.core.angles import wrap_pi
from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.guidance import Guidance, NavState
from carrot_mav.core.l1 import L1Controller, L1Params
from carrot_mav.core.legs import Leg
from carrot_mav.core.mission import Cmd, Mission
from carrot_mav.core.sequencer import Sequencer
from carrot_mav.core.sequencer_settings import SequencerSettings
from carrot_mav.core.shapes import Line

LOITER_WAYPOINT_LAW_RADII = 3.0
"""ArduPlane (``Plane::update_loiter``, AUTO and GUIDED): a loiter not yet reached is
approached with the waypoint law from the previous waypoint while the aircraft is more
than this many radii from its centre."""


def leg_xtrack_m(position: PointNE, leg: Leg) -> float:
    """Signed cross-track error to a leg, as the carrot law reports it (+ = right)."""
    if leg.line is not None:
        line = leg.line
        if line.length_m < 1e-6:
            return 0.0
        theta = line.bearing_rad
        d_n, d_e = position.north_m - line.start.north_m, position.east_m - line.start.east_m
        return -d_n * math.sin(theta) + d_e * math.cos(theta)
    assert leg.orbit is not None
    o = leg.orbit
    dist = math.hypot(position.north_m - o.centre.north_m, position.east_m - o.centre.east_m)
    return o.direction * (o.radius_m - dist)


def is_orbit_capture(leg: Leg, following: Leg | None) -> bool:
    """A line that leads into an orbit of the same item (loiter entry, RTL's line home, the
    end of the mission's line home): ArduPlane flies that whole item with ``update_loiter``."""
    return (leg.line is not None and following is not None and following.orbit is not None
            and following.item_seq == leg.item_seq and (following.reaches_item or (leg.end and following.end)))


class L1Pilot:
    """The controller applied to our legs the way ArduPlane applies it to mission items."""

    def __init__(self, params: L1Params) -> None:
        self.controller = L1Controller(params)

    def guide(self, nav: NavState, leg: Leg, following: Leg | None, time_s: float) -> Guidance:
        """The controller's output for ``leg`` (``following``: the leg after it, or None)
        at ``time_s`` [s], with the cross-track error to ``leg`` itself."""
        if leg.orbit is not None:
            return self.controller.follow_orbit(nav, leg.orbit, time_s)
        assert leg.line is not None
        if is_orbit_capture(leg, following):
            assert following is not None and following.orbit is not None
            orbit = following.orbit
            c, p = orbit.centre, nav.position
            far = math.hypot(p.north_m - c.north_m, p.east_m - c.east_m) > LOITER_WAYPOINT_LAW_RADII * orbit.radius_m
            if far and not leg.end:
                g = self.controller.follow_line(nav, Line(start=leg.line.start, end=c), time_s)
            else:
                g = self.controller.follow_orbit(nav, orbit, time_s)
        else:
            g = self.controller.follow_line(nav, leg.line, time_s)
        return Guidance(yaw_rate_rad_s=g.yaw_rate_rad_s, lateral_accel_m_s2=g.lateral_accel_m_s2,
                        desired_course_rad=g.desired_course_rad, vtp=g.vtp,
                        xtrack_m=leg_xtrack_m(nav.position, leg), along_track_m=g.along_track_m)


class ArduPlaneSwitching:
    """ArduPlane's waypoint switching as the sequencer's line rule (see the module doc).

    l1: the L1 parameters (WP_RADIUS and the L1 distance give the turn distance);
    mission: the mission flown (an item's own acceptance radius, param2, wins).
    """

    def __init__(self, l1: L1Params, mission: Mission) -> None:
        self.l1 = l1
        self.mission = mission

    def line_done(self, leg: Leg, position: PointNE, ground_speed_m_s: float | None,
                  following: Callable[[], Leg | None], wind_m_s: tuple[float, float] | None) -> bool:
        """See ``carrot_mav.core.switching.LineSwitching.line_done`` (the wind is not used)."""
        del wind_m_s
        line = leg.line
        assert line is not None
        to_n, to_e = line.end.north_m - position.north_m, line.end.east_m - position.east_m
        if line.length_m < 1e-6:
            return True
        theta = line.bearing_rad
        if to_n * math.cos(theta) + to_e * math.sin(theta) <= 0.0:
            return True  # past the finish line through B
        after = following()
        if is_orbit_capture(leg, after):
            assert after is not None and after.orbit is not None
            centre = after.orbit.centre
            return math.hypot(position.north_m - centre.north_m,
                              position.east_m - centre.east_m) <= after.orbit.radius_m
        return math.hypot(to_n, to_e) <= self._acceptance_m(leg, after, ground_speed_m_s or 0.0)

    def _acceptance_m(self, leg: Leg, following: Leg | None, ground_speed_m_s: float) -> float:
        items = self.mission.items
        item = items[leg.item_seq] if 0 <= leg.item_seq < len(items) else None
        if item is not None and item.command == Cmd.NAV_WAYPOINT and item.param2 > 0.0:
            return item.param2
        return self.l1.turn_distance_m(ground_speed_m_s, _turn_rad(leg, following))


LOITER_EXIT_TOLERANCE_RAD = math.radians(10.0)
"""ArduPlane's loiter exit: course within this of the bearing to the next waypoint, and this
much more for every full circle flown since the loiter's condition was met [rad]."""

LOITER_EXIT_NEAR_RADII = 1.05
"""ArduPlane leaves a loiter at once when the next waypoint is within this many radii of its centre."""


class ArduPlaneLoiterExit:
    """ArduPlane's rule for leaving a loiter once its condition is met (see the module doc).

    loiter_radius_m: WP_LOITER_RAD, the radius of the "next waypoint is too close" test
    (None = the loiter's own radius); locate: an item's position by seq, so that a line into
    another loiter aims at that loiter's centre (ArduPlane's next waypoint), not the entry
    point on its circle (None = the line's end).
    """

    def __init__(self, loiter_radius_m: float | None = None,
                 locate: Callable[[int], PointNE] | None = None) -> None:
        self.loiter_radius_m = loiter_radius_m
        self.locate = locate

    def loiter_done(self, leg: Leg, position: PointNE, course_rad: float | None, turned_since_met_rad: float,
                    following: Leg | None) -> bool:
        """See ``carrot_mav.core.switching.LoiterExit.loiter_done``."""
        orbit = leg.orbit
        assert orbit is not None
        if following is None or following.end or course_rad is None:
            return True  # no next waypoint (the mission's end is a mode change in ArduPlane)
        target = following.end_point
        if following.line is not None and not following.reaches_item and self.locate is not None:
            target = self.locate(following.item_seq)
        c = orbit.centre
        near_m = LOITER_EXIT_NEAR_RADII * (self.loiter_radius_m or orbit.radius_m)
        if math.hypot(target.north_m - c.north_m, target.east_m - c.east_m) < near_m:
            return True
        bearing = math.atan2(target.east_m - position.east_m, target.north_m - position.north_m)
        circles = math.floor(abs(turned_since_met_rad) / (2.0 * math.pi) + 1e-9)
        return abs(wrap_pi(bearing - course_rad)) <= LOITER_EXIT_TOLERANCE_RAD * (1 + circles)


class L1Sequencer(Sequencer):
    """The sequencer with ArduPlane's waypoint switching (``ArduPlaneSwitching``) for line legs
    and its loiter exit (``ArduPlaneLoiterExit``, WP_LOITER_RAD = ``settings.loiter_radius_m``)."""

    def __init__(self, mission: Mission, origin: GeoPoint, settings: SequencerSettings, *, start: PointNE,
                 start_alt_m: float, start_seq: int = 1, l1: L1Params) -> None:
        super().__init__(mission, origin, settings, start=start, start_alt_m=start_alt_m, start_seq=start_seq,
                         switching=ArduPlaneSwitching(l1, mission))
        self.loiter_exit = ArduPlaneLoiterExit(settings.loiter_radius_m, self._item_point)

    def _item_point(self, seq: int) -> PointNE:
        return self.builder.local(self.builder.mission.items[seq])


def _turn_rad(leg: Leg, following: Leg | None) -> float | None:
    """Course change at the end of a line leg: to the next leg's line, or toward the next
    orbit's centre; None (ArduPlane's default, 90 degrees) when there is none."""
    assert leg.line is not None
    if following is None:
        return None
    if following.line is not None and following.line.length_m > 1e-6:
        return wrap_pi(following.line.bearing_rad - leg.line.bearing_rad)
    target = following.end_point
    end = leg.line.end
    if math.hypot(target.north_m - end.north_m, target.east_m - end.east_m) < 1e-6:
        return None
    return wrap_pi(math.atan2(target.east_m - end.east_m, target.north_m - end.north_m) - leg.line.bearing_rad)
