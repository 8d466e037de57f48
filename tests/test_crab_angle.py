"""The wind triangle's crab (carrot_mav.core.wind_estimate.crab_angle), shared by the slow-wind
heading (carrot_mav.core.guidance) and the strong-wind hold (carrot_mav.core.strong_wind)."""

from __future__ import annotations

import math

import pytest

from carrot_mav.core.strong_wind import make_good_heading
from carrot_mav.core.wind_estimate import crab_angle


@pytest.mark.parametrize("course_deg", [0.0, 37.0, 135.0, -100.0])
@pytest.mark.parametrize("wind", [(0.0, 6.0), (-4.0, -9.0), (11.0, 2.0)])
def test_heading_turned_by_the_crab_makes_good_the_course(course_deg: float,
                                                          wind: tuple[float, float]) -> None:
    airspeed = 14.0
    course = math.radians(course_deg)
    across = -wind[0] * math.sin(course) + wind[1] * math.cos(course)
    crab = crab_angle(across, airspeed)
    assert crab is not None
    heading = course - crab
    ground_n = airspeed * math.cos(heading) + wind[0]
    ground_e = airspeed * math.sin(heading) + wind[1]
    # the ground velocity has no component across the course, and points along it
    assert -ground_n * math.sin(course) + ground_e * math.cos(course) == pytest.approx(0.0, abs=1e-9)
    assert ground_n * math.cos(course) + ground_e * math.sin(course) > 0.0
    solved = make_good_heading(course, wind[0], wind[1], airspeed)
    assert solved is not None
    assert math.cos(solved[0] - heading) == pytest.approx(1.0, abs=1e-12)
    assert solved[1] == pytest.approx(math.hypot(ground_n, ground_e), rel=1e-9)


def test_no_crab_beyond_the_airspeed_or_without_one() -> None:
    assert crab_angle(12.5, 12.0) is None
    assert crab_angle(-12.5, 12.0) is None
    assert crab_angle(1.0, 0.0) is None
    assert crab_angle(12.0, 12.0) == pytest.approx(math.pi / 2)
    assert crab_angle(-6.0, 12.0) == pytest.approx(-math.pi / 6)
