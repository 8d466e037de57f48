"""The carrot law that adapts to the airframe (issue 13 item 3): it learns the roll lag and the
turn efficiency in flight, never anticipates more than a leg allows nor before it has captured
the leg, and flies an orbit tighter than it can turn as the tightest circle it can, with a note."""

import math
import random
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from carrot_mav.core.airframe_estimate import AirframeEstimator
from carrot_mav.core.airframe_plan import AdaptiveSettings, AirframePlan
from carrot_mav.core.geo import PointNE
from carrot_mav.core.mission import Cmd
from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.core.sequencer import Sequencer
from carrot_mav.core.switching import CarrotSwitching
from carrot_mav.files.config import load_config
from carrot_mav.lab.simulate import simulate
from tests.mission_builders import HOME, mission

MISSIONS = Path(__file__).resolve().parent.parent / "missions"

BANK_30 = math.radians(30.0)


def _adaptive(**overrides) -> AdaptiveSettings:
    values = dict(enabled=True, roll_tau_s=0.5, turn_efficiency=1.0, efficiency_learn_s=5.0, roll_window_s=30.0,
                  lead_per_tau=1.0, lookahead_per_tau=3.6, capture_m=10.0, orbit_margin=1.1, reversal_upwind=True,
                  fly_back=True, slow_wind_heading=True)
    values.update(overrides)
    return AdaptiveSettings(**values)


