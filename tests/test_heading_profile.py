"""The ``heading`` profile's shaped course, in process: ``ProfileSender`` feeding the fake
ArduPlane's GUIDED_CHANGE_HEADING hold directly (no sockets), on one line 124 m away (the
offset AUTOPILOTS.md measured the weave from). It must capture with at most one overshoot,
also when the vehicle's GUIDED_P is not the default the profile assumes."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from carrot_mav.app.profiles import GUIDED_P_RAD_PER_RAD, ProfileSender
from carrot_mav.core.follower import Sample
from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.guidance import NavState, follow_line
from carrot_mav.core.modes import ArduPlaneMode
from carrot_mav.core.shapes import Line
from carrot_mav.files.config import load_config
from sitl.params import ParamStore, Tuning
from sitl.personality import ARDUPLANE
from sitl.vehicle import Vehicle
from sitl.vehicle_values import HeadingHold
from tests.heading_weave import weave

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
STEPS_PER_COMMAND = 3  # 0.06 s of physics per command


class _VehicleLink:
    """The three link calls the heading profile makes, straight into the vehicle; a course
    command takes effect ``delay_commands`` command periods late (a slow link)."""

    def __init__(self, vehicle: Vehicle, delay_commands: int = 0) -> None:
        self.vehicle = vehicle
        self.delay_commands = delay_commands
        self.queue: list[tuple[float, float]] = []

    def change_heading(self, course_rad: float, accel_m_s2: float) -> None:
        self.queue.append((course_rad, accel_m_s2))
        if len(self.queue) > self.delay_commands:
            course, accel = self.queue.pop(0)
            self.vehicle.set_heading_hold(HeadingHold(target_rad=course % (2 * math.pi), use_course=True,
                                                      accel_limit_m_s2=accel))

    def send_altitude(self, alt_m: float) -> None:
        self.vehicle.set_alt_target(alt_m)

    def change_speed(self, speed_m_s: float) -> None:
        self.vehicle.set_guided_speed(speed_m_s)


def _fly_shaped(heading_gain: float, seconds: float = 80.0, seen=None,
                delay_commands: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Cross-track [m] over time [s] with the vehicle's GUIDED_P at ``heading_gain`` [rad/rad];
    ``seen`` is given the ProfileSender at the end."""
    pers = dataclasses.replace(ARDUPLANE, heading_gain=heading_gain)
    vehicle = Vehicle(home=HOME, personality=pers,
                      tuning=Tuning.from_params(ParamStore({"SIM_TURN_EFF": pers.turn_efficiency})))
    assert vehicle.set_mode(ArduPlaneMode.GUIDED)
    config = load_config(None)
    gains = config.gains
    sender = ProfileSender("heading", _VehicleLink(vehicle, delay_commands), bank_limit_rad=gains.bank_limit_rad,
                           accel_limit_m_s2=gains.accel_limit_m_s2,
                           turn_rate_gain=config.companion.turn_rate_gain,
                           trim_limit=config.companion.turn_trim_limit)
    line = Line(start=PointNE(north_m=0.0, east_m=124.0), end=PointNE(north_m=5000.0, east_m=124.0))
    times, errors = [], []
    for _ in range(int(seconds / (STEPS_PER_COMMAND * 0.02))):
        vn, ve = vehicle.ground_velocity()
        s = vehicle.state
        course, speed = math.atan2(ve, vn), math.hypot(vn, ve)
        nav = NavState(position=vehicle.position, course_rad=course, ground_speed_m_s=speed,
                       heading_rad=s.heading_rad, airspeed_m_s=s.airspeed_m_s)
        g = follow_line(nav, line, gains)
        sample = Sample(time_s=vehicle.time_s, position=vehicle.position, alt_m=s.alt_m, course_rad=course,
                        ground_speed_m_s=speed, heading_rad=s.heading_rad, airspeed_m_s=s.airspeed_m_s,
                        roll_rad=s.bank_rad)
        sender.send(sample, SimpleNamespace(guidance=g, alt_m=100.0, speed_m_s=None))
        times.append(vehicle.time_s)
        errors.append(g.xtrack_m)
        for _ in range(STEPS_PER_COMMAND):
            vehicle.step()
    if seen is not None:
        seen(sender)
    return np.array(times), np.array(errors)


@pytest.mark.parametrize("gain_factor", [0.4, 1.0, 2.5])
def test_the_shaped_course_captures_with_at_most_one_overshoot(gain_factor):
    t, e = _fly_shaped(gain_factor * GUIDED_P_RAD_PER_RAD)
    w = weave(t, e)
    assert w.crossings <= 1, w.peaks_m
    if w.crossings:
        assert abs(w.peaks_m[1]) < 5.0  # bank output on a real ArduPlane: one overshoot of at most 9 m
    assert np.sqrt(np.mean(e[t > 50.0] ** 2)) < 1.0


@pytest.mark.parametrize("gain_factor", [0.4, 2.5])
def test_a_guided_p_other_than_the_default_is_learnt_from_the_roll(gain_factor):
    sender = None

    def keep(s):
        nonlocal sender
        sender = s

    _fly_shaped(gain_factor * GUIDED_P_RAD_PER_RAD, seconds=20.0, seen=keep)
    assert sender.heading_gain.ratio == pytest.approx(gain_factor, rel=0.1)


def test_a_link_delay_of_0_3_s_does_not_bring_the_weave_back():
    t, e = _fly_shaped(GUIDED_P_RAD_PER_RAD, delay_commands=5)  # 5 x 0.06 s
    assert weave(t, e).crossings <= 1
