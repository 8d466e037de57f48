"""Corners the adaptive law plans at the speed the turn is really flown at, on the model as the grid
flies it (carrot_mav.core.corner_turns.slowing_m_s and the short-line cap's radius in
carrot_mav.core.switching)."""

from __future__ import annotations

from pathlib import Path

from carrot_mav.core.corner_turns import SLOWING_SHARE, slowing_m_s
from carrot_mav.core.leg import Leg
from carrot_mav.lab.grid import Cell
from tests.grid_cells import fly_clean

REVERSAL = """\
# A 162-degree reversal just after a DO_CHANGE_SPEED from cruise to 10 m/s (the geometry of ArduPilot's
# DO_CHANGE_SPEED test mission, grid cell 192).
origin: {lat_deg: -35.363262, lon_deg: 149.165237, alt_m: 584.0}
start: {north_m: 0.0, east_m: 0.0, course_deg: 121.6}
items:
  - {command: NAV_WAYPOINT, north_m: -409.0, east_m: 666.0, alt_m: 50.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 10}
  - {command: NAV_WAYPOINT, north_m: 197.0, east_m: 140.0, alt_m: 50.0}
  - {command: DO_CHANGE_SPEED, speed_m_s: 20}
  - {command: NAV_WAYPOINT, north_m: 35.0, east_m: -274.0, alt_m: 50.0}
"""

CIRCUIT = """\
# A circuit's turn from a headwind leg onto a 146 m line into a tailwind (the corners of ArduPilot's
# ap-circuit mission, grid cell 163).
origin: {lat_deg: -35.363262, lon_deg: 149.165237, alt_m: 584.0}
start: {north_m: -650.0, east_m: -876.0, course_deg: 83.0}
items:
  - {command: NAV_WAYPOINT, north_m: -539.0, east_m: 74.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: -394.0, east_m: 58.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 39.0, east_m: -1.0, alt_m: 100.0}
"""


def _mission(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _fly_to_completion(tmp_path: Path, name: str, text: str, *, index: int, **conditions: float) -> dict:
    """Fly the grid cell ``index`` (its seed too) on the mission ``text``; the record, after checking
    that carrot completed it, reaching every waypoint, without diverging."""
    cell = Cell(index=index, suite="bench", mission=_mission(tmp_path, name, text), seed=index, **conditions)
    record = fly_clean(cell)
    return record


def test_a_reversal_after_a_slow_down_is_planned_at_the_new_speed_not_turned_half_a_leg_early(tmp_path):
    """At 27.6 m/s the 162-degree corner wants more anticipation than the cap (half the 782 m line), so
    the turn began 390 m early; but the aircraft slows toward 10 m/s in the turn (radius 14 m there,
    103 m at 27.6 m/s). Planned at the old speed the legs were 1.47 x L1's path RMS; at the mean of the
    two speeds 0.34."""
    record = _fly_to_completion(tmp_path, "reversal.yaml", REVERSAL, index=192, airspeed_m_s=27.57,
                                bank_deg=36.78, tau_s=0.337, efficiency=0.977, wind_m_s=0.13, wind_from_deg=90.0)
    assert record["l1_missed"] == 0
    assert record["law_path_rms_legs_m"] <= record["l1_path_rms_legs_m"]


def test_a_turn_into_a_tailwind_before_a_short_line_reaches_the_waypoint_at_its_end(tmp_path):
    """32 m/s in 14.4 m/s from the south-east: 21 m/s of ground speed on the leg into the wind, so the
    turn's radius at the ground speed (55 m) called the 146 m line long enough to fly as a line, and
    the turn begun at the plain cap swung 60 m past the line's end (waypoint 2 skipped). The air circle
    (128 m) says the line is shorter than the turn's diameter: the cap is raised, the waypoint reached."""
    record = _fly_to_completion(tmp_path, "circuit.yaml", CIRCUIT, index=163, airspeed_m_s=32.30,
                                bank_deg=41.66, tau_s=0.878, efficiency=0.917, wind_m_s=14.39, wind_from_deg=135.0)
    assert record["law_path_rms_m"] <= record["l1_path_rms_m"]


def test_the_turn_is_planned_slower_only_when_the_next_leg_is_slower():
    def leg(speed: float | None) -> Leg:
        return Leg(index=0, kind="line", item_seq=1, alt_m=100.0, speed_m_s=speed)

    assert slowing_m_s(leg(None), leg(10.0), 27.0) == SLOWING_SHARE * 17.0
    assert slowing_m_s(leg(20.0), leg(15.0), 27.0) == SLOWING_SHARE * 5.0
    assert 0.0 < SLOWING_SHARE <= 1.0
    assert slowing_m_s(leg(10.0), leg(20.0), 27.0) == 0.0
    assert slowing_m_s(leg(None), leg(None), 27.0) == 0.0
