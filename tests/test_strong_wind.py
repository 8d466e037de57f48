"""Wind at or above the airspeed (issue 11, "Wind at or above airspeed"), written as the
attack: the carrot law must not fly away. It holds nose into the wind when it cannot make
ground toward its target, stays within ``hold_drift_bound_m`` of where the hold began
((|w| - V_air) t plus the turn round into the wind), reports it, and goes on when the wind
allows. L1's figures are printed beside carrot's."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from carrot_mav.core.follower import Follower, Sample
from carrot_mav.core.geo import PointNE
from carrot_mav.core.mission import Cmd
from carrot_mav.core.model import AircraftState, Command, ModelParams, Wind, step
from carrot_mav.core.strong_wind import (
    WindRecord,
    hold_drift_bound_m,
    make_good_heading,
    nearest_reachable_course,
)
from carrot_mav.files.config import law_choice, load_config
from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import law_config
from carrot_mav.lab.simulate import simulate
from tests.mission_builders import HOME, mission

SLOW_SQUARE = Path(__file__).parents[1] / "missions" / "bench" / "slow_square.yaml"  # a 500 m square at 12 m/s


def _speed_steps():
    """A 10 m/s segment heading north-west, then 20, then 15 m/s."""
    def speed(m_s: float) -> tuple:
        return (Cmd.DO_CHANGE_SPEED, 0.0, 0.0, {"p2": m_s, "positioned": False})

    return mission((Cmd.NAV_WAYPOINT, -400.0, 700.0), speed(10.0), (Cmd.NAV_WAYPOINT, 300.0, 100.0), speed(20.0),
                   (Cmd.NAV_WAYPOINT, 150.0, -300.0), speed(15.0), (Cmd.NAV_WAYPOINT, -100.0, 0.0),
                   (Cmd.NAV_WAYPOINT, 250.0, 0.0))
angles = st.floats(-math.pi, math.pi)


@settings(max_examples=300, deadline=None)
@given(course=angles, wind_from=angles, wind=st.floats(0.0, 30.0), airspeed=st.floats(5.0, 40.0))
def test_the_heading_found_makes_good_the_reachable_course_nearest_the_one_wanted(course, wind_from, wind, airspeed):
    w = Wind.from_meteo(wind, wind_from)
    reachable = nearest_reachable_course(course, w.north_m_s, w.east_m_s, airspeed)
    if wind < airspeed * (1.0 - 1e-9):
        assert reachable == course
    solution = make_good_heading(reachable, w.north_m_s, w.east_m_s, airspeed)
    assert solution is not None
    heading, ground_speed = solution
    g_n = airspeed * math.cos(heading) + w.north_m_s
    g_e = airspeed * math.sin(heading) + w.east_m_s
    assert math.hypot(g_n, g_e) == pytest.approx(abs(ground_speed), abs=1e-6)
    if ground_speed > 1e-3:  # the ground track runs along the course found
        assert abs(math.remainder(math.atan2(g_e, g_n) - reachable, 2 * math.pi)) < 1e-5


def _bias_bound_m_s(summary, airspeed_m_s: float) -> float:
    """How far the mean wind estimate may be off: the flight's simulated airspeed bias plus what
    its heading bias makes of the airspeed (carrot_mav.core.wind_estimate), plus 0.1 m/s of noise."""
    sensors = summary["sensors"]
    return (abs(sensors["airspeed_bias_m_s"]) + airspeed_m_s * abs(math.sin(math.radians(sensors["heading_bias_deg"])))
            + 0.1)


def _holds(trace) -> list[tuple[int, int]]:
    """(first, past-the-last) index of every continuous hold in a simulate trace."""
    held = np.concatenate([[0.0], trace["wind_hold"], [0.0]])
    edges = np.flatnonzero(np.diff(held))
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist()))


@pytest.mark.parametrize("from_deg", [0.0, 90.0, 180.0, 270.0])
def test_in_wind_1_2x_the_airspeed_carrot_holds_within_the_drift_the_wind_forces(from_deg):
    """Given the slow square (12 m/s) in a 14.4 m/s wind, when carrot flies it for 600 s,
    then in every hold it stays within hold_drift_bound_m of where that hold began, and
    the summary says the wind exceeded the airspeed and how long it held."""
    m = load_mission(SLOW_SQUARE)
    wind = Wind.from_meteo(1.2 * 12.0, math.radians(from_deg))
    runs = {law: simulate(m, law_config(m, law, extra={"simulation": {"max_time_s": 600.0}}), wind)
            for law in ("carrot", "l1")}
    carrot, l1 = runs["carrot"], runs["l1"]
    s, tr = carrot.summary, carrot.trace
    holds = _holds(tr)
    assert holds and s["wind_exceeds_airspeed"] and s["wind_exceeds_airspeed_s"] > 30.0
    assert s["wind_hold_s"] == pytest.approx(float(np.sum(tr["wind_hold"])) * 0.05, abs=0.2)
    assert s["wind_estimate"]["speed_m_s"] == pytest.approx(14.4, abs=_bias_bound_m_s(s, 12.0))
    longest = 0.0
    for start, end in holds:
        t = tr["time_s"][start:end] - tr["time_s"][start]
        dist = np.hypot(tr["north_m"][start:end] - tr["north_m"][start],
                        tr["east_m"][start:end] - tr["east_m"][start])
        bound = np.array([hold_drift_bound_m(14.4, 12.0, math.radians(45.0), x) for x in t])
        assert np.all(dist <= bound), (tr["time_s"][start], float(np.max(dist - bound)))
        if t[-1] >= longest:
            longest, farthest, limit = t[-1], dist.max(), bound[-1]
    print(f"\nwind from {from_deg:.0f}: {len(holds)} hold(s), the longest {longest:.0f} s: farthest {farthest:.0f} m "
          f"from where it began (bound {limit:.0f} m); path RMS carrot {s['path_rms_m']:.0f} m, "
          f"L1 {l1.summary['path_rms_m']:.0f} m; farthest from home carrot "
          f"{np.hypot(tr['north_m'], tr['east_m']).max():.0f} m, "
          f"L1 {np.hypot(l1.trace['north_m'], l1.trace['east_m']).max():.0f} m")
    # the whole flight: never farther from home than the mission's extent plus the forced drift
    assert np.hypot(tr["north_m"], tr["east_m"]).max() <= 750.0 + (14.4 - 12.0) * 600.0


def test_12_m_s_of_wind_on_a_10_m_s_segment_is_flown_not_circled():
    """Given a mission whose first segment is flown at 10 m/s, in a 12 m/s wind from the
    east, then carrot completes it as closely as L1 (it circled, 278 m RMS, before)."""
    m = _speed_steps()
    wind = Wind.from_meteo(12.0, math.radians(90.0))
    carrot = simulate(m, law_config(m, "carrot"), wind).summary
    l1 = simulate(m, law_config(m, "l1"), wind).summary
    print(f"\n12 m/s on 10 m/s: path RMS carrot {carrot['path_rms_m']:.1f} m, L1 {l1['path_rms_m']:.1f} m")
    assert carrot["completed"] and carrot["wind_exceeds_airspeed"]
    assert carrot["path_rms_m"] <= l1["path_rms_m"]


def test_below_the_hold_ratio_nothing_changes_and_the_wind_is_reported():
    m = load_mission(SLOW_SQUARE)
    # the law fed the truth: with the simulated sensors' airspeed bias (up to 1 m/s) a 10 m/s
    # wind on a 12 m/s aircraft can read as 0.9 x the airspeed or more
    truth = {"simulation": {"law_inputs": "truth"}}
    s = simulate(m, law_config(m, "carrot", extra=truth), Wind.from_meteo(10.0, math.radians(0.0))).summary
    assert s["completed"] and not s["wind_exceeds_airspeed"] and s["wind_hold_s"] == 0.0
    assert s["wind_estimate"]["speed_m_s"] == pytest.approx(10.0, abs=0.01)


def _fly(follower: Follower, winds, *, seconds: float, dt: float = 0.1, airspeed: float = 13.0):
    """The follower closed round the model, in a wind that changes with time: wind(t)."""
    params = ModelParams(bank_limit_rad=math.radians(45.0))
    state = AircraftState(north_m=0.0, east_m=0.0, alt_m=100.0, heading_rad=0.0, airspeed_m_s=airspeed)
    holds, positions = [], []
    for k in range(int(seconds / dt)):
        t = k * dt
        wind = winds(t)
        vn, ve = state.ground_velocity(wind)
        sample = Sample(time_s=t, position=PointNE(north_m=state.north_m, east_m=state.east_m), alt_m=state.alt_m,
                        course_rad=state.course_rad(wind), ground_speed_m_s=math.hypot(vn, ve),
                        heading_rad=state.heading_rad, airspeed_m_s=state.airspeed_m_s)
        out = follower.step(sample)
        holds.append(follower._steer.hold.holding)
        positions.append((state.north_m, state.east_m))
        if out.complete:
            break
        state = step(state, Command(turn_rate_rad_s=out.guidance.yaw_rate_rad_s, alt_m=out.alt_m,
                                    airspeed_m_s=airspeed), params, wind, dt)
    return np.array(holds), np.array(positions)


def test_the_follower_holds_while_the_wind_is_too_strong_and_flies_on_when_it_drops():
    """Given a mission straight upwind, when the wind is 1.2x the airspeed for 120 s and
    then 0.4x, then the follower holds, goes on when the wind drops, and completes."""
    m = mission((Cmd.NAV_WAYPOINT, 1500.0, 0.0), (Cmd.NAV_WAYPOINT, 1500.0, 800.0))
    config = load_config(None, {"model": {"cruise_airspeed_m_s": 13.0}})
    follower = Follower(m, HOME, law_choice(config), start=PointNE(north_m=0.0, east_m=0.0), start_alt_m=100.0)
    strong, calm = Wind.from_meteo(15.6, 0.0), Wind.from_meteo(5.2, 0.0)
    holds, positions = _fly(follower, lambda t: strong if t < 120.0 else calm, seconds=900.0)
    dt = 0.1
    assert holds[int(20 / dt):int(120 / dt)].all() and not holds[int(130 / dt):].any()
    drift = np.hypot(*(positions[int(120 / dt)] - positions[np.argmax(holds)]))
    assert drift <= hold_drift_bound_m(15.6, 13.0, math.radians(45.0), 120.0)
    assert follower.sequencer.complete and follower.sequencer.missed == []
    summary = follower.wind_summary()
    assert summary["wind_exceeds_airspeed"] and summary["wind_hold_s"] == pytest.approx(120.0, abs=15.0)


def test_the_wind_record_is_running_sums_and_says_nothing_without_an_airspeed():
    record = WindRecord()
    for k in range(10):
        record.observe(k * 1.0, None, None)
    assert record.summary() == {"wind_exceeds_airspeed": False, "wind_exceeds_airspeed_s": 0.0,
                                "wind_hold_s": 0.0, "wind_estimate": None}
    for k in range(10, 20):
        record.observe(k * 1.0, (0.0, 15.0), 12.0)
    s = record.summary()
    assert s["wind_exceeds_airspeed"] and s["wind_exceeds_airspeed_s"] == pytest.approx(9.0)
    assert s["wind_estimate"]["east_m_s"] == 15.0 and record.samples == 10


def test_the_sweep_engine_refuses_winds_where_carrot_would_hold_rather_than_fly_them_differently():
    from carrot_mav.core.errors import ConfigError
    from carrot_mav.lab.sweep import Lane, run_lanes

    config = load_config()
    settings = config.sequencer_settings
    lane = Lane(gains=config.gains, turn_anticipation=settings.turn_anticipation,
                orbit_entry_anticipation=settings.orbit_entry_anticipation, wind=Wind.from_meteo(20.0, 0.0))
    with pytest.raises(ConfigError, match="winds: 20 m/s"):
        run_lanes(load_mission(SLOW_SQUARE), config, [lane])


def test_given_a_wind_at_083_of_a_noisy_airspeed_then_the_hold_does_not_engage():
    """10 m/s of wind on 12 m/s of airspeed measured with 0.5 m/s of white noise (the grid's
    sensors): the ratio is 0.83, below the 1.0 that engages the hold (0.9 when this was written). The airspeed it is
    compared with is filtered as the wind is, so single low samples (11 m/s and below, 2 sigma)
    do not tip it; the law's own output goes through untouched."""
    from carrot_mav.core.guidance import Guidance, NavState
    from carrot_mav.core.strong_wind import WindHold

    rng = np.random.default_rng(7)
    hold = WindHold(k1=0.5, accel_limit_m_s2=9.81)
    law = Guidance(yaw_rate_rad_s=0.01, lateral_accel_m_s2=0.12, desired_course_rad=0.0,
                   vtp=PointNE(north_m=500.0, east_m=0.0), xtrack_m=0.0, along_track_m=0.0)
    low_samples = 0
    for k in range(2400):  # 120 s at 20 Hz
        airspeed = 12.0 + float(rng.normal(0.0, 0.5))
        low_samples += airspeed <= 11.0
        nav = NavState(position=PointNE(north_m=0.0, east_m=0.0), course_rad=0.0, ground_speed_m_s=22.0,
                       heading_rad=0.0, airspeed_m_s=airspeed, wind_m_s=(-10.0, 0.0))
        out = hold.apply(nav, law, 0.05 * k)
        assert not hold.active and out == law, (k, airspeed)
    assert low_samples > 20  # the noise did reach the samples that used to engage it
