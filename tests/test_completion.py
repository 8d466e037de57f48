"""Honest completion (issue 11, "Honest completion"), written as the attack: turn
anticipation longer than a leg must not skip it, and a waypoint counts as reached only on
the flown track (carrot_mav.core.completion states the rule: within D = max(acceptance
radius, 50 m) of it, or the leg ended in its finish zone). The sweep engine agrees."""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from carrot_mav.core.completion import REACH_MIN_M
from carrot_mav.core.geo import PointNE
from carrot_mav.core.mission import Cmd
from carrot_mav.core.model import Wind
from carrot_mav.core.sequencer import Sequencer
from carrot_mav.core.sequencer_settings import SequencerSettings
from carrot_mav.files.config import load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.simulate import simulate
from carrot_mav.lab.sweep import Lane, run_lanes
from tests.mission_builders import HOME, mission

GRIPPER = Path(__file__).parent / "data" / "conformance-like" / "ardupilot" / "gripper_land_start.txt"
START = PointNE(north_m=0.0, east_m=0.0)
BARE = SequencerSettings(acceptance_radius_m=20.0, loiter_radius_m=60.0, turn_anticipation=False,
                         bank_limit_rad=math.radians(45.0), cruise_speed_m_s=22.0, max_jump_repeats=None,
                         alt_tolerance_m=5.0, orbit_entry_anticipation=False, loiter_exit_alignment=False,
                         anticipation_max_turn_rad=math.radians(170.0), anticipation_wind=False,
                         anticipation_lead_s=0.0, hand_over_landing=False)


def _bank_30(speed_m_s: float, *, adaptive: bool = True, law_inputs: str = "estimated"):
    return load_config(None, {"guidance": {"bank_limit_deg": 30.0}, "model": {"cruise_airspeed_m_s": speed_m_s},
                              "adaptive": {"enabled": adaptive}, "simulation": {"law_inputs": law_inputs}})


def _closest_m(result, leg) -> float:
    end = leg.line.end
    return float(np.min(np.hypot(result.trace["north_m"] - end.north_m, result.trace["east_m"] - end.east_m)))


@pytest.mark.parametrize("speed_m_s", [22.0, 26.0])
def test_at_a_30_degree_bank_anticipation_longer_than_a_leg_no_longer_skips_it(speed_m_s):
    """Given the gripper mission (a 201 m leg between sharp turns) at a 30 degree bank, where
    at 26 m/s the anticipation (~205 m) was longer than its legs and two of them were skipped
    (flown 0 s) and reported reached 118 m and 194 m away, then every leg is flown, every
    waypoint reported reached was passed within REACH_MIN_M of it on the simulated track,
    and every other one is listed missed (at 26 m/s waypoint 5, which the airframe cannot
    turn into: the mission is then not completed)."""
    result = simulate(load_mission(GRIPPER), _bank_30(speed_m_s), Wind())
    s = result.summary
    seconds = {leg.index: float(np.sum(result.trace["leg"] == leg.index)) * 0.05 for leg in result.legs}
    assert all(seconds[leg.index] >= 2.0 for leg in result.legs if leg.line is not None and leg.reaches_item), seconds
    waypoints = [leg for leg in result.legs if leg.line is not None and leg.reaches_item]
    for leg in waypoints:
        if leg.item_seq in s["waypoints_reached"]:
            assert _closest_m(result, leg) <= REACH_MIN_M, leg.item_seq
        else:
            assert leg.item_seq in s["waypoints_missed"] and _closest_m(result, leg) > REACH_MIN_M
    assert s["completed"] == (s["waypoints_missed"] == [])
    assert s["waypoints_missed"] == ([] if speed_m_s == 22.0 else [5])


def test_a_waypoint_the_airframe_cannot_turn_into_is_listed_missed_and_the_mission_not_completed():
    """Given the same mission at 30 m/s (turn radius 159 m), when the aircraft overshoots
    the 201 m leg and never comes near waypoint 5, then 5 is missed, not reached, the
    mission is not completed, and the legs completed leave that leg out."""
    result = simulate(load_mission(GRIPPER), _bank_30(30.0), Wind())
    s = result.summary
    assert s["waypoints_missed"] == [5] and s["waypoints_reached"] == [2, 7]
    assert not s["completed"] and s["legs_completed"] == s["legs_total"] - 1
    by_seq = {leg.item_seq: leg for leg in result.legs if leg.line is not None and leg.reaches_item}
    assert _closest_m(result, by_seq[5]) > 2 * REACH_MIN_M


def _feed(seq: Sequencer, points, speed_m_s: float = 28.0):
    """Feed positions 1 m apart in time order; the leg index after each."""
    return [seq.update(PointNE(north_m=n, east_m=e), 100.0, k * 0.05, speed_m_s).index
            for k, (n, e) in enumerate(points)]


