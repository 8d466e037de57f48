"""A whole mission end to end over loopback UDP (issue 10, items 2, 3 and 6): take-off, a
camera survey, a servo drop and a landing, against both personalities of the fake vehicle.

``carrot-mav fly --take-control`` (a real subprocess) meets ``python -m sitl --on-ground``
(a real subprocess) at rest on the runway, disarmed. A pymavlink ground station on the
vehicle's other link is the pilot (it arms the aircraft) and the observer: it records
CAMERA_FEEDBACK, SERVO_OUTPUT_RAW and the positions. The mission
(tests/data/lifecycle/survey_land.waypoints): NAV_TAKEOFF to 60 m (on the runway
heading, north); survey line 1 (700, -200) -> (1300, -200) with DO_SET_CAM_TRIGG_DIST 50 m
before it; a cross-over to (1300, 0); survey line 2 back to (700, 0); the camera off; a
drop point (700, 500) with DO_SET_SERVO 10 -> 1900 after it; (0, 800); DO_LAND_START; the
approach point (-1200, 0) at 40 m; NAV_LAND at home.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import numpy as np
import pytest

from carrot_mav.core.geo import GeoPoint, geodetic_to_ne
from carrot_mav.files.flightlog import read_flight_log
from tests.sitl_helpers import AUTO, ROOT, M, running_sitl
from tests.udp_proxy import free_udp_port

MISSION = ROOT / "tests" / "data" / "lifecycle" / "survey_land.waypoints"
HOME = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
SURVEY = [((700.0, -200.0), (1300.0, -200.0)), ((1300.0, 0.0), (700.0, 0.0))]
CROSS_OVER = ((1300.0, -200.0), (1300.0, 0.0))
SPACING_M = 50.0
DROP_POINT, DROP_ITEM, NEXT_ITEM = (700.0, 500.0), 8, 10
APPROACH, LAND_POINT = (-1200.0, 0.0), (0.0, 0.0)


def _local(lat_e7: int, lon_e7: int) -> tuple[float, float]:
    north, east = geodetic_to_ne(lat_e7 * 1e-7, lon_e7 * 1e-7, HOME)
    return float(north), float(east)


def _to_segment(p, a, b) -> tuple[float, float]:
    """(distance from p to segment a-b, position along it from a) [m]."""
    dn, de = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dn, de)
    along = ((p[0] - a[0]) * dn + (p[1] - a[1]) * de) / length
    clipped = min(max(along, 0.0), length)
    return math.hypot(p[0] - (a[0] + dn * clipped / length), p[1] - (a[1] + de * clipped / length)), along


def _fly_whole_mission(personality: str, out_dir, mission=MISSION, in_auto=lambda m: m.custom_mode == AUTO,
                       speedup: float = 25.0) -> tuple[dict, dict]:
    """Fly ``mission`` against ``personality`` (``in_auto``: the heartbeat of its mission mode)."""
    port = free_udp_port()
    seen: dict = {"pictures": [], "servo10": [], "positions": [], "texts": [], "modes": [], "disarmed": False}
    with running_sitl("--on-ground", "--endpoint", f"udpout:127.0.0.1:{port}", personality=personality,
                      speedup=speedup, duration_s=1500.0) as (gcs, _):
        fly = subprocess.Popen(
            [sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect", f"udpin:127.0.0.1:{port}",
             "--mission", str(mission), "--upload", "--take-control", "--max-flight-s", "200", "--out",
             str(out_dir), "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
        try:
            gcs.set_rate(M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, 10.0)
            gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10.0)
            gcs.wait("HEARTBEAT", in_auto, timeout_s=60.0)  # the companion started AUTO
            assert gcs.command_long(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED  # the pilot arms
            _observe(gcs, seen, timeout_s=120.0)
            out, err = fly.communicate(timeout=60)
        finally:
            if fly.poll() is None:
                fly.kill()
                fly.communicate(timeout=10)
    lines = out.strip().splitlines()
    assert fly.returncode == 0 and len(lines) == 1, err[-4000:]
    return json.loads(lines[0]), seen


def _observe(gcs, seen: dict, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = gcs.recv(0.2)
        if msg is None:
            continue
        kind = msg.get_type()
        if kind == "CAMERA_FEEDBACK":
            seen["pictures"].append(_local(msg.lat, msg.lng))
        elif kind == "SERVO_OUTPUT_RAW":
            seen["servo10"].append((msg.time_usec / 1e6, msg.servo10_raw))
        elif kind == "GLOBAL_POSITION_INT":
            seen["positions"].append((msg.time_boot_ms / 1000.0, *_local(msg.lat, msg.lon), msg.relative_alt / 1000.0))
        elif kind == "STATUSTEXT":
            seen["texts"].append(msg.text)
        elif kind == "HEARTBEAT" and msg.get_srcSystem() == 1:
            if not seen["modes"] or seen["modes"][-1][1] != msg.custom_mode:
                seen["modes"].append((gcs.sim_time_s, msg.custom_mode))
            if "Touchdown" in seen["texts"] and not msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED:
                seen["disarmed"] = True
                return
    raise AssertionError(f"the aircraft did not land and disarm; it said {seen['texts'][-8:]}")


@pytest.mark.parametrize("personality", ["generic", "arduplane"])
def test_a_survey_and_land_mission_is_flown_end_to_end(personality, tmp_path):
    """Given the aircraft on the runway, when the companion flies the survey-and-land mission,
    then the autopilot takes off in AUTO and the companion takes GUIDED above the safe height;
    pictures are taken along both survey lines every 50 m; the servo moves once item 8 is
    reached; at DO_LAND_START the aircraft is handed to AUTO (stop_reason "handed-over"),
    and the fake aircraft lands on the approach's last leg, within a third of its length
    of the land point, and disarms."""
    summary, seen = _fly_whole_mission(personality, tmp_path)
    assert summary["completed"] is True and summary["stop_reason"] == "handed-over"
    assert summary["handed_over"] == {"seq": 11, "command": "DO_LAND_START", "reason": "landing", "mode": "AUTO"}
    assert [(c["seq"], c["command"], c["result"]) for c in summary["commands"]] == [
        (3, "DO_SET_CAM_TRIGG_DIST", "ACCEPTED"), (7, "DO_SET_CAM_TRIGG_DIST", "ACCEPTED"),
        (9, "DO_SET_SERVO", "ACCEPTED")]
    assert summary["waypoints_reached"] == [2, 4, 5, 6, 8, 10]
    log = read_flight_log(tmp_path / "flight.csv")
    assert np.min(log["alt_m"]) >= 30.0 - 1.0  # GUIDED only once above the safe height
    _check_pictures(seen["pictures"])
    _check_servo(seen, log)
    _check_landing(seen)


def _check_pictures(pictures: list[tuple[float, float]]) -> None:
    path = [*SURVEY[:1], CROSS_OVER, *SURVEY[1:]]
    off_path = [p for p in pictures if min(_to_segment(p, a, b)[0] for a, b in path) >= 40.0]
    assert not off_path, (off_path, pictures)
    for a, b in SURVEY:
        on_line = [p for p in pictures if _to_segment(p, a, b)[0] < 10.0 and 60.0 < _to_segment(p, a, b)[1] < 540.0]
        along = sorted(_to_segment(p, a, b)[1] for p in on_line)
        assert len(along) >= 9, (a, b, along)
        gaps = np.diff(along)
        assert np.all(np.abs(gaps - SPACING_M) < 3.0), gaps


def _check_servo(seen: dict, log) -> None:
    moved = [t for t, pwm in seen["servo10"] if pwm == 1900]
    assert moved and all(pwm == 1500 for t, pwm in seen["servo10"] if t < moved[0] - 0.2)
    leg_begins = float(log["time_s"][np.flatnonzero(log["item_seq"] == NEXT_ITEM)[0]])  # item 8 reached
    assert leg_begins - 0.1 <= moved[0] <= leg_begins + 1.5, (leg_begins, moved[0])
    at = min(seen["positions"], key=lambda row: abs(row[0] - moved[0]))
    assert math.hypot(at[1] - DROP_POINT[0], at[2] - DROP_POINT[1]) < 120.0, at


def _check_landing(seen: dict) -> None:
    assert "Landing approach" in seen["texts"] and "Touchdown" in seen["texts"] and seen["disarmed"]
    airborne = next(i for i, row in enumerate(seen["positions"]) if row[3] > 10.0)  # not the take-off roll
    touchdown = next(row for row in seen["positions"][airborne:] if row[3] <= 0.05)
    _, along = _to_segment(touchdown[1:3], APPROACH, LAND_POINT)
    last_leg_m = math.hypot(LAND_POINT[0] - APPROACH[0], LAND_POINT[1] - APPROACH[1])
    assert abs(along - last_leg_m) < last_leg_m / 3.0, (touchdown, along)  # near the land point
    assert abs(touchdown[2] - APPROACH[1]) < 10.0, touchdown  # on the approach line (due north along east 0)
