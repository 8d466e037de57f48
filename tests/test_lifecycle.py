"""The mission lifecycle in the core (issue 10, item 2): take-off left to the autopilot,
the landing handed over, the mission's end as the autopilot's AUTO ends it."""

from __future__ import annotations

from dataclasses import replace

import pytest

from carrot_mav.core.errors import MissionError
from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg_plan import plan_legs
from carrot_mav.core.lifecycle import (
    first_navigation_seq,
    last_navigation_seq,
    mission_end,
    on_ground,
    plan_takeoff,
    takeoff_complete,
)
from carrot_mav.core.mission import Cmd
from tests.mission_builders import HOME, mission
from tests.test_sequencer import SETTINGS

START = PointNE(north_m=0.0, east_m=0.0)
NOPOS = {"positioned": False}


def _survey_and_land(*first):
    return mission(*first, (Cmd.NAV_WAYPOINT, 500, 0), (Cmd.DO_CHANGE_SPEED, 0, 0, {**NOPOS, "p2": 20}),
                   (Cmd.DO_LAND_START, 0, 0, NOPOS), (Cmd.NAV_WAYPOINT, -800, 0, {"alt_m": 40.0}),
                   (Cmd.NAV_LAND, 0, 0, {"alt_m": 0.0}))


def test_a_mission_starting_with_take_off_is_left_to_the_autopilot_until_the_safe_height():
    m = _survey_and_land((183, 0, 0, {**NOPOS, "p1": 9}), (Cmd.NAV_TAKEOFF, 0, 0, {"alt_m": 60.0}))
    plan = plan_takeoff(m, grounded=True, safe_alt_m=30.0)
    assert plan is not None and (plan.seq, plan.alt_m) == (2, 60.0)
    assert not takeoff_complete(plan, current_seq=2, reached=False, rel_alt_m=70.0)  # still its item
    assert not takeoff_complete(plan, current_seq=3, reached=True, rel_alt_m=20.0)  # too low
    assert takeoff_complete(plan, current_seq=3, reached=False, rel_alt_m=31.0)


def test_on_the_ground_without_a_take_off_item_the_mission_cannot_start():
    assert plan_takeoff(_survey_and_land(), grounded=False, safe_alt_m=30.0) is None
    with pytest.raises(MissionError, match="NAV_TAKEOFF"):
        plan_takeoff(_survey_and_land(), grounded=True, safe_alt_m=30.0)
    assert on_ground(0.5, 0.0) and not on_ground(0.5, 20.0) and not on_ground(50.0, 0.0)


def test_do_land_start_hands_over_on_the_line_to_the_approach():
    plan = plan_legs(_survey_and_land(), HOME, SETTINGS, START, 100.0)
    last = plan.legs[-1]
    assert [leg.item_seq for leg in plan.legs] == [1, 4]
    assert last.endless and last.hand_over is not None and not last.landing
    assert (last.hand_over.seq, last.hand_over.name, last.hand_over.reason) == (3, "DO_LAND_START", "landing")
    assert [a.name for a in last.actions] == ["DO_CHANGE_SPEED"]  # executed before the hand-over
    assert last.alt_m == 100.0  # the companion does not descend: the autopilot does


def test_nav_land_without_do_land_start_hands_over_on_the_landing_line():
    m = mission((Cmd.NAV_WAYPOINT, 500, 0), (Cmd.NAV_LAND, 0, 0, {"alt_m": 0.0}))
    last = plan_legs(m, HOME, SETTINGS, START, 100.0).legs[-1]
    assert last.landing and last.endless and last.hand_over.seq == 2 and last.hand_over.name == "NAV_LAND"


def test_an_autopilot_flying_its_own_mission_lands_at_nav_land():
    own = replace(SETTINGS, hand_over_landing=False)
    legs = plan_legs(_survey_and_land(), HOME, own, START, 100.0).legs
    assert [leg.item_seq for leg in legs] == [1, 4, 5]
    assert legs[-1].landing and legs[-1].hand_over is None and legs[-1].alt_m == 0.0
    assert legs[-1].line.start == legs[-2].line.end  # the approach: from the last point to the land point


@pytest.mark.parametrize(("setting", "autopilot", "expected"), [
    ("auto", "rtl", "rtl"), ("auto", "orbit", "orbit"), ("auto", "loiter", "loiter"), ("orbit", "rtl", "orbit"),
    ("orbit", "loiter", "orbit"), ("rtl", "orbit", "rtl"), ("rtl", "loiter", "rtl")])
def test_the_mission_end_follows_the_autopilot_or_the_config(setting, autopilot, expected):
    """ArduPlane's AUTO changes to RTL after the last item, PX4's to AUTO.LOITER at the last
    point: "auto" does as the autopilot does; "orbit" and "rtl" choose outright."""
    assert mission_end(setting, autopilot_end=autopilot) == expected
    with pytest.raises(ValueError, match="mission_end"):
        mission_end("land", autopilot_end=autopilot)


def test_the_first_and_last_navigation_items_skip_do_commands_and_jumps():
    m = mission((183, 0, 0, {**NOPOS, "p1": 9}), (Cmd.NAV_WAYPOINT, 500, 0), (Cmd.NAV_WAYPOINT, 500, 500),
                (Cmd.DO_CHANGE_SPEED, 0, 0, {**NOPOS, "p2": 20}), (Cmd.DO_JUMP, 0, 0, {**NOPOS, "p1": 2}))
    assert (first_navigation_seq(m), last_navigation_seq(m)) == (2, 3)
    only_do = mission((Cmd.DO_CHANGE_SPEED, 0, 0, {**NOPOS, "p2": 20}))
    assert first_navigation_seq(only_do) is None and last_navigation_seq(only_do) is None
