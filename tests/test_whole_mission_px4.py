"""The survey-and-land mission end to end over loopback UDP against the ``px4`` personality
(issue 10, items 2 and 6, for PX4): the take-off in AUTO.MISSION, OFFBOARD only above the
safe height, the pictures and the servo drop executed in place, the landing handed back to
AUTO.MISSION at DO_LAND_START, touchdown and disarm.

The mission is tests/data/lifecycle/survey_land_px4.waypoints: the ArduPlane test's
mission (tests/test_whole_mission.py) as PX4 takes it: the DO items in MAV_FRAME_MISSION
(PX4 refuses them in a global frame) and the NAV_TAKEOFF with a position (PX4 climbs out on
the line toward it: 500 m north of home, on the runway heading). PX4 numbers items from the
first mission item; the summary keeps the file's numbering (home = 0).
"""

from __future__ import annotations

import numpy as np

from carrot_mav.core.modes import Px4AutoSubMode, Px4MainMode, px4_custom_mode, px4_modes
from carrot_mav.files.flightlog import read_flight_log
from tests.sitl_helpers import ROOT
from tests.test_whole_mission import _check_landing, _check_pictures, _check_servo, _fly_whole_mission

MISSION = ROOT / "tests" / "data" / "lifecycle" / "survey_land_px4.waypoints"
AUTO_MISSION = px4_custom_mode(Px4MainMode.AUTO, Px4AutoSubMode.MISSION)
SAFE_ALT_M = 30.0  # companion.takeoff_safe_alt_m's default
SPEEDUP = 10.0
"""The companion streams setpoints for 1.5 wall seconds before it asks for OFFBOARD: 15 s of
the vehicle's time here (at 25x, 37 s: AUTO.MISSION would reach the first survey point first)."""


def _offboard(custom_mode: int) -> bool:
    return px4_modes(custom_mode)[0] == Px4MainMode.OFFBOARD


def test_a_survey_and_land_mission_is_flown_end_to_end_on_px4(tmp_path):
    """Given a PX4 fixed-wing on the runway, disarmed, when the companion flies the
    survey-and-land mission, then PX4 takes off in AUTO.MISSION (the pilot arms it), the
    companion takes OFFBOARD only once the take-off item is done and above the safe height;
    pictures are taken along both survey lines every 50 m and the servo moves once item 8 is
    reached; at DO_LAND_START the aircraft goes back to AUTO.MISSION ("handed-over"), and PX4
    lands on the approach's last leg within a third of its length of the land point, and disarms."""
    summary, seen = _fly_whole_mission("px4", tmp_path, MISSION, lambda m: m.custom_mode == AUTO_MISSION,
                                       speedup=SPEEDUP)
    assert summary["completed"] is True and summary["stop_reason"] == "handed-over"
    assert summary["profile"] == "course"
    assert summary["handed_over"] == {"seq": 11, "command": "DO_LAND_START", "reason": "landing",
                                      "mode": "AUTO.MISSION"}
    assert [(c["seq"], c["command"], c["result"]) for c in summary["commands"]] == [
        (3, "DO_SET_CAM_TRIGG_DIST", "ACCEPTED"), (7, "DO_SET_CAM_TRIGG_DIST", "ACCEPTED"),
        (9, "DO_SET_SERVO", "ACCEPTED")]
    assert summary["waypoints_reached"] == [2, 4, 5, 6, 8, 10]
    _check_modes(seen)
    log = read_flight_log(tmp_path / "flight.csv")
    assert np.min(log["alt_m"]) >= SAFE_ALT_M - 1.0  # OFFBOARD only once above the safe height
    _check_pictures(seen["pictures"])
    _check_servo(seen, log)
    _check_landing(seen)


def _check_modes(seen: dict) -> None:
    """AUTO.MISSION for the take-off, then OFFBOARD (entered above the safe height, after the
    take-off item was done), then AUTO.MISSION again for the landing, and nothing else."""
    modes = [mode for _, mode in seen["modes"]]
    first_auto = modes.index(AUTO_MISSION)
    assert [_offboard(m) or m for m in modes[first_auto:]] == [AUTO_MISSION, True, AUTO_MISSION], seen["modes"]
    entered_s = next(t for t, mode in seen["modes"] if _offboard(mode))
    at = min(seen["positions"], key=lambda row: abs(row[0] - entered_s))
    assert at[3] >= SAFE_ALT_M, at
    takeoff_done = [text for text in seen["texts"] if text in ("Takeoff complete", "Reached waypoint #0")]
    assert takeoff_done == ["Takeoff complete", "Reached waypoint #0"], seen["texts"][:12]  # item 1 = PX4's 0
