"""Mission file formats: WPL text, QGroundControl .plan and our YAML.

Format behaviour and round trips first, then a corpus of malformed files (each must
raise MissionFileError naming the file and the line or item), the size limits, and
bounded fuzzing of every loader (nothing but MissionFileError may escape).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carrot_mav.core.errors import MissionFileError
from carrot_mav.core.geo import GeoPoint, geodetic_to_ne
from carrot_mav.core.mission import Cmd, Mission, MissionItem
from carrot_mav.files.mission_files import (
    MAX_FILE_BYTES,
    MAX_ITEMS,
    detect_format,
    dumps_plan,
    dumps_wpl,
    dumps_yaml,
    load_mission,
    loads_mission,
    loads_plan,
    loads_wpl,
    loads_yaml,
    save_mission,
)

DATA = Path(__file__).parent / "data"
HOME_ROW = "0\t0\t0\t16\t0\t0\t0\t0\t-35.36\t149.16\t584\t1"


def row(seq: int, command: int = 16, frame: int = 3, params: tuple = (0, 0, 0, 0), lat: object = -35.361,
        lon: object = 149.161, alt: object = 100, current: int = 0, auto: int = 1) -> str:
    fields = [seq, current, frame, command, *params, lat, lon, alt, auto]
    return "\t".join(str(field) for field in fields)


def wpl(*rows: str, header: str = "QGC WPL 110") -> str:
    return "\n".join([header, HOME_ROW, *rows]) + "\n"


def simple(command: int = 16, params: list | None = None, frame: int = 3, jump_id: int | None = None,
           **extra: object) -> dict:
    item = {"autoContinue": True, "command": command, "frame": frame, "type": "SimpleItem",
            "params": params if params is not None else [0, 0, 0, None, -35.361, 149.161, 100]}
    if jump_id is not None:
        item["doJumpId"] = jump_id
    item.update(extra)
    return item


def plan(items: list, home: object = (-35.36, 149.16, 584.0), **mission: object) -> str:
    body = {"items": items, "plannedHomePosition": list(home) if isinstance(home, tuple) else home,
            "version": 2, **mission}
    return json.dumps({"fileType": "Plan", "version": 1, "mission": body}, indent=2)


# -- WPL --------------------------------------------------------------------------------------


def test_wpl_given_tabs_spaces_crlf_comments_and_blank_lines_then_rows_read_alike() -> None:
    text = ("QGC WPL 110\r\n" + HOME_ROW + "\r\n# a comment MAVProxy writes\r\n"
            "1 1  3\t16 0 5 0 0 -35.361 149.161 100 1\r\n\r\n"
            + row(2, command=21, lat=-35.362, lon=149.162, alt=0) + "\r\n\r\n\r\n")
    mission = loads_wpl(text, "odd.txt")
    assert len(mission) == 3
    first = mission.items[1]
    assert (first.current, first.frame, first.command, first.param2) == (True, 3, 16, 5.0)
    assert (first.lat_deg, first.lon_deg, first.alt_m) == (-35.361, 149.161, 100.0)
    assert mission.items[2].command == Cmd.NAV_LAND and mission.source == "odd.txt"


def test_wpl_writer_writes_tab_separated_110_with_home_first() -> None:
    mission = loads_wpl(wpl(row(1, params=(0, 12.5, 0, 0))))
    text = dumps_wpl(mission)
    lines = text.split("\n")
    assert lines[0] == "QGC WPL 110" and text.endswith("\n") and "\r" not in text
    assert [len(line.split("\t")) for line in lines[1:-1]] == [12, 12]
    assert lines[2].split("\t")[:6] == ["1", "0", "3", "16", "0.0", "12.5"]


def test_wpl_120_gets_an_all_zero_home_and_renumbered_jumps() -> None:
    mission = load_mission(DATA / "no_home.waypoints")
    assert len(mission) == 5
    home = mission.items[0]
    assert (home.lat_deg, home.lon_deg, home.alt_m, home.frame, home.command) == (0.0, 0.0, 0.0, 0, 16)
    assert mission.items[1].command == Cmd.NAV_TAKEOFF
    jump = mission.items[4]
    assert jump.command == Cmd.DO_JUMP and jump.param1 == 2.0 and jump.param2 == 3.0  # row 1 -> item 2
    assert mission.items[jump.seq - 2].lat_deg == 47.397742


def test_wpl_100_is_read_in_its_old_column_order() -> None:
    mission = load_mission(DATA / "legacy_100.txt")
    assert len(mission) == 3
    home, first = mission.items[0], mission.items[1]
    assert (home.lat_deg, home.lon_deg, home.alt_m, home.current) == (47.397742, 8.545594, 488.0, True)
    assert (first.param1, first.param2, first.param3, first.param4) == (0.0, 12.0, 60.0, 1.0)
    assert (first.lat_deg, first.lon_deg, first.frame) == (47.398742, 8.546594, 3)


def test_wpl_mission_planner_home_with_command_zero_reads_as_a_waypoint() -> None:
    text = "QGC WPL 110\n0\t1\t0\t0\t0\t0\t0\t0\t-35.36\t149.16\t584\t1\n" + row(1) + "\n"
    assert loads_wpl(text).items[0].command == Cmd.NAV_WAYPOINT


# Random exact floats, within what a mission may hold (item_values): altitudes within
# [-1000, 100000] m, radii within 100 km, params within float32; NaN only where MAVLink
# lets a waypoint's param stay not given (param4, yaw).
altitude = st.floats(-1000.0, 100_000.0)
radius = st.floats(0.0, 100_000.0)
finite = st.floats(-3e38, 3e38)
yaw = st.one_of(finite, st.just(math.nan))


@st.composite
def missions(draw: st.DrawFn) -> Mission:
    """Random valid missions: waypoints with random exact floats and a DO_JUMP."""
    count = draw(st.integers(1, 6))
    home = MissionItem(seq=0, frame=0, command=16, lat_deg=draw(st.floats(-90, 90)),
                       lon_deg=draw(st.floats(-180, 180)), alt_m=draw(altitude))
    items = [home]
    for seq in range(1, count + 1):
        items.append(MissionItem(
            seq=seq, frame=draw(st.sampled_from([0, 3, 6, 10])), command=16,
            param1=draw(finite), param2=draw(radius), param3=draw(radius), param4=draw(yaw),
            lat_deg=draw(st.floats(-90, 90)), lon_deg=draw(st.floats(-180, 180)), alt_m=draw(altitude),
            autocontinue=draw(st.booleans())))
    items.append(MissionItem(seq=count + 1, frame=2, command=177, param1=float(draw(st.integers(1, count))),
                             param2=float(draw(st.integers(-1, 5)))))
    return Mission(items=tuple(items))


@settings(max_examples=60, deadline=None)
@given(missions())
def test_every_writer_round_trips_any_float_exactly(mission: Mission) -> None:
    """Given random items, when written and read by each format, then the items are equal (NaN = NaN)."""
    assert loads_wpl(dumps_wpl(mission)).items == mission.items
    assert loads_yaml(dumps_yaml(mission)).items == mission.items
    assert loads_plan(dumps_plan(mission)).items == mission.items


# -- .plan ------------------------------------------------------------------------------------


def test_plan_survey_and_corridor_expand_to_their_stored_items_and_jump_ids_become_seqs() -> None:
    mission = load_mission(DATA / "survey.plan")
    assert len(mission) == 12  # home, takeoff, waypoint, 5 survey, 2 corridor, DO_JUMP, RTL
    assert [item.command for item in mission.items[3:8]] == [16, 206, 16, 16, 206]
    assert (mission.items[5].lat_deg, mission.items[5].lon_deg) == (-35.361, 149.164)
    assert mission.items[8].lat_deg == -35.363 and mission.items[9].lon_deg == 149.16
    jump = mission.items[10]
    assert jump.command == Cmd.DO_JUMP and jump.param1 == 8.0 and jump.param2 == 2.0  # doJumpId 21 -> seq 8
    assert math.isnan(mission.items[1].param4)
    assert mission.items[11].command == Cmd.NAV_RETURN_TO_LAUNCH


def test_plan_writer_emits_a_plan_qgroundcontrol_opens() -> None:
    mission = load_mission(DATA / "survey.plan")
    document = json.loads(dumps_plan(mission))
    assert document["fileType"] == "Plan" and document["version"] == 1
    assert document["groundStation"] == "QGroundControl"
    assert document["geoFence"] == {"circles": [], "polygons": [], "version": 2}
    assert document["rallyPoints"] == {"points": [], "version": 2}
    body = document["mission"]
    assert body["version"] == 2 and body["vehicleType"] == 1 and body["firmwareType"] == 3
    assert body["plannedHomePosition"] == [-35.363261, 149.16523, 584.0]
    assert {"cruiseSpeed", "hoverSpeed"} <= set(body)
    assert [entry["doJumpId"] for entry in body["items"]] == list(range(1, 12))
    jump = body["items"][9]
    assert jump["command"] == 177 and jump["params"][0] == 8.0
    assert body["items"][0]["params"][3] is None  # NaN -> null
    assert all(entry["type"] == "SimpleItem" and len(entry["params"]) == 7 for entry in body["items"])


def test_plan_comment_stripping_leaves_slashes_inside_strings() -> None:
    text = plan([simple(jump_id=1)], groundStation="http://qgc//x").replace(
        '"version": 2,', '"version": 2,  // "mission" version // twice', 1)
    mission = loads_plan(text)
    assert len(mission) == 2 and mission.items[1].lat_deg == -35.361


def test_plan_calc_above_terrain_item_without_amsl_altitude_reads_as_terrain_frame() -> None:
    item = simple(params=[0, 0, 0, None, -35.361, 149.161, None], frame=0, AltitudeMode=3, Altitude=150)
    mission = loads_plan(plan([item]))
    assert (mission.items[1].frame, mission.items[1].alt_m) == (10, 150.0)


# -- YAML -------------------------------------------------------------------------------------


def test_yaml_example_reads_positions_friendly_names_and_options() -> None:
    mission = load_mission(DATA / "example.yaml")
    origin = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_m=488.0)
    assert len(mission) == 7
    assert (mission.items[0].lat_deg, mission.items[0].alt_m) == (47.397742, 488.0)
    speed = mission.items[1]
    assert speed.command == Cmd.DO_CHANGE_SPEED and speed.params == (0.0, 20.0, -1.0, 0.0)
    wp = mission.items[2]
    north, east = geodetic_to_ne(wp.lat_deg, wp.lon_deg, origin)
    assert abs(north - 400.0) < 1e-6 and abs(east) < 1e-6
    assert (wp.frame, wp.param2, wp.alt_m) == (3, 25.0, 60.0)
    assert (mission.items[3].lat_deg, mission.items[3].lon_deg) == (47.4013, 8.5509)
    loiter = mission.items[4]
    assert loiter.command == Cmd.NAV_LOITER_TURNS and (loiter.param1, loiter.param3) == (2.0, -80.0)
    assert mission.items[5].params[:2] == (2.0, 1.0)
    assert mission.items[6].command == Cmd.NAV_LOITER_UNLIM and mission.items[6].param3 == 100.0
    start = mission.start
    assert (start.north_m, start.east_m, start.alt_m, start.airspeed_m_s) == (-100.0, 0.0, 60.0, 18.0)
    assert start.course_rad == math.radians(45.0)
    assert mission.duration_s == 600.0 and mission.hold_last_leg is False
    assert mission.config_overrides == {"guidance": {"lookahead_m": 30.0}}


def test_yaml_example_in_missions_readme_loads() -> None:
    readme = (Path(__file__).parents[1] / "missions" / "README.md").read_text()
    example = readme.split("```yaml\n", 1)[1].split("```", 1)[0]
    mission = loads_yaml(example, "README example")
    assert len(mission) == 7 and mission.items[5].command == Cmd.DO_JUMP
    assert mission.items[4].param3 == -80.0 and mission.config_overrides == {"guidance": {"lookahead_m": 30.0}}


def test_yaml_round_trip_keeps_the_whole_mission() -> None:
    mission = load_mission(DATA / "example.yaml")
    again = loads_yaml(dumps_yaml(mission), mission.source)
    assert again == mission


def test_yaml_paper_style_options_are_read_and_written() -> None:
    text = """
