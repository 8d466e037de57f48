"""Mission sequencing: items -> legs, exits, jumps, speed, RTL, notes."""

import math
from dataclasses import replace

import pytest

from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg_plan import plan_legs
from carrot_mav.core.mission import Cmd
from carrot_mav.core.sequencer import Sequencer
from carrot_mav.core.sequencer_settings import SequencerSettings
from tests.mission_builders import HOME, mission

ORIGIN_START = PointNE(north_m=0.0, east_m=0.0)


def _settings(**given) -> SequencerSettings:
    """The bare sequencer (none of the refinements) with ``given`` laid over it."""
    bare = SequencerSettings(acceptance_radius_m=30.0, loiter_radius_m=80.0, turn_anticipation=False,
                             bank_limit_rad=math.radians(45.0), cruise_speed_m_s=22.0, max_jump_repeats=None,
                             alt_tolerance_m=5.0, orbit_entry_anticipation=False, loiter_exit_alignment=False,
                             anticipation_max_turn_rad=math.radians(170.0), anticipation_wind=False,
                             anticipation_lead_s=0.0, hand_over_landing=True)
    return replace(bare, **given)


SETTINGS = _settings(acceptance_radius_m=20.0, loiter_radius_m=60.0, max_jump_repeats=1)


def _plan(m, settings=SETTINGS):
    return plan_legs(m, HOME, settings, ORIGIN_START, 100.0)


def test_waypoints_make_line_legs_from_the_previous_point_then_a_final_orbit():
    plan = _plan(mission((Cmd.NAV_WAYPOINT, 500, 0), (Cmd.NAV_WAYPOINT, 500, 500)))
    kinds = [(leg.kind, leg.item_seq) for leg in plan.legs]
    assert kinds == [("line", 1), ("line", 2), ("orbit", 2)]
    first, second, final = plan.legs
    assert first.line.start == ORIGIN_START
    assert first.line.end.north_m == pytest.approx(500.0, abs=1e-6)
    assert second.line.start == first.line.end
    assert final.endless and final.orbit.centre == second.line.end and final.orbit.radius_m == 60.0


def test_loiter_turns_signed_radius_sets_direction_and_zero_uses_the_default():
    plan = _plan(mission((Cmd.NAV_LOITER_TURNS, 1000, 0, {"p1": 2, "p3": -90}),
                         (Cmd.NAV_LOITER_TIME, 0, 1000, {"p1": 30, "p3": 0})))
    loiters = [leg for leg in plan.legs if leg.kind == "orbit" and not leg.endless]
    assert [(leg.exit, leg.exit_value, leg.orbit.radius_m, leg.orbit.clockwise) for leg in loiters] == [
        ("turns", 2.0, 90.0, False), ("time", 30.0, 60.0, True)]
    # the line into each loiter ends on its circle
    into_first = plan.legs[0]
    assert into_first.kind == "line" and not into_first.reaches_item
    assert into_first.line.end.north_m == pytest.approx(910.0, abs=1e-3)


def test_do_jump_repeats_the_section_n_plus_one_times_and_forever_is_capped():
    rows = ((Cmd.NAV_WAYPOINT, 500, 0), (Cmd.NAV_WAYPOINT, 500, 500),
            (Cmd.DO_JUMP, 0, 0, {"p1": 1, "p2": 2, "positioned": False}), (Cmd.NAV_WAYPOINT, 0, 0))
    plan = _plan(mission(*rows))
    assert [leg.item_seq for leg in plan.legs if leg.kind == "line"] == [1, 2, 1, 2, 1, 2, 4]
    forever = list(rows)
    forever[2] = (Cmd.DO_JUMP, 0, 0, {"p1": 1, "p2": -1, "positioned": False})
    capped = _plan(mission(*forever))
    assert [leg.item_seq for leg in capped.legs if leg.kind == "line"] == [1, 2, 1, 2, 4]
    assert capped.capped and any("capped" in note for note in capped.notes)
    uncapped = _settings(max_jump_repeats=None)
    from carrot_mav.core.legs import LegBuilder

    legs = LegBuilder(mission(*forever), HOME, uncapped).legs(ORIGIN_START, 100.0)
    first_50 = [next(legs) for _ in range(50)]
    assert all(not leg.endless for leg in first_50)


def test_speed_changes_apply_to_following_legs_and_takeoff_land_are_noted():
    plan = _plan(mission((Cmd.NAV_TAKEOFF, 0, 0, {"positioned": False}), (Cmd.NAV_WAYPOINT, 400, 0),
                         (Cmd.DO_CHANGE_SPEED, 0, 0, {"p1": 0, "p2": 28, "positioned": False}),
                         (Cmd.NAV_WAYPOINT, 400, 400), (Cmd.NAV_LAND, 0, 0)))
    speeds = [leg.speed_m_s for leg in plan.legs]
    assert speeds[:2] == [None, 28.0]
    assert any("item 1 NAV_TAKEOFF" in n for n in plan.notes)
    assert any("item 5 NAV_LAND" in n for n in plan.notes)


