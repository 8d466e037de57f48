"""The ``course`` profile's pieces: the point it places (carrot_mav.core.course_setpoint), the
turn rate that point gives on the px4 fake vehicle (the measured bearing-loop lag, taken up),
the profile choice per autopilot, PX4's mission numbering and PX4's chunked STATUSTEXT."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from carrot_mav.app.profiles import UnsupportedAutopilot, resolve_profile
from carrot_mav.core.course_setpoint import CourseSetpoint, CourseSetpointParams
from carrot_mav.core.geo import PointNE
from carrot_mav.core.mission import MissionItem
from carrot_mav.core.numbering import with_home, without_home
from carrot_mav.mavlink.decoders import StatusText
from carrot_mav.mavlink.telemetry import AutopilotKind, VehicleInfo
from carrot_mav.mavlink.texts import TextLog
from tests.test_sitl_px4 import ahead, local_position, make, run, send, take_offboard

ORIGIN = PointNE(north_m=0.0, east_m=0.0)


def test_straight_flight_puts_the_point_far_ahead_on_the_course():
    course = CourseSetpoint(CourseSetpointParams())
    target = course.point_for(ORIGIN, math.radians(30.0), 15.0, 0.0)
    assert target.bearing_rad == pytest.approx(math.radians(30.0))
    assert target.distance_m == 500.0  # max(500 m, 30 s x 15 m/s, 10 turn radii of 19 m)
    assert course.distance_m(25.0) == pytest.approx(750.0)  # 30 s of ground speed wins


@given(rate=st.floats(-0.5, 0.5), course_deg=st.floats(-180.0, 180.0))
def test_the_point_leads_the_course_by_tau_times_the_rate_within_the_limit(rate, course_deg):
    params = CourseSetpointParams()
    target = CourseSetpoint(params).point_for(ORIGIN, math.radians(course_deg), 15.0, rate)
    lead = math.remainder(target.bearing_rad - math.radians(course_deg), 2 * math.pi)
    expected = max(-params.max_lead_rad, min(params.max_lead_rad, params.time_constant_s * rate))
    assert lead == pytest.approx(expected, abs=1e-9)
    assert math.hypot(target.point.north_m, target.point.east_m) == pytest.approx(target.distance_m)


def _turn_rate_on_the_fake(rate_rad_s: float, params: CourseSetpointParams, seconds: float = 20.0) -> float:
    """Stream the course profile's point at 20 Hz for a constant commanded rate; the turn rate
    the px4 fake vehicle settles at [rad/s]."""
    ap = make()
    v = ap.vehicle
    take_offboard(ap, lambda: ahead(ap, v.state.course_rad()))
    course = CourseSetpoint(params)

    def each(i):
        if i % 5 == 0:
            s = v.state
            course.observe(v.time_s, s.course_rad())
            target = course.point_for(PointNE(north_m=s.north_m, east_m=s.east_m), s.course_rad(),
                                      s.ground_speed_m_s(), rate_rad_s)
            send(ap, local_position(target.point.north_m, target.point.east_m))

    run(ap, seconds, each)
    return v.state.turn_rate_rad_s


@pytest.mark.parametrize("rate_deg_s", [-8.0, 4.0, 12.0])
def test_on_the_px4_fake_the_commanded_course_rate_is_what_it_turns_at(rate_deg_s):
    rate = math.radians(rate_deg_s)
    assert _turn_rate_on_the_fake(rate, CourseSetpointParams()) == pytest.approx(rate, rel=0.03)


def test_a_wrong_tau_is_taken_up_by_the_trim():
    rate = math.radians(8.0)
    wrong = CourseSetpointParams(time_constant_s=1.4)  # the fake's loop is 2.0 s: 30 % short
    untrimmed = _turn_rate_on_the_fake(rate, CourseSetpointParams(time_constant_s=1.4, trim_gain_per_s=0.0))
    trimmed = _turn_rate_on_the_fake(rate, wrong, seconds=40.0)
    assert untrimmed == pytest.approx(0.7 * rate, rel=0.05)
    assert trimmed == pytest.approx(rate, rel=0.05)


def _vehicle(kind: AutopilotKind) -> VehicleInfo:
    return VehicleInfo(system_id=1, component_id=1, autopilot=kind, mav_type=1)


def test_auto_on_px4_is_course_and_profiles_px4_cannot_fly_are_refused_with_the_reason():
    assert resolve_profile("auto", _vehicle(AutopilotKind.PX4))[0] == "course"
    assert resolve_profile("course", _vehicle(AutopilotKind.PX4))[0] == "course"
    for profile, word in (("attitude", "thrust"), ("yaw-rate", "OFFBOARD"), ("heading", "GUIDED_CHANGE_HEADING")):
        with pytest.raises(UnsupportedAutopilot, match=word):
            resolve_profile(profile, _vehicle(AutopilotKind.PX4))
    with pytest.raises(UnsupportedAutopilot, match="altitude"):
        resolve_profile("course", _vehicle(AutopilotKind.ARDUPILOT))


def test_px4_numbering_drops_home_and_moves_jump_targets_and_back():
    items = (MissionItem(seq=0, frame=0, command=16, lat_deg=-35.0, lon_deg=149.0, alt_m=584.0),
             MissionItem(seq=1, frame=3, command=16, lat_deg=-35.1, lon_deg=149.1, alt_m=100.0),
             MissionItem(seq=2, frame=3, command=16, lat_deg=-35.2, lon_deg=149.2, alt_m=100.0),
             MissionItem(seq=3, frame=2, command=177, param1=2.0, param2=1.0))
    px4 = without_home(items)
    assert [i.seq for i in px4] == [0, 1, 2] and px4[0].lat_deg == -35.1 and px4[2].param1 == 1.0
    assert with_home(px4, items[0]) == items
    with pytest.raises(ValueError, match="home"):
        without_home((*items, MissionItem(seq=4, frame=2, command=177, param1=0.0, param2=1.0)))


def test_chunked_statustext_is_joined_into_the_vehicles_whole_text():
    texts = TextLog()
    whole = "Mission rejected: Landing waypoint/pattern required."
    first = StatusText(severity=2, text=whole[:50], chunk_id=7, chunk_seq=0)
    assert texts.add(first, 1.0) is None
    done = texts.add(StatusText(severity=2, text=whole[50:], chunk_id=7, chunk_seq=1), 1.1)
    assert done is not None and done.text == whole
    assert [t.text for t in texts.since(1.05)] == [done.text]
    assert texts.add(StatusText(severity=6, text="short"), 2.0).text == "short"