def test_anticipation_takes_at_most_half_the_shorter_leg_so_a_120_m_leg_is_flown_to_its_middle():
    """Given a 138 m anticipation (28 m/s, 30 degrees) and a 120 m leg between two right
    angles, then the long leg ends 60 m before its end (not 138) and the short one at its
    middle (it used to end as soon as it began)."""
    m = mission((Cmd.NAV_WAYPOINT, 1000, 0, {"p2": 1}), (Cmd.NAV_WAYPOINT, 1000, 120, {"p2": 1}),
                (Cmd.NAV_WAYPOINT, 800, 120, {"p2": 1}))
    settings = replace(BARE, turn_anticipation=True, bank_limit_rad=math.radians(30.0), cruise_speed_m_s=28.0)
    seq = Sequencer(m, HOME, settings, start=START, start_alt_m=100.0)
    north = [(float(n), 0.0) for n in range(1001)]
    legs = _feed(seq, north)
    assert legs.index(1) == pytest.approx(940, abs=1)
    legs = _feed(seq, [(1000.0, float(e)) for e in range(121)])
    assert legs.index(2) == pytest.approx(60, abs=1)
    assert seq.reached == [1, 2] and seq.missed == []


def test_passing_the_end_line_80_m_to_the_side_is_a_miss_not_a_reached_waypoint():
    m = mission((Cmd.NAV_WAYPOINT, 500, 0), (Cmd.NAV_WAYPOINT, 500, 500))
    seq = Sequencer(m, HOME, BARE, start=START, start_alt_m=100.0)
    _feed(seq, [(float(n), 80.0) for n in range(0, 600, 5)])
    assert seq.leg.index == 1 and seq.reached == [] and seq.missed == []  # judged when the next leg ends
    _feed(seq, [(580.0, float(e)) for e in range(80, 500, 5)] + [(505.0, 500.0)])
    assert seq.finished and not seq.complete
    assert seq.missed == [1] and seq.reached == [2] and seq.legs_completed == 2  # of 3


class _EarlySwitching:
    """A switching rule that ends every line 100 m before its end (as a long turn distance)."""

    def line_done(self, leg, position, ground_speed_m_s, following, wind_m_s):
        line = leg.line
        to_n, to_e = line.end.north_m - position.north_m, line.end.east_m - position.east_m
        return to_n * math.cos(line.bearing_rad) + to_e * math.sin(line.bearing_rad) <= 100.0


@pytest.mark.parametrize("passes_by", [True, False])
def test_a_leg_ended_early_counts_only_if_the_track_then_passes_within_d_of_its_waypoint(passes_by):
    """Given a rule that ends lines 100 m early, outside the finish zone (the next leg is
    120 m, so at most 60 m may be anticipated), then the waypoint is reached if the track
    comes within 50 m of it while the next leg is flown, and missed if not."""
    m = mission((Cmd.NAV_WAYPOINT, 1000, 0), (Cmd.NAV_WAYPOINT, 1000, 120), (Cmd.NAV_WAYPOINT, 0, 120))
    seq = Sequencer(m, HOME, BARE, start=START, start_alt_m=100.0, switching=_EarlySwitching())
    _feed(seq, [(float(n), 0.0) for n in range(901)])
    assert seq.leg.index == 1 and seq.completion.pending is not None
    corner = [(960.0, 10.0)] if passes_by else [(900.0, 60.0)]
    _feed(seq, corner + [(1000.0, 110.0)])
    assert seq.leg.index == 2
    assert (seq.reached, seq.missed) == (([1, 2], []) if passes_by else ([2], [1]))


@pytest.mark.parametrize("speed_m_s", [22.0, 30.0])
def test_the_sweep_engine_clips_anticipation_and_judges_the_legs_as_the_scalar_simulator(speed_m_s):
    config = _bank_30(speed_m_s, adaptive=False, law_inputs="truth")  # the sweep engine flies the fixed plan
    # and feeds the law the truth
    m = load_mission(GRIPPER)
    winds = [Wind(), Wind.from_meteo(6.0, math.radians(120.0))]
    settings = config.sequencer_settings
    lanes = [Lane(gains=config.gains, turn_anticipation=settings.turn_anticipation,
                  orbit_entry_anticipation=settings.orbit_entry_anticipation,
                  loiter_exit_alignment=settings.loiter_exit_alignment, wind=w) for w in winds]
    result = run_lanes(m, config, lanes, record=True)
    for i, wind in enumerate(winds):
        sim = simulate(m, config, wind)
        n, e = sim.trace["north_m"], sim.trace["east_m"]
        assert np.max(np.hypot(result.north_m[: len(n), i] - n, result.east_m[: len(n), i] - e)) < 1e-6
        assert bool(result.metrics["completed"][i]) == sim.summary["completed"]
        assert int(result.metrics["legs_completed"][i]) == sim.summary["legs_completed"]