def test_rtl_is_a_line_home_then_an_endless_orbit_at_home():
    plan = _plan(mission((Cmd.NAV_WAYPOINT, 600, 600), (Cmd.NAV_RETURN_TO_LAUNCH, 0, 0, {"positioned": False}),
                         (Cmd.NAV_WAYPOINT, 900, 900)))
    assert [(leg.kind, leg.item_seq) for leg in plan.legs] == [("line", 1), ("line", 2), ("orbit", 2)]
    home_line = plan.legs[1].line
    assert math.hypot(home_line.end.north_m, home_line.end.east_m) < 1e-6
    assert plan.legs[2].endless  # nothing after RTL is flown


def _fly_straight(seq: Sequencer, points, alt=100.0, dt=1.0):
    for k, (n, e) in enumerate(points):
        seq.update(PointNE(north_m=n, east_m=e), alt, k * dt, 20.0)
    return seq


def test_a_leg_ends_past_the_perpendicular_or_inside_the_acceptance_radius():
    m = mission((Cmd.NAV_WAYPOINT, 500, 0, {"p2": 5}), (Cmd.NAV_WAYPOINT, 500, 500))
    seq = Sequencer(m, HOME, SETTINGS, start=ORIGIN_START, start_alt_m=100.0)
    # pass the first waypoint 40 m to its side: never within 5 m, but past the perpendicular
    _fly_straight(seq, [(n, 40.0) for n in range(0, 540, 20)])
    assert seq.leg.index == 1 and seq.reached == [1]
    # come within the 20 m default radius of the second waypoint without passing it
    _fly_straight(seq, [(500.0, e) for e in range(0, 495, 5)])
    assert seq.complete and seq.reached == [1, 2] and seq.legs_completed == 3


def test_loiter_turns_exit_after_the_counted_turns():
    m = mission((Cmd.NAV_LOITER_TURNS, 0, 0, {"p1": 2, "p3": 100}))
    seq = Sequencer(m, HOME, SETTINGS, start=PointNE(north_m=100.0, east_m=0.0), start_alt_m=100.0)
    assert seq.leg.kind == "orbit"
    turned = 0.0
    k = 0
    while not seq.complete and k < 2000:
        angle = math.radians(k * 5.0)  # clockwise: bearing grows
        seq.update(PointNE(north_m=100 * math.cos(angle), east_m=100 * math.sin(angle)), 100.0, k * 0.5)
        turned = k * 5.0
        k += 1
    assert seq.complete
    assert 715.0 <= turned <= 725.0  # two turns, to the step


def test_turn_anticipation_ends_the_leg_r_tan_half_turn_early():
    m = mission((Cmd.NAV_WAYPOINT, 1000, 0, {"p2": 1}), (Cmd.NAV_WAYPOINT, 1000, 1000))
    settings = _settings(acceptance_radius_m=1.0, turn_anticipation=True,
                         bank_limit_rad=math.radians(45.0), cruise_speed_m_s=20.0)
    seq = Sequencer(m, HOME, settings, start=ORIGIN_START, start_alt_m=100.0)
    radius = 20.0**2 / (9.80665 * math.tan(math.radians(45.0)))
    ended_at = None
    for n in range(0, 1000):
        seq.update(PointNE(north_m=float(n), east_m=0.0), 100.0, n * 0.05, 20.0)
        if seq.leg.index == 1:
            ended_at = n
            break
    assert ended_at == pytest.approx(1000.0 - radius * math.tan(math.pi / 4), abs=1.0)


def test_starting_from_a_later_item_still_jumps_back_to_items_before_it():
    rows = ((Cmd.NAV_WAYPOINT, 500, 0), (Cmd.NAV_WAYPOINT, 500, 500), (Cmd.NAV_WAYPOINT, 0, 500),
            (Cmd.DO_JUMP, 0, 0, {"p1": 1, "p2": 1, "positioned": False}))
    from carrot_mav.core.legs import LegBuilder

    legs = list(LegBuilder(mission(*rows), HOME, SETTINGS).legs(ORIGIN_START, 100.0, first_seq=3))
    assert [leg.item_seq for leg in legs if leg.kind == "line"] == [3, 1, 2, 3]
    assert legs[0].line.start == ORIGIN_START  # the first leg runs from where the aircraft is