def _fly_turns(estimator: AirframeEstimator, params: ModelParams, seconds: float, *, dt_s: float = 0.05) -> None:
    """Bank commands alternating +-25 degrees every 4 s on the model; the estimator sees what
    a companion sees (heading, roll, airspeed) and the bank it commanded."""
    state = AircraftState(north_m=0.0, east_m=0.0, alt_m=100.0, heading_rad=0.0, airspeed_m_s=22.0)
    for k in range(int(seconds / dt_s)):
        t = k * dt_s
        estimator.observe(t, state.heading_rad, roll_rad=state.bank_rad, airspeed_m_s=state.airspeed_m_s)
        bank = math.radians(25.0) * (1.0 if (t // 4.0) % 2 == 0 else -1.0)
        estimator.command(bank)
        state = step(state, Command(bank_rad=bank), params, Wind(), dt_s)


@pytest.mark.parametrize(("tau_s", "efficiency"), [(1.0, 0.74), (0.2, 1.0), (0.8, 0.85)])
def test_the_estimator_learns_roll_lag_and_turn_efficiency_within_20_percent_in_a_minute_of_turns(tau_s, efficiency):
    estimator = AirframeEstimator(roll_tau_s=0.5, turn_efficiency=1.0, bank_limit_rad=math.radians(45.0),
                                  efficiency_learn_s=5.0)
    params = ModelParams(bank_tau_s=tau_s, turn_efficiency=efficiency)
    _fly_turns(estimator, params, 60.0)
    assert estimator.roll_tau_s == pytest.approx(tau_s, rel=0.2)
    assert estimator.turn_efficiency == pytest.approx(efficiency, rel=0.2)
    assert estimator.roll_samples > 100 and estimator.efficiency_samples > 100


def test_the_estimator_keeps_its_nominal_values_in_straight_flight_and_ignores_nan():
    estimator = AirframeEstimator(roll_tau_s=0.6, turn_efficiency=0.9, bank_limit_rad=math.radians(45.0))
    for k in range(400):
        estimator.observe(k * 0.05, 0.3, roll_rad=math.nan if k % 7 == 0 else 0.001, airspeed_m_s=22.0)
        estimator.command(0.0)
    assert (estimator.roll_tau_s, estimator.turn_efficiency) == (0.6, 0.9)
    assert estimator.roll_samples == 0 and estimator.efficiency_samples == 0


def test_a_slow_roll_and_a_poor_turn_plan_longer_turns_than_the_nominal_airframe():
    plan = AirframePlan(_adaptive(), bank_limit_rad=BANK_30, cruise_speed_m_s=35.0)
    nominal = (plan.turn_radius_m(35.0), plan.lead_m(35.0))
    _fly_turns(plan.estimator, ModelParams(bank_tau_s=1.0, turn_efficiency=0.74, bank_limit_rad=BANK_30), 60.0)
    assert plan.turn_radius_m(35.0) == pytest.approx(nominal[0] / 0.74, rel=0.05)
    assert plan.lead_m(35.0) == pytest.approx(35.0 * 1.0, rel=0.2) and plan.lead_m(35.0) > 1.5 * nominal[1]


def _sequencer(legs_m: tuple[float, float], turn_rad: float, plan: AirframePlan) -> Sequencer:
    first, second = legs_m
    corner = (first, 0.0)
    after = (first + second * math.cos(turn_rad), second * math.sin(turn_rad))
    m = mission((Cmd.NAV_WAYPOINT, *corner), (Cmd.NAV_WAYPOINT, *after), (Cmd.NAV_WAYPOINT, after[0] + 5000.0, after[1]))
    settings = load_config(None, {"guidance": {"bank_limit_deg": 30.0},
                                  "model": {"cruise_airspeed_m_s": 35.0}}).sequencer_settings
    return Sequencer(m, HOME, settings, start=PointNE(north_m=0.0, east_m=0.0), start_alt_m=100.0, plan=plan)


@settings(max_examples=60, deadline=None)
@given(first=st.floats(40.0, 1500.0), second=st.floats(40.0, 1500.0), turn_deg=st.floats(10.0, 175.0),
       tau_s=st.floats(0.05, 3.0), efficiency=st.floats(0.4, 1.0))
def test_anticipation_never_takes_more_than_half_the_shorter_leg(first, second, turn_deg, tau_s, efficiency):
    plan = AirframePlan(_adaptive(), bank_limit_rad=BANK_30, cruise_speed_m_s=35.0)
    plan.estimator.roll_tau_s, plan.estimator.turn_efficiency = tau_s, efficiency
    seq = _sequencer((first, second), math.radians(turn_deg), plan)
    cap = 0.5 * min(first, second)
    if second < 2.0 * plan.turn_radius_m(35.0) and turn_deg <= 120.0:
        cap = max(cap, min(0.5 * first, second))  # a line too short to fly as a line (short_line_cap_m)
    for k in range(int(first) + 2):  # on the first line, 1 m a step
        if seq.update(PointNE(north_m=float(k), east_m=0.0), 100.0, k * 0.03, 35.0).index != 0:
            break
    remaining = first - k
    acceptance = seq.settings.acceptance_radius_m
    assert remaining <= max(cap, acceptance) + 1.0
    assert seq.missed == []


def test_the_end_of_a_line_is_not_anticipated_before_the_line_is_captured():
    plan = AirframePlan(_adaptive(), bank_limit_rad=BANK_30, cruise_speed_m_s=35.0)
    seq = _sequencer((600.0, 600.0), math.radians(90.0), plan)
    assert isinstance(seq.switching, CarrotSwitching)
    # 200 m before the corner, 60 m off the line (well inside the anticipation, not captured): flown on
    assert seq.update(PointNE(north_m=400.0, east_m=60.0), 100.0, 0.0, 35.0).index == 0
    assert seq.update(PointNE(north_m=420.0, east_m=40.0), 100.0, 0.5, 35.0).index == 0
    # within 10 m (or a tenth of the 216 m turn radius) but still cutting in at 65 degrees: not captured
    assert seq.update(PointNE(north_m=436.0, east_m=5.0), 100.0, 1.0, 35.0).index == 0
    # captured (near the line and along it), then anticipated at once
    assert seq.update(PointNE(north_m=456.0, east_m=4.0), 100.0, 1.5, 35.0).index == 1


def _config(**sections):
    overrides = {"guidance": {"bank_limit_deg": 30.0},
                 "model": {"cruise_airspeed_m_s": 35.0, "bank_tau_s": 1.0, "turn_efficiency": 0.74}}
    for name, values in sections.items():
        overrides.setdefault(name, {}).update(values)
    return load_config(None, overrides)


def test_a_loiter_tighter_than_the_airframe_can_turn_is_flown_on_the_tightest_circle_with_a_note():
    m = mission((Cmd.NAV_WAYPOINT, 1500.0, 0.0),
                (Cmd.NAV_LOITER_TURNS, 2500.0, 0.0, {"p1": 2.0, "p3": 60.0}),
                (Cmd.NAV_WAYPOINT, 2500.0, 2500.0))
    result = simulate(m, _config(), Wind.from_meteo(5.0, math.radians(200.0)))
    summary = result.summary
    assert summary["completed"] and summary["waypoints_missed"] == []
    note = next(n for n in summary["notes"] if n.startswith("item 2: orbit radius 60 m is below the minimum turn radius"))
    assert "flown on" in note
    flown = float(note.rsplit("flown on ", 1)[1].split(" m")[0])
    radius = 35.0 ** 2 / (9.80665 * math.tan(BANK_30) * 0.74)
    assert flown >= radius * 0.95  # the learnt efficiency is close to 0.74
    # no divergence: while on the loiter the aircraft stays between the widened circle and the
    # tightest ground circle the 5 m/s wind allows, (V + w)^2 / a
    ground = (35.0 + 5.0) ** 2 / (9.80665 * math.tan(BANK_30) * 0.74)
    on_loiter = result.trace["item_seq"] == 2
    dist = ((result.trace["north_m"][on_loiter] - 2500.0) ** 2 + result.trace["east_m"][on_loiter] ** 2) ** 0.5
    late = dist[len(dist) // 2:]
    assert flown - 20.0 < float(late.mean()) < ground and float(late.max()) < ground + 60.0, (
        flown, ground, float(late.mean()), float(late.max()))


def test_short_legs_at_35_m_s_are_all_flown_and_every_waypoint_reached():
    """A zigzag of 250 m legs and 60 degree turns at 35 m/s with a 1 s roll lag: the fixed plan
    misses waypoints 4 and 5 in calm air (its anticipation chains from one corner into the next)."""
    rows, north, east, bearing = [], 0.0, 0.0, 0.0
    for k in range(6):
        north, east = north + 250.0 * math.cos(bearing), east + 250.0 * math.sin(bearing)
        rows.append((Cmd.NAV_WAYPOINT, north, east))
        bearing += math.radians(60.0) * (1.0 if k % 2 == 0 else -1.0)
    m = mission(*rows)
    config = load_config(None, {"model": {"cruise_airspeed_m_s": 35.0, "bank_tau_s": 1.0}})
    for wind in (Wind(), Wind.from_meteo(8.0, math.radians(90.0)), Wind.from_meteo(8.0, math.radians(0.0))):
        summary = simulate(m, config, wind).summary
        assert summary["waypoints_missed"] == [], wind
        assert summary["completed"] and summary["waypoints_reached"] == [1, 2, 3, 4, 5, 6]


def test_the_estimates_hold_within_20_percent_with_noisy_telemetry_and_a_jittery_clock():
    """Roll noise 1 degree, heading noise 0.3 degree, airspeed noise 0.5 m/s, +-5 ms of sample
    jitter, random bank steps of 0 / 15 / 30 degrees every 4 s for 90 s."""
    rng = random.Random(1)
    estimator = AirframeEstimator(roll_tau_s=0.5, turn_efficiency=1.0, bank_limit_rad=math.radians(45.0),
                                  efficiency_learn_s=5.0)
    params = ModelParams(bank_tau_s=1.0, turn_efficiency=0.74)
    state = AircraftState(north_m=0.0, east_m=0.0, alt_m=100.0, heading_rad=0.0, airspeed_m_s=22.0)
    bank = 0.0
    for k in range(1800):
        estimator.observe(k * 0.05 + rng.uniform(-0.005, 0.005), state.heading_rad + rng.gauss(0.0, math.radians(0.3)),
                          roll_rad=state.bank_rad + rng.gauss(0.0, math.radians(1.0)),
                          airspeed_m_s=state.airspeed_m_s + rng.gauss(0.0, 0.5))
        if k % 80 == 0:
            bank = math.radians(rng.choice([-30.0, -15.0, 0.0, 15.0, 30.0]))
        estimator.command(bank)
        state = step(state, Command(bank_rad=bank), params, Wind(), 0.05)
    assert estimator.roll_tau_s == pytest.approx(1.0, rel=0.2)
    assert estimator.turn_efficiency == pytest.approx(0.74, rel=0.2)


def test_one_odd_first_interval_does_not_starve_the_roll_fit():
    """Over a link the first two samples can come 5 ms apart, then every 50 ms: the fit still
    learns from the regular samples (it once judged them against that first interval only, took
    none, and was left with the first few)."""
    estimator = AirframeEstimator(roll_tau_s=0.5, turn_efficiency=1.0, bank_limit_rad=math.radians(45.0),
                                  efficiency_learn_s=5.0)
    estimator.observe(-0.005, 0.0, roll_rad=0.0, airspeed_m_s=22.0)
    estimator.command(math.radians(25.0))
    _fly_turns(estimator, ModelParams(bank_tau_s=1.0, turn_efficiency=0.74), 60.0)
    assert estimator.roll_samples > 100
    assert estimator.roll_tau_s == pytest.approx(1.0, rel=0.2)


def test_a_handful_of_samples_does_not_move_the_roll_time_constant():
    """Five samples of a 40 degree error with the roll not moving (the command not yet through
    the link) are excitation enough, but no fit: the estimate stays at its nominal value."""
    estimator = AirframeEstimator(roll_tau_s=0.5, turn_efficiency=1.0, bank_limit_rad=math.radians(45.0))
    for k in range(6):
        estimator.observe(k * 0.05, 0.0, roll_rad=0.0, airspeed_m_s=22.0)
        estimator.command(math.radians(40.0))
    assert estimator.roll_samples == 5 and estimator.roll_tau_s == 0.5


@pytest.mark.parametrize(("airspeed_m_s", "bank_deg", "tau_s", "efficiency", "wind_m_s", "wind_from_deg"), [
    (33.7, 34.0, 0.23, 0.95, 3.6, 270.0), (27.9, 44.3, 0.54, 0.85, 4.6, 90.0), (27.4, 26.4, 0.86, 0.99, 2.9, 270.0)])
def test_a_corner_too_sharp_to_fillet_within_its_legs_reaches_both_waypoints(airspeed_m_s, bank_deg, tau_s,
                                                                              efficiency, wind_m_s, wind_from_deg):
    """ArduPlane's ap1 mission (grid cells 20, 629, 826): a 146-degree corner between 346 m and 326 m
    legs wants 300-570 m of anticipation where the cap allows 163 m. The line used to count as
    captured while the turn crossed it at an angle, and to end there, skipping waypoints 2 and 3;
    now the sharp corner is turned as soon as the aircraft is in its finish zone and no waypoint
    is skipped, within about the L1 baseline's 110 m of the path."""
    rows = [(Cmd.NAV_WAYPOINT, n, e) for n, e in ((147.0, -115.0), (-184.0, -215.0), (129.0, -308.0))]
    rows.append((Cmd.DO_CHANGE_SPEED, 0.0, 0.0, {"p2": 13.0, "positioned": False}))
    rows += [(Cmd.NAV_WAYPOINT, n, e) for n, e in ((-565.0, -100.0), (-436.0, 60.0), (0.0, 0.0))]
    config = load_config(None, {"guidance": {"bank_limit_deg": bank_deg},
                                "model": {"cruise_airspeed_m_s": airspeed_m_s, "bank_tau_s": tau_s,
                                          "turn_efficiency": efficiency}})
    summary = simulate(mission(*rows), config, Wind.from_meteo(wind_m_s, math.radians(wind_from_deg))).summary
    assert summary["waypoints_missed"] == [] and summary["completed"]
    assert summary["path_max_m"] < 130.0


def test_fly_back_turns_back_to_a_waypoint_a_turn_can_still_reach(tmp_path):
    """With ``fly_back`` a line that would end with its waypoint not reached, while a turn toward
    the waypoint can still reach it, is held and the aircraft flies back to it: grid cell 687
    (corners_mixed at 20.6 m/s, bank 28 degrees, 8.8 m/s from the west) misses a waypoint without
    it and none with it, completing without diverging; the loop costs path error (1.77 x L1's
    against 0.59 x), which is why ``fly_back`` is off by default."""
    from carrot_mav.lab import grid

    config = tmp_path / "fly_back.yaml"
    config.write_text("adaptive:\n  fly_back: true\n")
    cell = grid.Cell(index=687, suite="holdout", mission=str(MISSIONS / "holdout" / "corners_mixed.yaml"),
                     airspeed_m_s=20.600, bank_deg=28.258, tau_s=0.416, efficiency=0.815, wind_m_s=8.769,
                     wind_from_deg=270.0, seed=687)
    plain, back = grid.fly_cell(cell), grid.fly_cell(cell, str(config))
    assert plain["law_missed"] >= 1
    assert back["law_missed"] == 0 and back["law_completed"] and not back["law_diverged"]
    assert back["ratio"] > plain["ratio"]  # what reaching it costs, measured


def test_the_line_home_after_a_waypoint_flown_away_from_home_is_flown_not_skipped():
    """One waypoint 380 m down a 14 m/s wind, then the RTL: the line home begins with a reversal
    well inside r + the turn radius of home's loiter. Orbit-entry anticipation used to end it at
    once, so the loiter law turned the aircraft round the wrong way, far from home."""
    m = mission((Cmd.NAV_WAYPOINT, -311.0, -220.0))
    config = load_config(None, {"guidance": {"bank_limit_deg": 34.0},
                                "model": {"cruise_airspeed_m_s": 20.5, "bank_tau_s": 0.85, "turn_efficiency": 0.74}})
    result = simulate(m, config, Wind.from_meteo(14.5, math.radians(45.0)))
    summary = result.summary
    assert summary["completed"] and summary["waypoints_reached"] == [1]
    *_, home_line, home_orbit = result.legs
    trace = result.trace
    on_line = trace["leg"] == home_line.index
    assert float(on_line.sum()) * 0.05 > 20.0  # the line home is really flown (the turn back and more)
    # the loiter begins on the way home, near it, and it is held round home from there
    first = int(np.argmax(trace["leg"] == home_orbit.index))
    assert math.hypot(trace["north_m"][first], trace["east_m"][first]) < 400.0
    orbit = trace["leg"] == home_orbit.index
    dist = np.hypot(trace["north_m"][orbit], trace["east_m"][orbit])
    assert float(np.sqrt(np.mean((dist - 80.0) ** 2))) < 120.0


def test_a_final_orbit_crossed_downwind_from_its_inside_is_rejoined_the_orbits_way():
    """The last line ends at a loiter's centre, flown downwind at 0.8 of the airspeed: past the
    centre, the tangent law's course lay more than 90 degrees back against the orbit's turn; the
    adaptive law flies on to where its course leaves the circle and turns the orbit's way there
    (grid cell 668: 3.22 -> 1.61 x L1; the loiter's RMS distance to the circle 112 m before)."""
    m = mission((Cmd.NAV_WAYPOINT, -311.0, -220.0), (Cmd.NAV_WAYPOINT, -328.0, -19.0),
                (Cmd.NAV_WAYPOINT, -91.0, -65.0))
    config = load_config(None, {"guidance": {"bank_limit_deg": 38.3}, "simulation": {"end_of_mission": "orbit"},
                                "model": {"cruise_airspeed_m_s": 15.9, "bank_tau_s": 0.33, "turn_efficiency": 0.71}})
    result = simulate(m, config, Wind.from_meteo(13.1, math.radians(180.0)))
    assert result.summary["completed"] and result.summary["waypoints_reached"] == [1, 2, 3]
    trace, orbit = result.trace, result.legs[-1]
    on = trace["leg"] == orbit.index
    dist = np.hypot(trace["north_m"][on] + 91.0, trace["east_m"][on] + 65.0)
    assert float(np.sqrt(np.mean((dist - 80.0) ** 2))) < 100.0


AP1_WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t-35.362881\t149.165222\t582.000000\t1
1\t0\t3\t16\t0\t0\t0\t0\t-35.361553\t149.163956\t100.000000\t1
2\t0\t3\t16\t0\t0\t0\t0\t-35.364540\t149.162857\t100.000000\t1
3\t0\t3\t16\t0\t0\t0\t0\t-35.361721\t149.161835\t40.000000\t1
4\t0\t3\t178\t0\t13.0\t0\t0\t0\t0\t0\t1
5\t0\t3\t16\t0\t0\t0\t0\t-35.367970\t149.164124\t28.000000\t1
6\t0\t3\t16\t0\t0\t0\t0\t-35.366814\t149.165878\t28.000000\t1
7\t0\t3\t21\t0\t0\t0\t0\t-35.362911\t149.165222\t0\t1
"""


def test_a_reversal_onto_the_next_line_turns_the_side_that_strays_less(tmp_path):
    """Grid cell 605 (ArduPlane's ap1 mission at 23 m/s, bank 34 degrees, roll lag 0.8 s, turn
    efficiency 0.73, wind 6.7 m/s): the aircraft still cuts in at about 58 degrees when the 146-degree
    corner is turned, and the turn it wants is near 180 degrees; taken toward the corner's inside (the
    side the error's sign gave) it looped 243 m off the path, 2.5 x the L1 baseline's error. The side
    is now chosen by the predicted excursion (the turn drifting with the estimated wind): every
    waypoint reached, within 120 m of the path and no worse than L1."""
    from carrot_mav.lab import grid

    path = tmp_path / "ap1.txt"
    path.write_text(AP1_WPL)
    cell = grid.Cell(index=605, suite="public", mission=str(path), airspeed_m_s=22.879, bank_deg=33.581,
                     tau_s=0.797, efficiency=0.735, wind_m_s=6.709, wind_from_deg=135.0, seed=605)
    flown = grid.fly_cell(cell)
    assert flown["law_missed"] == 0 and flown["law_completed"] and not flown["law_diverged"]
    assert flown["law_path_max_m"] < 120.0
    assert flown["ratio"] <= 1.05


def test_the_predicted_turn_drifts_with_the_wind_and_picks_the_side_that_strays_less():
    """A 170-degree hairpin (out north 600 m, back): at the corner, heading north, a turn to the right
    at 4 m/s^2 from 30 m/s (R = 225 m) loops east of both lines, one to the left west of them, each
    about 2R out in still air (so the side the law had is kept); a wind from the east (blowing west) carries the left turn farther out and the
    right one back toward the path, so the right side is chosen whichever side the law had."""
    from carrot_mav.core.shapes import Line
    from carrot_mav.core.turn_predict import turn_excursion_m, turn_side

    out = Line(start=PointNE(north_m=0.0, east_m=0.0), end=PointNE(north_m=600.0, east_m=0.0))
    back = Line(start=out.end, end=PointNE(north_m=0.0, east_m=105.0))
    corner = out.end
    calm = [turn_excursion_m(corner, 0.0, 30.0, 4.0, None, side, (out, back)) for side in (1.0, -1.0)]
    assert 400.0 < calm[0] < 500.0 and 400.0 < calm[1] < 500.0 and abs(calm[0] - calm[1]) < 20.0
    windy = [turn_excursion_m(corner, 0.0, 30.0, 4.0, (0.0, -8.0), side, (out, back)) for side in (1.0, -1.0)]
    assert windy[0] < calm[0] - 100.0 and windy[1] > calm[1] + 100.0
    assert turn_side(corner, 0.0, 30.0, 4.0, (0.0, -8.0), (out, back), -1.0) == 1.0
    assert turn_side(corner, 0.0, 30.0, 4.0, None, (out, back), -1.0) == -1.0


def test_a_corner_too_sharp_to_fillet_is_turned_where_the_predicted_turn_strays_less():
    """Grid cell 576 (the 170-degree hairpin at 31 m/s, bank 45 degrees, wind 13 m/s from the north-west):
    the fillet wants far more than the cap (half the 600 m leg); the capped fillet began 300 m early
    and swung wide, 0.81 x the L1 baseline's error. Turned at the corner, where the predicted turn
    strays less, it is 0.26 x, no waypoint skipped."""
    from carrot_mav.lab import grid

    cell = grid.Cell(index=576, suite="bench", mission=str(MISSIONS / "bench" / "hairpin.yaml"),
                     airspeed_m_s=31.309, bank_deg=45.002, tau_s=0.405, efficiency=0.883, wind_m_s=13.082,
                     wind_from_deg=315.0, seed=576)
    flown = grid.fly_cell(cell)
    assert flown["law_missed"] == 0 and flown["law_completed"] and not flown["law_diverged"]
    assert flown["ratio"] <= 0.5
    assert flown["law_path_max_m"] < 150.0 < flown["l1_path_max_m"]


def test_a_line_is_not_ended_by_anticipation_outside_its_finish_zone():
    """Grid cell 761 (do_jump at 24.4 m/s in 14.6 m/s from the west): the downwind leg is
    crossed at 38 degrees (a capture), the swing takes the aircraft 56 m off the line, and the
    anticipated end came 370 m early, 53 m off it, outside the 50 m finish zone: a waypoint the
    completion rule counts as skipped, on each DO_JUMP pass. The line is now flown until the
    aircraft is back within the zone; nothing is skipped and the path error stays below L1's."""
    from carrot_mav.lab import grid

    cell = grid.Cell(index=761, suite="holdout", mission=str(MISSIONS / "holdout" / "do_jump.yaml"),
                     airspeed_m_s=24.424, bank_deg=33.396, tau_s=0.322, efficiency=0.801, wind_m_s=14.571,
                     wind_from_deg=270.0, seed=761)
    record = grid.fly_cell(cell)
    assert record["law_missed"] == 0 and record["law_completed"] and not record["law_diverged"]
    assert record["ratio"] < 0.5
