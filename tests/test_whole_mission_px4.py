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

import json
import math
import subprocess
import sys

import numpy as np

from carrot_mav.core.geo import ne_to_geodetic
from carrot_mav.core.modes import Px4AutoSubMode, Px4MainMode, px4_custom_mode, px4_modes
from carrot_mav.files.flightlog import read_flight_log
from tests.sitl_helpers import ROOT, M, running_sitl
from tests.test_whole_mission import HOME, _check_landing, _check_pictures, _check_servo, _fly_whole_mission, _local
from tests.udp_proxy import free_udp_port

MISSION = ROOT / "tests" / "data" / "lifecycle" / "survey_land_px4.waypoints"
AUTO_MISSION = px4_custom_mode(Px4MainMode.AUTO, Px4AutoSubMode.MISSION)
AUTO_LOITER = px4_custom_mode(Px4MainMode.AUTO, Px4AutoSubMode.LOITER)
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


def _two_waypoints(path) -> tuple[float, float]:
    """A mission of two waypoints and no landing (as a .waypoints file at ``path``); the last one (local m)."""
    rows = ["QGC WPL 110", f"0\t1\t0\t16\t0\t0\t0\t0\t{HOME.lat_deg:.7f}\t{HOME.lon_deg:.7f}\t{HOME.alt_m:.2f}\t1"]
    for seq, (north, east) in enumerate([(600.0, 0.0), (600.0, 600.0)], start=1):
        lat, lon = ne_to_geodetic(north, east, HOME)
        rows.append(f"{seq}\t0\t3\t16\t0\t0\t0\t0\t{float(lat):.7f}\t{float(lon):.7f}\t100.00\t1")
    path.write_text("\n".join(rows) + "\n")
    return 600.0, 600.0


def test_after_the_last_item_of_a_mission_without_a_landing_px4_gets_auto_loiter_at_the_last_point(tmp_path):
    """Given PX4 airborne and a mission that ends without a landing (MIS_TKO_LAND_REQ 0), when
    the companion has flown its last item, then it hands PX4 back to AUTO.MISSION at that item
    ("handed-over", reason "mission end") and sends nothing more; PX4's own AUTO.MISSION then
    ends the mission as it does: "Mission finished, loitering", AUTO.LOITER, orbiting the last
    point at its loiter radius (80 m)."""
    mission = tmp_path / "two.waypoints"
    last = _two_waypoints(mission)
    port = free_udp_port()
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", "--param", "MIS_TKO_LAND_REQ=0", personality="px4",
                      speedup=20.0, duration_s=900.0) as (gcs, _):
        done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "fly", "--connect",
                               f"udpin:127.0.0.1:{port}", "--mission", str(mission), "--upload", "--take-control",
                               "--max-flight-s", "60", "--json"], capture_output=True, text=True, timeout=120,
                              cwd=ROOT, check=False)
        while gcs.recv(0.01) is not None:  # what came during the flight (its STATUSTEXTs kept in gcs.texts)
            pass
        gcs.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5.0)
        beats = gcs.collect("HEARTBEAT", sim_s=60.0, timeout_s=30.0)
        track = [_local(m.lat, m.lon) for m in gcs.collect("GLOBAL_POSITION_INT", sim_s=60.0, timeout_s=30.0)]
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert done.returncode == 0 and summary["stop_reason"] == "handed-over", done.stderr[-3000:]
    assert summary["handed_over"] == {"seq": 2, "command": "NAV_WAYPOINT", "reason": "mission end",
                                      "mode": "AUTO.MISSION"}
    assert summary["waypoints_reached"] == [1, 2]
    assert "Mission finished, loitering" in gcs.texts
    modes = [m.custom_mode for m in beats if m.get_srcSystem() == 1]
    assert modes and set(modes) <= {AUTO_MISSION, AUTO_LOITER} and modes[-1] == AUTO_LOITER, modes
    circle = np.asarray(track[-168:])  # the last 33.6 s at 5 Hz: one turn of 80 m at 15 m/s
    centre = circle.mean(axis=0)
    radii = np.hypot(circle[:, 0] - centre[0], circle[:, 1] - centre[1])
    assert len(track) > 250 and math.hypot(centre[0] - last[0], centre[1] - last[1]) < 15.0, (centre, last)
    assert np.all(np.abs(radii - 80.0) < 15.0), radii
