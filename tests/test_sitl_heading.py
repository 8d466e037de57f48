"""The ``arduplane`` personality's GUIDED_CHANGE_HEADING hold weaves as a real ArduPlane was
measured to (AUTOPILOTS.md) when a path-following law re-sends its desired course every
step, unshaped: in process, the vehicle driven by the carrot law's desired course."""

from __future__ import annotations

import math

import numpy as np
import pytest

from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.guidance import NavState, follow_line
from carrot_mav.core.modes import ArduPlaneMode
from carrot_mav.core.shapes import Line
from carrot_mav.files.config import load_config
from sitl.params import ParamStore, Tuning
from sitl.personality import personality
from sitl.vehicle import Vehicle
from sitl.vehicle_values import HeadingHold
from tests.heading_weave import weave

HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
STEPS_PER_COMMAND = 3  # 0.06 s of physics per command: about the companion's 20 Hz


def _fly_unshaped(name: str, offset_m: float, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Cross-track [m] over time [s] of the vehicle holding, re-sent every step, the course the
    carrot law asks for on a northbound line ``offset_m`` to the right of the start."""
    pers = personality(name)
    vehicle = Vehicle(home=HOME, personality=pers,
                      tuning=Tuning.from_params(ParamStore({"SIM_TURN_EFF": pers.turn_efficiency})))
    assert vehicle.set_mode(ArduPlaneMode.GUIDED)
    gains = load_config(None).gains
    line = Line(start=PointNE(north_m=0.0, east_m=offset_m), end=PointNE(north_m=5000.0, east_m=offset_m))
    times, errors = [], []
    for _ in range(int(seconds / (STEPS_PER_COMMAND * 0.02))):
        vn, ve = vehicle.ground_velocity()
        s = vehicle.state
        nav = NavState(position=vehicle.position, course_rad=math.atan2(ve, vn), ground_speed_m_s=math.hypot(vn, ve),
                       heading_rad=s.heading_rad, airspeed_m_s=s.airspeed_m_s)
        g = follow_line(nav, line, gains)
        vehicle.set_heading_hold(HeadingHold(target_rad=g.desired_course_rad % (2 * math.pi), use_course=True,
                                             accel_limit_m_s2=gains.accel_limit_m_s2))
        times.append(vehicle.time_s)
        errors.append(g.xtrack_m)
        for _ in range(STEPS_PER_COMMAND):
            vehicle.step()
    return np.array(times), np.array(errors)


def test_arduplane_heading_hold_weaves_like_the_real_one_under_an_unshaped_course():
    t, e = _fly_unshaped("arduplane", 124.0, 90.0)
    w = weave(t, e)
    assert w.crossings >= 3  # measured: 3-5 per leg
    gaps = np.diff(w.crossing_times_s)
    assert np.all((gaps > 6.0) & (gaps < 11.0)), gaps  # measured: ~8.6 s
    peaks = np.abs(w.peaks_m)
    assert peaks[0] == pytest.approx(124.0, abs=2.0)
    # measured 124 -> 33 -> 11 -> 4 m after a corner (here from a parallel start: 124 -> 22 -> 9
    # -> 4 m): each swing a fifth to a half of the one before
    ratios = peaks[1:4] / peaks[:3]
    assert np.all((ratios > 0.15) & (ratios < 0.5)), w.peaks_m


def test_the_generic_heading_hold_knows_its_airframe_and_swings_less():
    t_a, e_a = _fly_unshaped("arduplane", 124.0, 60.0)
    t_g, e_g = _fly_unshaped("generic", 124.0, 60.0)
    # the generic hold banks for param3's acceleration through the turn efficiency, gain 1
    assert abs(weave(t_g, e_g).peaks_m[1]) < 0.8 * abs(weave(t_a, e_a).peaks_m[1])
