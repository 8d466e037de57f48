"""The plausibility gate and the vehicle clock (carrot_mav.core.plausibility, vehicle_clock),
fed the attacks of issue 11 directly: wild positions, velocities, airspeeds, attitudes,
homes and boot times."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import pytest

from carrot_mav.core.geo import GeoPoint, ne_to_geodetic
from carrot_mav.core.plausibility import PlausibilityLimits, TelemetryGate
from carrot_mav.core.vehicle_clock import Tick, VehicleClock

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)


@dataclass(frozen=True)
class Pos:
    lat_deg: float
    lon_deg: float
    vn_m_s: float
    ve_m_s: float
    vd_m_s: float
    time_boot_s: float


@dataclass(frozen=True)
class Att:
    roll_rad: float = 0.1
    pitch_rad: float = 0.05
    yaw_rad: float = 1.0
    rollspeed_rad_s: float = 0.0
    pitchspeed_rad_s: float = 0.0
    yawspeed_rad_s: float = 0.1


def pos_at(north_m: float, time_s: float, *, east_m: float = 0.0, vn: float = 20.0) -> Pos:
    lat, lon = ne_to_geodetic(north_m, east_m, HOME)
    return Pos(float(lat), float(lon), vn, 0.0, 0.0, time_s)


def flight(gate: TelemetryGate, seconds: float, *, start_s: float = 10.0, rate_hz: float = 20.0,
           wall0: float = 100.0):
    """Feed a straight 20 m/s flight in real time; the verdicts."""
    out = []
    for i in range(int(seconds * rate_hz)):
        t = start_s + i / rate_hz
        out.append(gate.position(pos_at(20.0 * (t - start_s), t), wall0 + i / rate_hz))
    return out


def test_given_a_straight_flight_then_every_position_after_the_first_is_accepted():
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    verdicts = flight(gate, 5.0)
    assert verdicts[0].kind == "unconfirmed" and all(v.accepted for v in verdicts[1:])
    assert not gate.rejected


def test_given_one_position_905_km_away_then_it_is_refused_and_the_next_true_one_accepted():
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    flight(gate, 2.0)
    wild = gate.position(pos_at(905_000.0, 12.0), 102.0)
    true = gate.position(pos_at(41.0, 12.05), 102.05)
    assert not wild.accepted and wild.kind == "position_jump"
    assert true.accepted and gate.rejected == {"position_jump": 1}


def test_given_a_wild_first_sample_then_the_second_true_one_does_not_confirm_it():
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    assert not gate.position(pos_at(1_000_000.0, 10.0), 100.0).accepted
    assert not gate.position(pos_at(0.0, 10.05), 100.05).accepted  # disagrees: becomes the candidate
    assert gate.position(pos_at(1.0, 10.1), 100.1).accepted
    assert gate.rejected == {"position_jump": 1}


@pytest.mark.parametrize(("field", "value"), [("vn_m_s", 327.0), ("ve_m_s", -327.0), ("vd_m_s", 300.0),
                                              ("vn_m_s", math.nan)])
def test_given_an_impossible_velocity_then_the_sample_is_refused(field, value):
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    flight(gate, 1.0)
    verdict = gate.position(replace(pos_at(20.0, 11.0), **{field: value}), 101.0)
    assert not verdict.accepted and gate.rejected == {"velocity": 1}


def test_given_a_position_at_0_0_then_it_is_refused_unless_home_is_there():
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    assert gate.position(Pos(0.0, 0.0, 0.0, 0.0, 0.0, 1.0), 1.0).kind == "position_range"
    gate.set_home(GeoPoint(lat_deg=0.001, lon_deg=0.001, alt_m=0.0))
    gate.position(Pos(0.0, 0.0, 0.0, 0.0, 0.0, 1.1), 1.1)
    assert gate.position(Pos(0.0, 0.0, 0.0, 0.0, 0.0, 1.2), 1.2).accepted


def test_given_a_home_at_0_0_then_it_is_not_a_home():
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    assert not gate.home(GeoPoint(lat_deg=0.0, lon_deg=0.0, alt_m=0.0))
    assert gate.home(HOME)
    assert gate.rejected == {"home": 1}


@pytest.mark.parametrize("airspeed", [3e38, -1.0, math.inf, math.nan, 101.0])
def test_given_an_impossible_airspeed_then_it_is_refused(airspeed):
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    assert not gate.airspeed(airspeed) and gate.rejected == {"airspeed": 1}
    assert gate.airspeed(22.0)


@pytest.mark.parametrize("bad", [{"roll_rad": 4.0}, {"pitch_rad": 2.0}, {"yaw_rad": 7.0}, {"yawspeed_rad_s": 1e9},
                                 {"roll_rad": math.nan}])
def test_given_an_impossible_attitude_then_it_is_refused(bad):
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    assert gate.attitude(Att())
    assert not gate.attitude(Att(**bad)) and gate.rejected == {"attitude": 1}


def test_given_a_boot_time_3000_s_ahead_once_then_it_is_a_time_jump_not_a_restart_nor_flight_time():
    gate = TelemetryGate(PlausibilityLimits(max_speed_m_s=100.0))
    flight(gate, 2.0)
    jumped = gate.position(pos_at(40.0, 3012.0), 102.0)
    after = [gate.position(pos_at(20.0 * (t - 10.0), t), 100.0 + (t - 10.0)) for t in (12.05, 12.1, 12.15)]
    assert jumped.kind == "time_jump" and not jumped.accepted
    assert all(v.accepted for v in after) and after[-1].time_s == pytest.approx(12.15)
    assert gate.clock.restarts == 0 and gate.rejected == {"time_jump": 1}


def test_given_the_boot_time_starts_again_then_it_is_a_restart_once_confirmed():
    clock = VehicleClock()
    for i in range(100):
        assert clock.observe(3000.0 + 0.05 * i, 10.0 + 0.05 * i) is Tick.NEW
    assert clock.observe(0.5, 25.0) is Tick.PENDING
    assert clock.observe(0.55, 25.05) is Tick.RESTART
    assert clock.restarts == 1 and clock.continuous_s(0.55) == pytest.approx(3004.95 + 0.55)


def test_given_one_small_boot_time_in_a_steady_stream_then_it_is_no_restart():
    clock = VehicleClock()
    for i in range(100):
        clock.observe(3000.0 + 0.05 * i, 10.0 + 0.05 * i)
    assert clock.observe(0.5, 15.0) is Tick.PENDING
    assert clock.observe(3005.0, 15.0) is Tick.NEW
    assert clock.observe(0.6, 15.05) is Tick.PENDING
    assert clock.observe(3005.05, 15.05) is Tick.NEW and clock.restarts == 0


def test_given_a_clock_that_really_moved_on_then_the_jump_becomes_the_time_base_not_flight_time():
    clock = VehicleClock()
    for i in range(10):
        clock.observe(100.0 + 0.05 * i, 10.0 + 0.05 * i)
    ticks = [clock.observe(5000.0 + 0.05 * i, 10.5 + 0.05 * i) for i in range(25)]
    assert ticks[:19] == [Tick.JUMP] * 19 and set(ticks[19:]) == {Tick.NEW}
    assert clock.continuous_s(5000.0 + 0.05 * 24) == pytest.approx(100.45 + 0.05 * 5, abs=0.06)


def test_given_a_sample_that_sat_in_a_buffer_then_its_lag_by_the_vehicle_clock_shows_it():
    clock = VehicleClock()
    for i in range(40):
        clock.observe(10.0 + 0.05 * i, 100.0 + 0.05 * i)
    # generated just after the last, read 3 wall seconds later
    clock.observe(12.0, 104.95)
    assert clock.lag_s(12.0, 104.95) == pytest.approx(2.95)
    clock.observe(15.0, 105.0)
    assert clock.lag_s(15.0, 105.0) == pytest.approx(0.0)


def test_given_a_sped_up_vehicle_then_fresh_samples_never_lag():
    clock = VehicleClock()
    for i in range(400):
        boot, wall = 1.0 + 0.05 * i, 100.0 + 0.05 * i / 40.0  # speed-up 40
        assert clock.observe(boot, wall) is Tick.NEW
        assert clock.lag_s(boot, wall) == 0.0


def test_given_a_mission_count_or_checksum_changing_or_an_upload_by_someone_else_then_the_watch_says_so():
    from carrot_mav.core.mission_watch import MissionWatch

    watch = MissionWatch()
    watch.expect(foreign_acks=0)
    assert not watch.observe(total=6, mission_id=None, foreign_acks=0)
    assert not watch.observe(total=6, mission_id=None, foreign_acks=0)
    assert watch.observe(total=3, mission_id=None, foreign_acks=0)
    watch.expect(foreign_acks=0)
    assert not watch.observe(total=3, mission_id=77, foreign_acks=0)
    assert watch.observe(total=3, mission_id=78, foreign_acks=0)
    assert watch.observe(total=None, mission_id=None, foreign_acks=1) and watch.changes == 3
