"""The project's own mission files with real-world quirks (tests/data/conformance-like):
they load, say what their author wrote, and survive every writer.

Each file copies the structure of a kind of file that ground stations and autopilot test
suites write (its README says which), with its own places and numbers: CRLF line ends,
spaces where tabs belong, integer zeros, Mission Planner's command-0 home row, ``#`` and
blank lines, ``//`` comments and tab indentation in a .plan, DO_JUMP (also forever),
every loiter, frames 0/2/3/10, RTL, VTOL items. The facts below were read off the files.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from carrot_mav.core.mission import Cmd, Mission
from carrot_mav.files.mission_files import load_mission
from tests.corpus import (
    CONFORMANCE_LIKE,
    assert_numbered_from_zero,
    assert_round_trips_through_every_writer,
    assert_saved_by_extension_reads_back,
    own_files,
    own_name,
)

AP = "ardupilot"


def _raw(name: str) -> bytes:
    return (CONFORMANCE_LIKE / name).read_bytes()


# -- per-file facts -------------------------------------------------------------------------


def check_home_integer_zeros(m: Mission) -> None:
    assert len(m) == 9
    home = m.items[0]
    assert (home.lat_deg, home.lon_deg, home.alt_m) == (-33.8045, 150.9312, 112.0)
    assert home.current and home.frame == 0 and home.command == Cmd.NAV_WAYPOINT
    assert b"\n0\t1\t0\t16\t0\t0\t0\t0\t" in _raw(f"{AP}/home_integer_zeros.txt")  # integer zeros
    speed = m.items[4]
    assert speed.command == Cmd.DO_CHANGE_SPEED and speed.param2 == 16.0 and speed.frame == 3
    assert m.items[3].alt_m == 35.0
    assert m.items[8].command == Cmd.NAV_LAND and m.items[8].lat_deg == -33.804392


def check_takeoff_at_origin_circuit(m: Mission) -> None:
    assert len(m) == 8
    takeoff = m.items[1]
    assert takeoff.command == Cmd.NAV_TAKEOFF and takeoff.param1 == 12.0
    assert (takeoff.lat_deg, takeoff.lon_deg, takeoff.alt_m) == (0.0, 0.0, 70.0)
    assert [item.command for item in m.items[2:7]] == [Cmd.NAV_WAYPOINT] * 5
    assert m.items[7].command == Cmd.NAV_LAND and m.items[7].param4 == 1.0


def check_turns_then_jump_forever(m: Mission) -> None:
    assert b"\r\n" in _raw(f"{AP}/turns_then_jump_forever.txt")
    assert len(m) == 9
    loiter = m.items[3]
    assert loiter.command == Cmd.NAV_LOITER_TURNS and loiter.param1 == 3.0 and loiter.param3 == 60.0
    jump = m.items[7]
    assert jump.command == Cmd.DO_JUMP and jump.param1 == 2.0 and jump.param2 == -1.0
    assert m.items[0].current and m.items[0].alt_m == 137.25


def check_speed_steps(m: Mission) -> None:
    assert b"\r\n" in _raw(f"{AP}/speed_steps.txt")
    assert len(m) == 9
    speeds = [(item.seq, item.frame, item.param2) for item in m.items if item.command == Cmd.DO_CHANGE_SPEED]
    assert speeds == [(2, 0, 12.0), (4, 0, 18.0), (6, 0, 14.0)]


def check_vtol_loiter_to_alt(m: Mission) -> None:
    assert b"\r\n" in _raw(f"{AP}/vtol_loiter_to_alt.txt")
    assert len(m) == 9
    assert m.items[1].command == Cmd.NAV_VTOL_TAKEOFF and m.items[8].command == Cmd.NAV_VTOL_LAND
    first, second = m.items[3], m.items[5]
    assert first.command == second.command == Cmd.NAV_LOITER_TO_ALT
    assert (first.param2, first.alt_m) == (0.0, 110.0)
    assert (second.param2, second.alt_m) == (-90.0, 45.0)
    assert m.items[4].command == Cmd.NAV_LOITER_UNLIM


def check_terrain_loiter_time(m: Mission) -> None:
    assert len(m) == 3
    assert m.items[1].command == Cmd.NAV_TAKEOFF and not m.items[1].has_position
    loiter = m.items[2]
    assert loiter.command == Cmd.NAV_LOITER_TIME and loiter.frame == 10  # terrain frame kept
    assert (loiter.param1, loiter.param3, loiter.alt_m) == (25.0, 1.0, 120.0)


def check_spaces_for_tabs_parachute(m: Mission) -> None:
    raw = _raw(f"{AP}/spaces_for_tabs_parachute.txt")
    assert b"3\t0\t0    208\t" in raw and b"\t   0.000000\t" in raw  # spaces where a tab belongs
    assert len(m) == 4
    parachute = m.items[3]
    assert (parachute.frame, parachute.command, parachute.param1) == (0, 208, 2.0)
    assert parachute.autocontinue


def check_gripper_land_start(m: Mission) -> None:
    assert len(m) == 9
    grips = [(item.seq, item.param2) for item in m.items if item.command == 211]  # DO_GRIPPER
    assert grips == [(3, 1.0), (4, 0.0)]
    land_start = m.items[6]
    assert land_start.command == Cmd.DO_LAND_START
    assert (land_start.lat_deg, land_start.lon_deg) == (-27.472146, 153.024796)
    land = m.items[8]
    assert land.command == Cmd.NAV_LAND and (land.lat_deg, land.lon_deg) == (0.0, 0.0)


def check_terrain_two_vtol_hops(m: Mission) -> None:
    assert b"\r\n" in _raw(f"{AP}/terrain_two_vtol_hops.txt")
    assert len(m) == 27
    assert sum(item.frame == 10 for item in m.items) == 22
    assert [i.seq for i in m.items if i.command == Cmd.NAV_VTOL_TAKEOFF] == [1, 18]
    assert [i.seq for i in m.items if i.command == Cmd.NAV_VTOL_LAND] == [17, 26]
    jump = m.items[13]
    assert jump.command == Cmd.DO_JUMP and (jump.param1, jump.param2) == (8.0, 3.0)
    speeds = [(i.seq, i.param2) for i in m.items if i.command == Cmd.DO_CHANGE_SPEED]
    assert speeds == [(15, 19.0), (19, 23.0), (24, 19.0)]


def check_home_command_0_jump_rtl(m: Mission) -> None:
    raw = _raw(f"{AP}/home_command_0_jump_rtl.txt")
    assert b"\n0\t0\t0\t0\t" in raw and b"\n# " in raw and b"\n\n" in raw
    assert len(m) == 9
    home = m.items[0]
    assert home.command == Cmd.NAV_WAYPOINT and (home.lat_deg, home.alt_m) == (-38.1368, 285.0)
    assert [item.frame for item in m.items] == [0, 0, 0, 3, 3, 2, 2, 3, 3]
    jump = m.items[5]
    assert jump.command == Cmd.DO_JUMP and (jump.param1, jump.param2) == (2.0, 2.0)
    assert m.items[6].params == (0.0, 17.0, -1.0, 0.0)
    assert m.items[8].command == Cmd.NAV_RETURN_TO_LAUNCH and not m.items[8].has_position


def check_qgc_arduplane_altitude_modes(m: Mission) -> None:
    assert len(m) == 11
    home = m.items[0]
    assert (home.lat_deg, home.lon_deg, home.alt_m, home.frame) == (-45.8788, 170.5028, 412.0, 0)
    assert {item.frame for item in m.items[1:]} == {0, 2, 3, 10}
    assert m.items[3].frame == 0 and m.items[3].alt_m == 612.0
    turns = m.items[4]
    # AltitudeMode 3 with a null AMSL altitude: read as 140 m above terrain
    assert turns.command == Cmd.NAV_LOITER_TURNS and (turns.frame, turns.alt_m) == (10, 140.0)
    assert (turns.param1, turns.param3, turns.param4) == (3.0, 220.0, 1.0)
    assert m.items[5].frame == 10 and m.items[5].alt_m == 90.0
    assert m.items[6].command == Cmd.NAV_LOITER_TO_ALT and m.items[6].param2 == -180.0
    speed = m.items[7]
    assert speed.command == Cmd.DO_CHANGE_SPEED and speed.params == (1.0, 20.0, -1.0, 0.0)
    assert math.isnan(m.items[2].param4)  # null param
    assert m.items[10].command == Cmd.NAV_LAND


def check_px4_land_start_tabs_crlf(m: Mission) -> None:
    assert b'\r\n\t"fileType": "Plan",\r\n' in _raw("px4/land_start_tabs_crlf.plan")
    assert len(m) == 6
    home = m.items[0]
    assert (home.lat_deg, home.lon_deg, home.alt_m) == (60.186214, 24.828377, 17.0)
    assert m.items[1].command == Cmd.NAV_TAKEOFF and math.isnan(m.items[1].param4)
    assert m.items[3].command == Cmd.DO_LAND_START and m.items[3].frame == 2
    loiter = m.items[4]
    assert loiter.command == Cmd.NAV_LOITER_TO_ALT and (loiter.param1, loiter.param2, loiter.alt_m) == (1.0, 60.0, 20.0)
    assert m.items[5].command == Cmd.NAV_LAND and m.items[5].param1 == 30.0


def check_px4_comment_after_params(m: Mission) -> None:
    assert b"],  // loiter_radius = 80" in _raw("px4/comment_after_params.plan")
    assert len(m) == 6
    assert m.items[0].alt_m == 0.0
    loiter = m.items[4]
    assert loiter.command == Cmd.NAV_LOITER_TO_ALT
    assert (loiter.param1, loiter.param2, loiter.lat_deg, loiter.alt_m) == (80.0, 1.0, 52.07140578198457, 35.0)
    assert m.items[5].command == Cmd.NAV_LAND and m.items[5].lon_deg == 4.30584731


FACTS = {
    f"{AP}/home_integer_zeros.txt": check_home_integer_zeros,
    f"{AP}/takeoff_at_origin_circuit.txt": check_takeoff_at_origin_circuit,
    f"{AP}/turns_then_jump_forever.txt": check_turns_then_jump_forever,
    f"{AP}/speed_steps.txt": check_speed_steps,
    f"{AP}/vtol_loiter_to_alt.txt": check_vtol_loiter_to_alt,
    f"{AP}/terrain_loiter_time.txt": check_terrain_loiter_time,
    f"{AP}/spaces_for_tabs_parachute.txt": check_spaces_for_tabs_parachute,
    f"{AP}/gripper_land_start.txt": check_gripper_land_start,
    f"{AP}/terrain_two_vtol_hops.txt": check_terrain_two_vtol_hops,
    f"{AP}/home_command_0_jump_rtl.txt": check_home_command_0_jump_rtl,
    "qgroundcontrol/arduplane_altitude_modes.plan": check_qgc_arduplane_altitude_modes,
    "px4/land_start_tabs_crlf.plan": check_px4_land_start_tabs_crlf,
    "px4/comment_after_params.plan": check_px4_comment_after_params,
}
FILES = own_files()


def test_every_file_has_its_facts_checked() -> None:
    """Given the conformance-like folder, then no file in it goes unchecked."""
    assert [own_name(path) for path in FILES] == sorted(FACTS)


@pytest.mark.parametrize("path", FILES, ids=own_name)
def test_file_loads_with_numbering_intact(path: Path) -> None:
    mission = load_mission(path)
    assert mission.source == str(path)
    assert_numbered_from_zero(mission)


@pytest.mark.parametrize("name", sorted(FACTS))
def test_file_says_what_its_author_wrote(name: str) -> None:
    FACTS[name](load_mission(CONFORMANCE_LIKE / name))


@pytest.mark.parametrize("path", FILES, ids=own_name)
def test_file_round_trips_through_every_writer(path: Path) -> None:
    """Given a file, when written as WPL / YAML / .plan and read back, then the items are equal.

    A .plan has no ``current`` flag, so that comparison leaves it out.
    """
    assert_round_trips_through_every_writer(load_mission(path))


@pytest.mark.parametrize("path", FILES, ids=own_name)
def test_file_saved_by_extension_reads_back(path: Path, tmp_path: Path) -> None:
    assert_saved_by_extension_reads_back(load_mission(path), tmp_path)