origin: {lat_deg: 32.2319, lon_deg: -110.9501, alt_m: 728.0}
first_item_is_leg_start: true
hold_last_leg: true
items:
  - {command: NAV_WAYPOINT, north_m: 12.0, east_m: 6.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 65.0, east_m: 35.0, alt_m: 100.0}
"""
    mission = loads_yaml(text)
    assert mission.first_item_is_leg_start and mission.hold_last_leg and mission.start is None
    assert loads_yaml(dumps_yaml(mission)) == mission


@pytest.mark.parametrize("name", ["NAV_WAYPOINT", "waypoint", "Mav_Cmd_Nav_Waypoint", 16])
def test_yaml_command_given_by_full_or_short_name_or_number(name: object) -> None:
    text = yaml.safe_dump({"items": [{"command": name, "lat_deg": 1.0, "lon_deg": 2.0, "alt_m": 3.0}]})
    assert loads_yaml(text).items[1].command == 16


def test_yaml_friendly_names_for_jump_speed_and_loiters() -> None:
    text = """
items:
  - {command: WAYPOINT, lat_deg: 1, lon_deg: 2, alt_m: 50, hold_s: 3, pass_radius_m: 4}
  - {command: loiter_time, lat_deg: 1, lon_deg: 2, alt_m: 50, time_s: 30, radius_m: 60, direction: cw}
  - {command: LOITER_TO_ALT, frame: GLOBAL_TERRAIN_ALT, lat_deg: 1, lon_deg: 2, alt_m: 80,
     heading_required: true, radius_m: 90, direction: ccw}
  - {command: change_speed, speed_type: groundspeed, speed_m_s: 14, throttle_pct: 50}
  - {command: jump, target: 1, repeat: -1, autocontinue: false}
