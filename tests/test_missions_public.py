"""The public corpus: mission files written by others (kept byte for byte), in the folder
named by CARROT_MAV_CONFORMANCE_DIR (.ci/run points it at ../shared/missions-public when that
exists). They load, say what their authors wrote, and survive every writer.

Each file's facts below were read off the file itself (see that folder's README). Without
the variable these tests skip; the project's own files with the same quirks are tested in
test_missions_conformance_like.py.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from carrot_mav.core.mission import Cmd, Mission
from carrot_mav.files.mission_files import load_mission
from tests.corpus import (
    assert_numbered_from_zero,
    assert_round_trips_through_every_writer,
    assert_saved_by_extension_reads_back,
    corpus_dir,
    corpus_names,
)

AP = "ardupilot/Tools/autotest"


def _path(name: str) -> Path:
    root = corpus_dir()
    assert root is not None  # the public_corpus fixture skipped otherwise
    return root / name


def _load(name: str) -> Mission:
    return load_mission(_path(name))


def _raw(name: str) -> bytes:
    return _path(name).read_bytes()


# -- per-file facts -------------------------------------------------------------------------


def check_ap1(m: Mission) -> None:
    assert len(m) == 8
    home = m.items[0]
    assert (home.lat_deg, home.lon_deg, home.alt_m) == (-35.362881, 149.165222, 582.0)
    assert home.current and home.frame == 0 and home.command == Cmd.NAV_WAYPOINT
    assert b"\n0\t1\t0\t16\t0\t0\t0\t0\t" in _raw(f"{AP}/ArduPlane_Tests/MainFlight/ap1.txt")  # integer zeros
    speed = m.items[4]
    assert speed.command == Cmd.DO_CHANGE_SPEED and speed.param2 == 13.0
    assert m.items[3].alt_m == 40.0
    assert m.items[7].command == Cmd.NAV_LAND and m.items[7].lat_deg == -35.362911


def check_circuit(m: Mission) -> None:
    assert len(m) == 8
    takeoff = m.items[1]
    assert takeoff.command == Cmd.NAV_TAKEOFF and takeoff.param1 == 15.0
    assert (takeoff.lat_deg, takeoff.lon_deg, takeoff.alt_m) == (0.0, 0.0, 80.0)
    assert [item.command for item in m.items[2:7]] == [Cmd.NAV_WAYPOINT] * 5
    assert m.items[7].command == Cmd.NAV_LAND and m.items[7].param4 == 1.0


def check_cmac_turns(m: Mission) -> None:
    assert b"\r\n" in _raw(f"{AP}/ArduPlane-Missions/CMAC-turns.txt")
    assert len(m) == 9
    loiter = m.items[3]
    assert loiter.command == Cmd.NAV_LOITER_TURNS and loiter.param1 == 2.0 and loiter.param3 == 80.0
    jump = m.items[7]
    assert jump.command == Cmd.DO_JUMP and jump.param1 == 2.0 and jump.param2 == -1.0
    assert m.items[0].current and m.items[0].alt_m == 584.400024


def check_do_change_speed(m: Mission) -> None:
    assert b"\r\n" in _raw(f"{AP}/ArduPlane_Tests/DO_CHANGE_SPEED/mission.txt")
    assert len(m) == 9
    speeds = [(item.seq, item.frame, item.param2) for item in m.items if item.command == Cmd.DO_CHANGE_SPEED]
    assert speeds == [(2, 0, 10.0), (4, 0, 20.0), (6, 0, 15.0)]


def check_loiter_to_alt(m: Mission) -> None:
    assert b"\r\n" in _raw(f"{AP}/ArduPlane_Tests/MAV_CMD_NAV_LOITER_TO_ALT/mission.txt")
    assert len(m) == 9
    assert m.items[1].command == Cmd.NAV_VTOL_TAKEOFF and m.items[8].command == Cmd.NAV_VTOL_LAND
    first, second = m.items[3], m.items[5]
    assert first.command == second.command == Cmd.NAV_LOITER_TO_ALT
    assert (first.param2, first.alt_m) == (0.0, 120.0)
    assert (second.param2, second.alt_m) == (-100.0, 50.0)
    assert m.items[4].command == Cmd.NAV_LOITER_UNLIM


def check_autoland(m: Mission) -> None:
    assert len(m) == 3
    loiter = m.items[2]
    assert loiter.command == Cmd.NAV_LOITER_TIME and loiter.frame == 10  # terrain frame kept
    assert (loiter.param1, loiter.param3, loiter.alt_m) == (20.0, 1.0, 100.0)


def check_parachute(m: Mission) -> None:
    raw = _raw(f"{AP}/ArduPlane_Tests/GCSFailsafe/plane-parachute-mission.txt")
    assert b"3\t0\t0      208\t" in raw  # spaces where a tab belongs
    assert len(m) == 4
    parachute = m.items[3]
    assert (parachute.frame, parachute.command, parachute.param1) == (0, 208, 2.0)
    assert parachute.autocontinue


def check_gripper(m: Mission) -> None:
    assert len(m) == 9
    grips = [(item.seq, item.param2) for item in m.items if item.command == 211]  # DO_GRIPPER
    assert grips == [(3, 1.0), (4, 0.0)]
    land_start = m.items[6]
    assert land_start.command == Cmd.DO_LAND_START
    assert (land_start.lat_deg, land_start.lon_deg) == (-35.364429, 149.165558)
    land = m.items[8]
    assert land.command == Cmd.NAV_LAND and (land.lat_deg, land.lon_deg) == (0.0, 0.0)


def check_dalby(m: Mission) -> None:
    assert b"\r\n" in _raw(f"{AP}/ArduPlane-Missions/Dalby-OBC2016.txt")
    assert len(m) == 35
    assert sum(item.frame == 10 for item in m.items) == 30
    assert [i.seq for i in m.items if i.command == Cmd.NAV_VTOL_TAKEOFF] == [1, 20]
    assert [i.seq for i in m.items if i.command == Cmd.NAV_VTOL_LAND] == [19, 34]
    jump = m.items[14]
    assert jump.command == Cmd.DO_JUMP and (jump.param1, jump.param2) == (9.0, 4.0)
    speeds = [(i.seq, i.param2) for i in m.items if i.command == Cmd.DO_CHANGE_SPEED]
    assert speeds == [(16, 20.0), (21, 24.0), (31, 20.0)]


def check_qgc_arduplane(m: Mission) -> None:
    assert len(m) == 11
    home = m.items[0]
    assert (home.lat_deg, home.lon_deg, home.alt_m, home.frame) == (-35.363261, 149.16523, 584.0, 0)
    assert {item.frame for item in m.items[1:]} == {0, 2, 3, 10}
    assert m.items[3].frame == 0 and m.items[3].alt_m == 784.0
    turns = m.items[4]
    # AltitudeMode 3 with a null AMSL altitude: read as 150 m above terrain
    assert turns.command == Cmd.NAV_LOITER_TURNS and (turns.frame, turns.alt_m) == (10, 150.0)
    assert (turns.param1, turns.param3, turns.param4) == (2.0, 250.0, 1.0)
    assert m.items[5].frame == 10 and m.items[5].alt_m == 100.0
    assert m.items[6].command == Cmd.NAV_LOITER_TO_ALT and m.items[6].param2 == -200.0
    speed = m.items[7]
    assert speed.command == Cmd.DO_CHANGE_SPEED and speed.params == (1.0, 18.0, -1.0, 0.0)
    assert math.isnan(m.items[2].param4)  # null param
    assert m.items[10].command == Cmd.NAV_LAND


def check_px4_mavros(m: Mission) -> None:
    assert len(m) == 6
    home = m.items[0]
    assert (home.lat_deg, home.lon_deg, home.alt_m) == (47.397742, 8.545594, 489.0)
    assert m.items[1].command == Cmd.NAV_TAKEOFF and math.isnan(m.items[1].param4)
    assert m.items[3].command == Cmd.DO_LAND_START and m.items[3].frame == 2
    loiter = m.items[4]
    assert loiter.command == Cmd.NAV_LOITER_TO_ALT and (loiter.param1, loiter.param2, loiter.alt_m) == (1.0, 50.0, 25.0)
    assert m.items[5].command == Cmd.NAV_LAND and m.items[5].param1 == 25.0


def check_px4_mavsdk(m: Mission) -> None:
    assert b"// loiter_radius = 75" in _raw("px4/test/mavsdk_tests/fw_mission.plan")
    assert len(m) == 6
    assert m.items[0].alt_m == 0.0
    loiter = m.items[4]
    assert loiter.command == Cmd.NAV_LOITER_TO_ALT
    assert (loiter.param1, loiter.param2, loiter.lat_deg, loiter.alt_m) == (75.0, 1.0, 47.39702025037069, 30.0)
    assert m.items[5].command == Cmd.NAV_LAND and m.items[5].lon_deg == 8.54532786


FACTS = {
    f"{AP}/ArduPlane_Tests/MainFlight/ap1.txt": check_ap1,
    f"{AP}/ArduPlane_Tests/Circuit/ap-circuit.txt": check_circuit,
    f"{AP}/ArduPlane-Missions/CMAC-turns.txt": check_cmac_turns,
    f"{AP}/ArduPlane_Tests/DO_CHANGE_SPEED/mission.txt": check_do_change_speed,
    f"{AP}/ArduPlane_Tests/MAV_CMD_NAV_LOITER_TO_ALT/mission.txt": check_loiter_to_alt,
    f"{AP}/ArduPlane_Tests/AutoLandMode/autoland_mission.txt": check_autoland,
    f"{AP}/ArduPlane_Tests/GCSFailsafe/plane-parachute-mission.txt": check_parachute,
    f"{AP}/ArduPlane_Tests/RangeFinder/plane-gripper-mission.txt": check_gripper,
    f"{AP}/ArduPlane-Missions/Dalby-OBC2016.txt": check_dalby,
    "qgroundcontrol/test/plans/ArduPilotSITL-ArduPlane.plan": check_qgc_arduplane,
    "px4/integrationtests/python_src/px4_it/mavros/missions/FW_mission_1.plan": check_px4_mavros,
    "px4/test/mavsdk_tests/fw_mission.plan": check_px4_mavsdk,
}


def test_every_public_file_has_its_facts_checked(public_corpus: Path) -> None:
    """Given the conformance directory, then no file in it goes unchecked."""
    assert corpus_names() == sorted(FACTS)


def test_public_file_loads_with_numbering_intact(public_mission: Path) -> None:
    mission = load_mission(public_mission)
    assert mission.source == str(public_mission)
    assert_numbered_from_zero(mission)


@pytest.mark.parametrize("name", sorted(FACTS))
def test_public_file_says_what_its_author_wrote(public_corpus: Path, name: str) -> None:
    FACTS[name](_load(name))


def test_public_file_round_trips_through_every_writer(public_mission: Path) -> None:
    """Given a public file, when written as WPL / YAML / .plan and read back, then the items are equal.

    A .plan has no ``current`` flag, so that comparison leaves it out.
    """
    assert_round_trips_through_every_writer(load_mission(public_mission))


def test_public_file_saved_by_extension_reads_back(public_mission: Path, tmp_path: Path) -> None:
    assert_saved_by_extension_reads_back(load_mission(public_mission), tmp_path)