"""
    items = loads_yaml(text).items
    assert items[1].params == (3.0, 0.0, 4.0, 0.0)
    assert items[2].params == (30.0, 0.0, 60.0, 0.0)
    assert items[3].frame == 10 and items[3].params == (1.0, -90.0, 0.0, 0.0)
    assert items[4].params == (1.0, 14.0, 50.0, 0.0)
    assert items[5].params[:2] == (1.0, -1.0) and items[5].autocontinue is False


# -- facade -----------------------------------------------------------------------------------


def test_format_comes_from_extension_then_content() -> None:
    assert detect_format("{}", "x.yaml") == "yaml"
    assert detect_format("QGC WPL 110", "x.plan") == "plan"
    assert detect_format("QGC WPL 110\n", "mission") == "wpl"
    assert detect_format('{"fileType": "Plan"}', "mission.txt") == "plan"
    assert loads_mission(wpl(row(1)), "m").items[1].alt_m == 100.0


def test_save_refuses_an_unknown_extension(tmp_path: Path) -> None:
    mission = loads_wpl(wpl(row(1)))
    with pytest.raises(MissionFileError, match="unknown mission file extension"):
        save_mission(mission, tmp_path / "m.json")


# -- malformed files --------------------------------------------------------------------------


@dataclass(frozen=True)
class Bad:
    """A malformed file: its name, content, a fragment of the message, and where it points."""

    name: str
    content: str | bytes
    fragment: str
    line: int | None = None
    item: int | None = None


def _jump_plan(target: int) -> str:
    return plan([simple(jump_id=1), simple(command=177, params=[target, 1, 0, 0, 0, 0, 0], frame=2, jump_id=2)])


def _complex(kind: str, **body: object) -> str:
    return plan([simple(jump_id=1), {"type": "ComplexItem", "complexItemType": kind, **body}])


_W = "items:\n  - {command: WAYPOINT, lat_deg: 1, lon_deg: 2, alt_m: 3"

MALFORMED = [
    # WPL text
    Bad("no_header.txt", HOME_ROW + "\n" + row(1) + "\n", "first line must be 'QGC WPL 110'", 1),
    Bad("bad_version.waypoints", wpl(row(1), header="QGC WPL 999"), "unsupported waypoint file version", 1),
    Bad("header_only.txt", "QGC WPL 110\n", "mission is empty"),
    Bad("home_only.txt", wpl(), "mission is empty"),
    Bad("truncated_row.txt", wpl("1\t0\t3\t16\t0\t0\t0"), "expected 12 fields, got 7", 3, 1),
    Bad("extra_field.txt", wpl(row(1) + "\t7"), "expected 12 fields, got 13", 3, 1),
    Bad("non_numeric.txt", wpl(row(1, lat="abc")), "field 9 (latitude) is not a number", 3, 1),
    Bad("fraction_frame.txt", wpl(row(1, frame="3.5")), "field 3 (frame) is not a whole number", 3, 1),
    Bad("nan_position.txt", wpl(row(1), row(2, lat="nan")), "latitude is NaN", 4, 2),
    Bad("inf_param.txt", wpl(row(1, params=(0, "inf", 0, 0))), "field 6 (param2) is not finite", 3, 1),
    Bad("huge_number.txt", wpl(row(1, alt="1e999")), "field 11 (altitude) is not finite", 3, 1),
    Bad("lat_range.txt", wpl(row(1, lat=95)), "latitude 95.0 is outside [-90, 90]", 3, 1),
    Bad("lon_range.txt", wpl(row(1), row(2, lon=-200.5)), "longitude -200.5 is outside [-180, 180]", 4, 2),
    Bad("unknown_command.txt", wpl(row(1, command=9999)), "unknown command 9999", 3, 1),
    Bad("unknown_frame.txt", wpl(row(1, frame=42)), "frame 42 is not a mission frame", 3, 1),
    Bad("local_frame.txt", wpl(row(1, frame=1)), "frame 1 (LOCAL_NED) is a local frame", 3, 1),
    Bad("jump_missing.txt", wpl(row(1), row(2, command=177, frame=0, params=(7, 1, 0, 0), lat=0, lon=0, alt=0)),
        "DO_JUMP to item 7, which does not exist", 4, 2),
    Bad("jump_fraction.txt", wpl(row(1), row(2, command=177, params=(1.5, 1, 0, 0), lat=0, lon=0, alt=0)),
        "DO_JUMP target 1.5 is not a whole item number", 4, 2),
    Bad("float32_alt.txt", wpl(row(1, alt="1e300")), "altitude 1e+300 m is outside [-1000, 100000] m", 3, 1),
    Bad("float32_param.txt", wpl(row(1, command=183, frame=2, params=(9, "3.5e38", 0, 0), lat=0, lon=0, alt=0)),
        "param2 3.5e+38 is beyond the float32 range", 3, 1),
    Bad("loiter_radius_huge.txt", wpl(row(1, command=17, params=(0, 0, "2e5", 0))),
        "loiter radius 200000.0 m is beyond 100000 m", 3, 1),
    Bad("turns_nan.txt", wpl(row(1, command=18, params=("nan", 0, 60, 0))), "param1 (the number of turns) is not given",
        3, 1),
    Bad("numbering_from_one.txt", "QGC WPL 110\n" + row(1) + "\n", "expected index 0, got 1", 2, 0),
    Bad("bad_current.txt", wpl(row(1, current=2)), "field 2 (current) must be within [0, 1]", 3, 1),
    Bad("wpl120_bad_row.waypoints", "QGC WPL 120\n" + row(0) + "\n" + row(1, lat="x") + "\n",
        "field 9 (latitude) is not a number", 3, 2),
    Bad("binary.txt", b"QGC WPL 110\n\x00\x01\x02\xff\xfe garbage", "not UTF-8", 2),
    Bad("nul_bytes.txt", b"QGC WPL 110\n" + HOME_ROW.encode() + b"\n\x00\x00\x00\n", "binary data (NUL byte)", 3),
    Bad("latin1.txt", wpl(row(1)).replace("QGC WPL 110\n", "QGC WPL 110\n# caf\xe9\n").encode("latin-1"),
        "not UTF-8 text (byte 0xe9", 2),
    Bad("utf16.txt", wpl(row(1)).encode("utf-16"), "not UTF-8", 1),
    # .plan JSON
    Bad("not_json.plan", "{ this is not json", "invalid JSON", 1),
    Bad("syntax_line5.plan", '{\n "fileType": "Plan",\n "version": 1,\n "mission": {\n   "items": [,]\n }\n}',
        "invalid JSON", 5),
    Bad("top_array.plan", "[1, 2, 3]", "a .plan must be a JSON object, got an array"),
    Bad("wrong_filetype.plan", json.dumps({"fileType": "GeoFence", "mission": {}}), "fileType must be 'Plan'"),
    Bad("no_mission.plan", json.dumps({"fileType": "Plan"}), "<top>: missing key 'mission'"),
    Bad("missing_items.plan", json.dumps({"fileType": "Plan", "mission": {"plannedHomePosition": [0, 0, 0]}}),
        "mission: missing key 'items'"),
    Bad("items_object.plan", plan({}), "mission.items: must be an array, got an object"),
    Bad("missing_home.plan", plan([simple()], home=None).replace('"plannedHomePosition": null,', ""),
        "mission: missing key 'plannedHomePosition'", None, 0),
    Bad("home_strings.plan", plan([simple()], home=["a", "b", "c"]),
        "mission.plannedHomePosition: must be [lat, lon, alt] numbers", None, 0),
    Bad("mission_version.plan", plan([simple()], version=1), "mission.version 1 is not supported"),
    Bad("command_string.plan", plan([simple(command="16")]),
        "mission.items[0].command: must be a number, got a string", None, 1),
    Bad("params_short.plan", plan([simple(), simple(params=[0, 0, 0, 0, 1, 2])]),
        "mission.items[1].params: must hold 7 values, got 6", None, 2),
    Bad("params_string.plan", plan([simple(params=[0, 0, 0, 0, "lat", 2, 3])]),
        "mission.items[0].params[4]: must be a finite number or null", None, 1),
    Bad("params_1e999.plan", plan([simple()]).replace("149.161", "1e999"),
        "mission.items[0].params[5]: must be a finite number or null", None, 1),
    Bad("nan_literal.plan", plan([simple()]).replace("null", "NaN"), "NaN is not a JSON value"),
    Bad("autocontinue_missing.plan", plan([{k: v for k, v in simple().items() if k != "autoContinue"}]),
        "mission.items[0]: missing key 'autoContinue'", None, 1),
    Bad("autocontinue_number.plan", plan([simple(autoContinue=1)]),
        "mission.items[0].autoContinue: must be true or false", None, 1),
    Bad("type_missing.plan", plan([{k: v for k, v in simple().items() if k != "type"}]),
        "mission.items[0]: missing key 'type'", None, 1),
    Bad("item_not_object.plan", plan([simple(), 42]), "mission.items[1]: must be an object, got a number", None, 2),
    Bad("null_turns.plan", plan([simple(command=18, params=[None, 0, 60, 0, -35.361, 149.161, 100])]),
        "param1 (the number of turns) is not given", None, 1),
    Bad("speed_range.plan", plan([simple(command=178, frame=2, params=[0, 1e30, -1, 0, 0, 0, 0])]),
        "speed 1e+30 m/s is outside (0, 300] m/s", None, 1),
    Bad("plan_lat_range.plan", plan([simple(params=[0, 0, 0, 0, 91.5, 2, 3])]),
        "latitude 91.5 is outside [-90, 90]", None, 1),
    Bad("plan_unknown_frame.plan", plan([simple(frame=4)]), "frame 4 (LOCAL_ENU) is a local frame", None, 1),
    Bad("jump_unknown_id.plan", _jump_plan(99), "DO_JUMP to doJumpId 99: no item has that doJumpId", None, 2),
    Bad("structure_scan.plan", _complex("StructureScan"), "complexItemType 'StructureScan' is not supported", None, 2),
    Bad("fw_landing.plan", _complex("fwLandingPattern"), "'fwLandingPattern' is not supported", None, 2),
    Bad("vtol_landing.plan", _complex("vtolLandingPattern"), "'vtolLandingPattern' is not supported", None, 2),
    Bad("unknown_complex.plan", _complex("Spiral"), "unknown complexItemType 'Spiral'", None, 2),
    Bad("survey_without_items.plan", _complex("survey", TransectStyleComplexItem={"Items": []}),
        "the survey holds no generated items", None, 2),
    Bad("survey_bad_inner.plan",
        _complex("survey", TransectStyleComplexItem={"Items": [simple(), simple(command=16, frame="3")]}),
        "mission.items[1].TransectStyleComplexItem.Items[1].frame: must be a number", None, 3),
    # YAML
    Bad("syntax.yaml", "items:\n  - {command: WAYPOINT, lat_deg: 1\n  - oops: [\n", "YAML syntax error", 3),
    Bad("tab_indent.yaml", "items:\n\t- {command: WAYPOINT}\n", "YAML syntax error", 2),
    Bad("empty.yaml", "", "the file is empty"),
    Bad("top_list.yaml", "- 1\n- 2\n", "the file must hold a mapping", 1),
    Bad("unknown_top_key.yaml", _W + "}\nitemz: []\n", "<top>: unknown key 'itemz'", 3),
    Bad("block_item_bad_alt.yaml", "items:\n  - command: WAYPOINT\n    lat_deg: 1\n    lon_deg: 2\n    alt_m: high\n",
        "items[0].alt_m: must be a finite number, got 'high'", 5, 1),
    Bad("unknown_item_key.yaml", _W + ", speed: 4}\n", "items[0]: unknown key 'speed' for NAV_WAYPOINT", 2, 1),
    Bad("unknown_origin_key.yaml", "origin: {lat_deg: 1, lon_deg: 2, height: 3}\n" + _W + "}\n",
        "origin: unknown key 'height'", 1),
    Bad("unknown_start_key.yaml", "start: {heading_deg: 10}\n" + _W + "}\n", "start: unknown key 'heading_deg'", 1),
    Bad("missing_items.yaml", "origin: {lat_deg: 1, lon_deg: 2}\n", "missing key 'items'", 1),
    Bad("empty_items.yaml", "items: []\n", "mission is empty"),
    Bad("items_mapping.yaml", "items: {a: 1}\n", "items: must be a list of items", 1),
    Bad("ne_without_origin.yaml", "items:\n  - {command: WAYPOINT, north_m: 1, east_m: 2, alt_m: 3}\n",
        "items[0]: north_m/east_m need an 'origin'", 2, 1),
    Bad("unknown_command.yaml", "items:\n  - {command: FLY_AWAY, lat_deg: 1, lon_deg: 2}\n",
        "items[0].command: unknown command name 'FLY_AWAY'", 2, 1),
    Bad("no_position.yaml", "items:\n  - {command: DO_JUMP, target: 1}\n  - {command: WAYPOINT, alt_m: 3}\n",
        "items[1]: a NAV_WAYPOINT needs a position", 3, 2),
    Bad("no_alt.yaml", "items:\n  - {command: WAYPOINT, lat_deg: 1, lon_deg: 2}\n", "needs alt_m", 2, 1),
    Bad("half_position.yaml", "items:\n  - {command: WAYPOINT, lat_deg: 1, alt_m: 3}\n",
        "give both lat_deg and lon_deg", 2, 1),
    Bad("alias.yaml", "base: &b {command: WAYPOINT}\nitems: [*b]\n", "aliases (*name) are not allowed", 1),
    Bad("billion_laughs.yaml", "a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
        "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nitems: [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n",
        "aliases (*name) are not allowed", 1),
    Bad("duplicate_key.yaml", _W + "}\nitems: []\n", "duplicate key 'items'", 3),
    Bad("bad_duration.yaml", "duration_s: -5\n" + _W + "}\n", "duration_s: must be a finite number > 0", 1),
    Bad("bad_flag.yaml", "hold_last_leg: 3\n" + _W + "}\n", "hold_last_leg: must be true or false", 1),
    Bad("param_twice.yaml", _W + ", param2: 5, acceptance_radius_m: 6}\n", "sets param2, which 'param2'", 2, 1),
    Bad("jump_missing.yaml", _W + "}\n  - {command: DO_JUMP, target: 9}\n",
        "DO_JUMP to item 9, which does not exist", 3, 2),
    Bad("jump_target_zero.yaml", _W + "}\n  - {command: DO_JUMP, target: 0}\n",
        "items[1].target: must be a whole item number >= 1", 3, 2),
    Bad("too_far.yaml", "origin: {lat_deg: 1, lon_deg: 2}\nitems:\n  - command: WAYPOINT\n    north_m: 1.0e+9\n"
        "    east_m: 0\n    alt_m: 50\n", "items[0].north_m: 1000000000.0 m is too far from the origin", 4, 1),
    Bad("lat_range.yaml", "items:\n  - {command: WAYPOINT, lat_deg: 120, lon_deg: 2, alt_m: 3}\n",
        "latitude 120.0 is outside [-90, 90]", 2, 1),
    Bad("inf_alt.yaml", "items:\n  - {command: WAYPOINT, lat_deg: 1, lon_deg: 2, alt_m: .inf}\n",
        "items[0].alt_m: must be a finite number", 2, 1),
    Bad("string_number.yaml", "items:\n  - {command: WAYPOINT, lat_deg: '1', lon_deg: 2, alt_m: 3}\n",
        "items[0].lat_deg: must be a finite number, got '1'", 2, 1),
    Bad("local_frame.yaml", _W + ", frame: 1}\n", "items[0].frame: frame 1 (LOCAL_NED) is a local frame", 2, 1),
    Bad("bad_direction.yaml", "items:\n  - {command: LOITER_UNLIM, lat_deg: 1, lon_deg: 2, alt_m: 3, "
        "radius_m: 50, direction: up}\n", "items[0].direction: unknown direction (cw or ccw) 'up'", 2, 1),
    Bad("bad_date.yaml", "duration_s: 2001-13-45\n" + _W + "}\n", "YAML error"),
    # neither format
    Bad("notes.dat", "hello, not a mission\n", "cannot tell the mission format"),
]


@pytest.mark.parametrize("bad", MALFORMED, ids=[bad.name for bad in MALFORMED])
def test_malformed_file_is_refused_naming_file_and_place(bad: Bad, tmp_path: Path) -> None:
    """Given a malformed file, when loaded, then MissionFileError names the file, line and item."""
    path = tmp_path / bad.name
    path.write_bytes(bad.content if isinstance(bad.content, bytes) else bad.content.encode())
    with pytest.raises(MissionFileError) as caught:
        load_mission(path)
    error = caught.value
    assert bad.fragment in error.message
    assert error.path == str(path) and str(path) in str(error)
    assert (error.line, error.item) == (bad.line, bad.item)


def test_malformed_corpus_is_at_least_thirty_files() -> None:
    assert len(MALFORMED) >= 30
    assert len({bad.name for bad in MALFORMED}) == len(MALFORMED)


def test_text_with_lone_surrogates_is_refused() -> None:
    with pytest.raises(MissionFileError, match="not valid Unicode"):
        loads_yaml("items: [\ud800]")


def test_missing_file_is_a_mission_file_error(tmp_path: Path) -> None:
    with pytest.raises(MissionFileError, match="cannot read the file") as caught:
        load_mission(tmp_path / "absent.plan")
    assert caught.value.path == str(tmp_path / "absent.plan")


def test_huge_file_is_refused_before_parsing(tmp_path: Path) -> None:
    path = tmp_path / "huge.txt"
    path.write_bytes(wpl(row(1)).encode() + b"#" * MAX_FILE_BYTES)
    with pytest.raises(MissionFileError, match="file is too large"):
        load_mission(path)


def test_too_many_items_are_refused_at_the_first_row_over_the_limit(tmp_path: Path) -> None:
    path = tmp_path / "long.txt"
    path.write_text(wpl(*(row(seq) for seq in range(1, MAX_ITEMS + 2))))
    with pytest.raises(MissionFileError, match="too many rows") as caught:
        load_mission(path)
    assert caught.value.line == MAX_ITEMS + 3


def test_too_many_yaml_items_are_refused_before_reading_them() -> None:
    with pytest.raises(MissionFileError, match="too many items"):
        loads_yaml("items: [" + "{}, " * (MAX_ITEMS + 1) + "]")


# -- fuzzing: only MissionFileError escapes ---------------------------------------------------

_SEEDS = {
    "wpl": [wpl(row(1), row(2, command=177, frame=0, params=(1, 2, 0, 0), lat=0, lon=0, alt=0)),
            (DATA / "no_home.waypoints").read_text(), (DATA / "legacy_100.txt").read_text()],
    "plan": [(DATA / "survey.plan").read_text(), _jump_plan(1)],
    "yaml": [(DATA / "example.yaml").read_text()],
}
_LOADERS = {"wpl": loads_wpl, "plan": loads_plan, "yaml": loads_yaml, "any": loads_mission}
_WRITERS = {"wpl": dumps_wpl, "plan": dumps_plan, "yaml": dumps_yaml}
_SURROGATED = st.builds(lambda head, bad, tail: head + chr(bad) + tail,
                        st.text(max_size=40), st.integers(0xD800, 0xDFFF), st.text(max_size=40))
_NOISE = st.text(alphabet="0123456789.-+eE \t\r\n{}[],:\"'#&*!|>-nulltruefalseNaN\x00\xe9", max_size=12)


@st.composite
def mutated(draw: st.DrawFn, kind: str) -> str | bytes:
    """A valid file with random cuts, insertions and replacements (as text or bytes)."""
    seeds = _SEEDS[kind] if kind in _SEEDS else [text for texts in _SEEDS.values() for text in texts]
    text = draw(st.sampled_from(seeds))
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(text)))
        cut = draw(st.integers(0, 20))
        text = text[:at] + draw(_NOISE) + text[at + cut:]
    return text.encode("utf-8", "surrogatepass") if draw(st.booleans()) else text


_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.floats(), st.text(max_size=8),
              st.sampled_from([0, 1, -1, 16, 177, 91.0, 181.0, "ccw", "survey", "ComplexItem", "StructureScan"])),
    lambda inner: st.one_of(st.lists(inner, max_size=8), st.dictionaries(
        st.sampled_from(["items", "params", "command", "frame", "type", "doJumpId", "lat_deg", "north_m",
                         "origin", "radius_m", "target", "x"]), inner, max_size=5)),
    max_leaves=12)


def _nodes(tree: object, path: tuple = ()) -> list[tuple]:
    found = [path]
    children = tree.items() if isinstance(tree, dict) else enumerate(tree) if isinstance(tree, list) else ()
    for key, child in children:
        found += _nodes(child, (*path, key))
    return found


@st.composite
def restructured(draw: st.DrawFn, kind: str) -> str:
    """A valid .plan or YAML file with some of its values replaced by random JSON-like values."""
    kind = kind if kind in ("plan", "yaml") else draw(st.sampled_from(["plan", "yaml"]))
    parse, dump = (json.loads, json.dumps) if kind == "plan" else (yaml.safe_load, yaml.safe_dump)
    tree = parse(draw(st.sampled_from(_SEEDS[kind])))
    for _ in range(draw(st.integers(1, 3))):
        path, value = draw(st.sampled_from(_nodes(tree))), draw(_VALUES)
        if not path:
            tree = value
            continue
        parent = tree
        for key in path[:-1]:
            parent = parent[key]
        parent[path[-1]] = value
    return dump(tree)


def _fuzz(kind: str, data: str | bytes) -> None:
    try:
        mission = _LOADERS[kind](data, "fuzz")
    except MissionFileError as error:
        assert error.path == "fuzz"
        return
    assert [item.seq for item in mission.items] == list(range(len(mission)))
    if kind in _WRITERS:  # whatever a loader accepts, its own writer reproduces
        assert _LOADERS[kind](_WRITERS[kind](mission)).items == mission.items


@pytest.mark.parametrize("kind", ["wpl", "plan", "yaml", "any"])
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_fuzzed_input_raises_only_mission_file_error(kind: str, data: st.DataObject) -> None:
    """Given random bytes or a mutated valid file, then the loader returns a Mission or raises MissionFileError."""
    garbage = st.one_of(st.binary(max_size=600), st.text(max_size=300), _SURROGATED)
    valid_ish = st.one_of(mutated(kind), restructured(kind)) if kind != "wpl" else mutated(kind)
    _fuzz(kind, data.draw(st.one_of(garbage, valid_ish), label="input"))
