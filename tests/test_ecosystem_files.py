"""Mission files as the ecosystem writes them (issue 10 item 5, issue 11 "nothing sent
that was not checked", at load).

The files under tests/data/ecosystem/ are our own, written with the quirks real files
have (CRLF line ends, odd spacing, comments): QGroundControl's ``null`` params and
coordinates, its older item formats, a fence and rally points, altitude modes;
waypoint files whose rows are not numbered consecutively. Each case: given the file,
when loaded (or checked), then it reads as QGroundControl / pymavlink read it, and
what was settled is said in a note.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from carrot_mav.app.cli import main
from carrot_mav.core.errors import MissionFileError
from carrot_mav.core.geofence import FenceCircle, FencePolygon, GeoFence, RallyPoint
from carrot_mav.core.mission import Cmd, Mission, MissionItem
from carrot_mav.files.mission_files import (
    dumps_plan,
    dumps_wpl,
    load_mission,
    loads_plan,
    loads_wpl,
    save_mission,
)

DATA = Path(__file__).parent / "data" / "ecosystem"


def _check_json(capsys: pytest.CaptureFixture, path: Path) -> dict:
    capsys.readouterr()
    assert main(["check", "--json", str(path)]) == 0
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return json.loads(out)


# -- 1. null = not given ------------------------------------------------------------------------


def test_given_qgc_nulls_in_camera_and_do_items_when_loaded_then_they_read_as_the_wire_carries_them() -> None:
    mission = load_mission(DATA / "qgc_nulls.plan")
    capture, trigger = mission.items[2], mission.items[3]
    assert capture.command == 2000 and (capture.lat_deg, capture.lon_deg, capture.alt_m) == (0.0, 0.0, 0.0)
    assert capture.params == (0.0, 2.0, 0.0, 0.0)  # param4 null: 0 (ArduPilot refuses a NaN there)
    assert (trigger.lat_deg, trigger.lon_deg, trigger.alt_m) == (0.0, 0.0, 0.0) and trigger.param1 == 30.0
    assert math.isnan(mission.items[1].param4)  # a waypoint's yaw may stay "not given" (NaN)
    assert mission.items[5].param3 == -1.0  # DO_CHANGE_SPEED throttle null: -1, no change
    assert any("item 2 IMAGE_START_CAPTURE: not given (null)" in note for note in mission.notes)


def test_given_a_null_loiter_radius_then_the_default_radius_is_flown_with_a_note(capsys) -> None:
    mission = load_mission(DATA / "qgc_nulls.plan")
    assert mission.items[4].param3 == 0.0 and mission.items[6].param3 == 0.0  # 0 = the default radius
    result = _check_json(capsys, DATA / "qgc_nulls.plan")
    orbits = [leg for leg in result["legs"] if "orbit" in leg["describe"]]
    assert orbits and all(" r 80.0 m " in leg["describe"] for leg in orbits)  # sequencer.loiter_radius_m
    assert any("item 4 NAV_LOITER_TURNS: not given (null)" in note and "default loiter radius" in note
               for note in result["notes"])
    assert all(value is None or math.isfinite(value) for item in result["items"] for value in item["params"])


def test_given_a_null_loiter_radius_when_simulated_then_the_flight_completes(capsys, tmp_path: Path) -> None:
    assert main(["simulate", "--json", str(DATA / "qgc_nulls.plan")]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["completed"] is True


def test_given_a_null_turns_count_then_every_command_refuses_it_naming_file_and_item(capsys) -> None:
    """No default exists (ArduPilot refuses a NaN param1: MAV_MISSION_INVALID_PARAM1), and an
    orbit of unknown length must not be flown: exit 2, before anything is sent."""
    path = DATA / "qgc_null_turns.plan"
    with pytest.raises(MissionFileError, match="param1 .the number of turns. is not given") as caught:
        load_mission(path)
    assert (caught.value.item, caught.value.line) == (4, None)
    assert main(["check", "--json", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and f"{path} item 4: NAV_LOITER_TURNS" in err


# -- 2. QGroundControl's older item formats ------------------------------------------------------


def test_given_qgc_older_items_then_they_convert_as_qgc_converts_them() -> None:
    """``coordinate`` [lat, lon, alt] appended to 4 ``params``; ``param1``..``param4`` keys and
    type ``missionItem`` (the first format) made into params; old fence/rally sections ignored."""
    mission = load_mission(DATA / "qgc_older_items.plan")
    takeoff, waypoint, loiter, jump, rtl = mission.items[1:]
    assert (takeoff.command, takeoff.param1, takeoff.alt_m) == (Cmd.NAV_TAKEOFF, 12.0, 40.0)
    assert math.isnan(takeoff.param4)
    assert (waypoint.lat_deg, waypoint.lon_deg, waypoint.alt_m, waypoint.frame) == (47.399, 8.547, 80.0, 3)
    assert loiter.params == (30.0, 0.0, -70.0, 0.0) and (loiter.lat_deg, loiter.lon_deg) == (47.4, 8.548)
    assert (jump.param1, jump.param2) == (2.0, 1.0)  # doJumpId 2 -> seq 2
    assert rtl.command == Cmd.NAV_RETURN_TO_LAUNCH
    assert mission.fence is None and mission.rally_points == ()
    assert any("older format" in note for note in mission.notes)


def test_given_an_older_item_with_seven_params_and_a_coordinate_then_it_is_refused() -> None:
    text = (DATA / "qgc_older_items.plan").read_text().replace('"params" : [ 0, 0, 0, null ]',
                                                               '"params" : [ 0, 0, 0, null, 1, 2, 3 ]')
    with pytest.raises(MissionFileError, match="must have 4 params and a .lat, lon, alt. coordinate") as caught:
        loads_plan(text, "x.plan")
    assert caught.value.item == 2


# -- 3. waypoint rows not numbered consecutively ------------------------------------------------


def test_given_rows_numbered_with_gaps_then_they_are_renumbered_in_file_order_as_pymavlink_does() -> None:
    from pymavlink import mavwp

    path = DATA / "gappy.waypoints"
    mission = load_mission(path)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == len(mission)
    for item, theirs in zip(mission.items, loader.wpoints):
        assert (item.seq, item.command, item.frame) == (theirs.seq, theirs.command, theirs.frame)
        assert (item.lat_deg, item.lon_deg, item.alt_m) == (theirs.x, theirs.y, theirs.z)
        assert item.params == (theirs.param1, theirs.param2, theirs.param3, theirs.param4)
    assert mission.items[5].command == Cmd.DO_JUMP and mission.items[5].param1 == 1.0
    note = mission.notes[0]
    assert "not numbered consecutively (line 5 has index 3 where 2 was due)" in note and "pymavlink" in note


def test_given_a_first_row_not_numbered_zero_then_it_is_refused() -> None:
    with pytest.raises(MissionFileError, match="expected index 0, got 4") as caught:
        loads_wpl("QGC WPL 110\r\n4\t0\t3\t16\t0\t0\t0\t0\t1\t2\t3\t1\r\n", "m.waypoints")
    assert (caught.value.line, caught.value.item) == (2, 0)


# -- 4. what our writers write ---------------------------------------------------------------------


def _with_unset_do_items() -> Mission:
    nan = math.nan
    return Mission(items=(
        MissionItem(seq=0, frame=0, command=16, lat_deg=47.397742, lon_deg=8.545594, alt_m=488.0),
        MissionItem(seq=1, frame=3, command=16, param4=nan, lat_deg=47.3987, lon_deg=8.5466, alt_m=60.0),
        MissionItem(seq=2, frame=2, command=178, param2=18.0, param3=-1.0, lat_deg=nan, lon_deg=nan, alt_m=nan),
        MissionItem(seq=3, frame=2, command=2000, param2=2.0, lat_deg=nan, lon_deg=nan, alt_m=nan),
        MissionItem(seq=4, frame=3, command=16, lat_deg=47.3997, lon_deg=8.5476, alt_m=60.0),
        MissionItem(seq=5, frame=2, command=177, param1=1.0, param2=1.0, lat_deg=nan, lon_deg=nan, alt_m=nan),
    ))


def test_given_do_items_without_location_when_written_as_waypoints_then_0_not_nan(tmp_path: Path) -> None:
    text = dumps_wpl(_with_unset_do_items())
    rows = [line.split("\t") for line in text.splitlines()[1:]]
    for row in rows[2:4] + rows[5:]:
        assert row[8:11] == ["0.0", "0.0", "0.0"], row
    assert rows[1][7] == "nan"  # a waypoint's yaw not given: pymavlink and MAVProxy read "nan"
    assert "nan" not in "\t".join(field for row in rows for field in row[8:11])


def test_a_waypoint_file_we_write_loads_in_pymavlink_and_packs_for_upload_as_mavproxy_does(tmp_path) -> None:
    """MAVProxy's upload sends MISSION_ITEM_INT with x/y = int(degrees * 1e7): a nan there fails."""
    from pymavlink import mavwp
    from pymavlink.dialects.v20 import ardupilotmega as mavlink2

    path = tmp_path / "ours.waypoints"
    save_mission(_with_unset_do_items(), path)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == 6
    packer = mavlink2.MAVLink(None, srcSystem=255)
    for w in loader.wpoints:
        message = mavlink2.MAVLink_mission_item_int_message(
            1, 1, w.seq, w.frame, w.command, w.current, w.autocontinue, w.param1, w.param2, w.param3,
            w.param4, int(w.x * 1e7), int(w.y * 1e7), w.z, 0)
        assert message.pack(packer)
    assert loads_wpl(path.read_text()).items == load_mission(path).items


def test_given_do_items_without_location_when_written_as_a_plan_then_null_only_where_qgc_writes_it() -> None:
    document = json.loads(dumps_plan(_with_unset_do_items()))
    params = [entry["params"] for entry in document["mission"]["items"]]
    assert params[0] == [0.0, 0.0, 0.0, None, 47.3987, 8.5466, 60.0]  # waypoint yaw: null, as QGC writes it
    assert params[1] == [0.0, 18.0, -1.0, 0.0, 0.0, 0.0, 0.0]
    assert params[2] == [0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    assert all(value is not None for row in params[1:] for value in row)


# -- 5. geofence and rally points -------------------------------------------------------------------


def test_given_a_plan_with_fence_and_rally_points_then_they_are_kept_and_written_back() -> None:
    mission = load_mission(DATA / "fenced.plan")
    fence = mission.fence
    assert fence is not None and len(fence.polygons) == 2 and len(fence.circles) == 1
    assert fence.polygons[0] == FencePolygon(inclusion=True, vertices=(
        (47.396, 8.542), (47.403, 8.542), (47.403, 8.552), (47.396, 8.552)))
    assert fence.polygons[1].inclusion is False
    assert fence.circles[0] == FenceCircle(inclusion=False, lat_deg=47.3995, lon_deg=8.55, radius_m=60.0)
    assert fence.breach_return == RallyPoint(lat_deg=47.3982, lon_deg=8.546, alt_m=60.0)
    assert mission.rally_points == (RallyPoint(lat_deg=47.3985, lon_deg=8.544, alt_m=50.0),
                                    RallyPoint(lat_deg=47.4005, lon_deg=8.549, alt_m=70.5))
    again = loads_plan(dumps_plan(mission), "again.plan")
    assert (again.fence, again.rally_points, again.items) == (mission.fence, mission.rally_points, mission.items)
    document = json.loads(dumps_plan(mission))
    assert document["geoFence"]["polygons"][1] == {
        "inclusion": False, "polygon": [[47.401, 8.543], [47.402, 8.543], [47.4015, 8.5445]], "version": 1}
    assert document["geoFence"]["circles"][0] == {
        "circle": {"center": [47.3995, 8.55], "radius": 60.0}, "inclusion": False, "version": 1}
    assert document["rallyPoints"] == {"points": [[47.3985, 8.544, 50.0], [47.4005, 8.549, 70.5]], "version": 2}


def test_given_a_fence_then_check_warns_where_a_leg_leaves_an_inclusion_zone_or_enters_an_exclusion_one(
        capsys) -> None:
    result = _check_json(capsys, DATA / "fenced.plan")
    assert result["fence"] == {"polygons": 2, "circles": 1, "breach_return": True} and result["rally_points"] == 2
    warnings = result["warnings"]
    assert warnings == [
        "leg 1 (line to item 2) leaves the inclusion polygon 1 of the geofence",
        "leg 1 (line to item 2) enters the exclusion circle 1 of the geofence",
        "leg 2 (line to item 3) leaves the inclusion polygon 1 of the geofence",
    ]
    assert main(["check", str(DATA / "fenced.plan")]) == 0
    text = capsys.readouterr().out
    assert "  fence: 2 polygons, 1 circles; 2 rally points\n" in text
    assert "  warning: leg 1 (line to item 2) enters the exclusion circle 1 of the geofence\n" in text


def _set_version(doc: dict) -> None:
    doc["geoFence"]["version"] = 3


def _negative_radius(doc: dict) -> None:
    doc["geoFence"]["circles"][0]["circle"]["radius"] = -60


def _two_vertices(doc: dict) -> None:
    del doc["geoFence"]["polygons"][1]["polygon"][2]


def _rally_without_alt(doc: dict) -> None:
    doc["rallyPoints"]["points"][1] = [47.4005, 8.549]


@pytest.mark.parametrize("damage, fragment", [
    (_set_version, "geoFence.version: 3 is not supported"),
    (_negative_radius, "geoFence.circles[0]: a fence circle radius must be a finite number > 0 m"),
    (_two_vertices, "geoFence.polygons[1]: a fence polygon needs at least 3 vertices"),
    (_rally_without_alt, "rallyPoints.points[1]: must be 3 finite numbers"),
])
def test_given_a_broken_fence_or_rally_section_then_it_is_refused_naming_the_key(damage, fragment: str) -> None:
    document = json.loads((DATA / "fenced.plan").read_text())
    damage(document)
    with pytest.raises(MissionFileError) as caught:
        loads_plan(json.dumps(document), "fenced.plan")
    assert fragment in caught.value.message and caught.value.path == "fenced.plan"


# -- 6. altitude references ----------------------------------------------------------------------


def test_check_shows_the_altitude_reference_of_each_item_and_flags_terrain_items(capsys) -> None:
    path = DATA / "alt_refs.waypoints"
    result = _check_json(capsys, path)
    assert [item["alt_ref"] for item in result["items"]] == ["amsl", "amsl", "home", "terrain", None]
    assert any(w.startswith("item 3 NAV_WAYPOINT: altitude 50 m is above terrain (frame 10)")
               for w in result["warnings"])
    assert main(["check", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[2].endswith("560.0 m AMSL") and lines[3].endswith("70.0 m above home")
    assert lines[4].endswith("50.0 m above terrain (!)") and lines[5].endswith(" 0.0")
    assert any(line.startswith("  warning: item 3 NAV_WAYPOINT: altitude 50 m is above terrain") for line in lines)


def test_given_qgc_items_planned_above_terrain_then_check_says_so(capsys) -> None:
    result = _check_json(capsys, DATA / "qgc_terrain.plan")
    assert [item["alt_ref"] for item in result["items"]] == ["amsl", "amsl", "terrain"]
    assert result["items"][1]["alt_m"] == 571.5 and result["items"][2]["alt_m"] == 75.0
    notes = result["notes"]
    assert any("item 1 NAV_WAYPOINT: planned 80 m above terrain (QGroundControl AltitudeMode 3)" in n and
               "AMSL altitude 571.5 m" in n for n in notes)
    assert any("item 2 NAV_WAYPOINT: planned 75 m above terrain" in n and "frame 10" in n for n in notes)
    assert any(w.startswith("item 2 NAV_WAYPOINT: altitude 75 m is above terrain") for w in result["warnings"])


# -- 7. physical ranges at load ---------------------------------------------------------------------


HOME = "0\t0\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1"


def _wpl(*rows: str) -> str:
    return "QGC WPL 110\r\n" + "\r\n".join([HOME, *rows]) + "\r\n"


@pytest.mark.parametrize("row, fragment", [
    ("1\t0\t3\t16\t0\t0\t0\t0\t47.4\t8.55\t1e300\t1", "altitude 1e+300 m is outside [-1000, 100000] m"),
    ("1\t0\t3\t16\t0\t0\t0\t0\t47.4\t8.55\t-1500\t1", "altitude -1500.0 m is outside [-1000, 100000] m"),
    ("1\t0\t3\t18\t2\t0\t250000\t0\t47.4\t8.55\t80\t1", "loiter radius 250000.0 m is beyond 100000 m"),
    ("1\t0\t3\t17\t0\t0\t-1e6\t0\t47.4\t8.55\t80\t1", "loiter radius -1000000.0 m is beyond 100000 m"),
    ("1\t0\t3\t18\t-1\t0\t60\t0\t47.4\t8.55\t80\t1", "turns -1.0 turns is outside [0, 255] turns"),
    ("1\t0\t3\t18\t1000\t0\t60\t0\t47.4\t8.55\t80\t1", "turns 1000.0 turns is outside [0, 255] turns"),
    ("1\t0\t3\t19\t1e7\t0\t60\t0\t47.4\t8.55\t80\t1", "loiter time 10000000.0 s is outside [0, 65535] s"),
    ("1\t0\t2\t178\t0\t400\t-1\t0\t0\t0\t0\t1", "speed 400.0 m/s is outside (0, 300] m/s"),
    ("1\t0\t2\t178\t0\t-7\t-1\t0\t0\t0\t0\t1", "speed -7.0 m/s is outside (0, 300] m/s"),
    ("1\t0\t2\t178\t0\t20\t150\t0\t0\t0\t0\t1", "throttle 150.0 % is outside [0, 100] %"),
    ("1\t0\t2\t183\t9\t1e39\t0\t0\t0\t0\t0\t1", "param2 1e+39 is beyond the float32 range"),
    ("1\t0\t2\t183\t9\t1500\t0\t0\t1e12\t0\t0\t1", "x (param5) 1000000000000.0 does not fit the 32-bit integer"),
    ("1\t0\t3\t183\t9\t1500\t0\t0\t300\t0\t0\t1", "x (param5) 300.0 does not fit the 32-bit integer"),
    ("1\t0\t2\t183\t9\t1500\t0\t0\t0\t0\t4e38\t1", "z (altitude) 4e+38 is beyond the float32 range"),
    ("1\t0\t3\t16\t0\t-5\t0\t0\t47.4\t8.55\t80\t1", "acceptance radius -5.0 m is outside [0, 100000] m"),
    ("1\t0\t3\t19\tnan\t0\t60\t0\t47.4\t8.55\t80\t1", "param1 (the loiter time) is not given"),
])
def test_given_a_number_out_of_its_physical_range_then_the_load_refuses_it_naming_line_and_item(
        row: str, fragment: str) -> None:
    with pytest.raises(MissionFileError) as caught:
        loads_wpl(_wpl(row), "ranges.waypoints")
    assert fragment in caught.value.message
    assert (caught.value.line, caught.value.item, caught.value.path) == (3, 1, "ranges.waypoints")


def test_given_home_beyond_the_altitude_range_then_it_is_refused() -> None:
    text = _wpl("1\t0\t3\t16\t0\t0\t0\t0\t47.4\t8.55\t80\t1").replace("\t488\t", "\t2e5\t")
    with pytest.raises(MissionFileError, match="altitude 200000.0 m is outside") as caught:
        loads_wpl(text, "h.waypoints")
    assert caught.value.item == 0


@pytest.mark.parametrize("key, value, fragment", [
    ("airspeed_m_s", "400", "start.airspeed_m_s: 400.0 is outside [0, 300]"),
    ("alt_m", "1.0e+300", "start.alt_m: 1e+300 is outside [-1000, 100000]"),
    ("north_m", "5.0e+7", "start.north_m: 50000000.0 is outside"),
])
def test_given_a_yaml_start_state_out_of_range_then_it_is_refused(key: str, value: str, fragment: str) -> None:
    from carrot_mav.files.mission_files import loads_yaml

    text = (f"start: {{{key}: {value}}}\n"
            "items:\n  - {command: WAYPOINT, lat_deg: 1, lon_deg: 2, alt_m: 3}\n")
    with pytest.raises(MissionFileError) as caught:
        loads_yaml(text, "s.yaml")
    assert fragment in caught.value.message and caught.value.line == 1


def test_a_range_refusal_names_the_plan_item(capsys, tmp_path: Path) -> None:
    text = (DATA / "qgc_nulls.plan").read_text().replace("[0, 20, null, 0, 0, 0, 0]", "[0, 3e38, null, 0, 0, 0, 0]")
    path = tmp_path / "fast.plan"
    path.write_text(text)
    assert main(["upload", "--connect", "/dev/carrot-mav-no-such-port", "--timeout-s", "1", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and f"{path} item 5: DO_CHANGE_SPEED: speed 3e+38 m/s is outside (0, 300] m/s" in err


def test_geofence_values_must_be_sane() -> None:
    with pytest.raises(ValueError, match="at least 3 vertices"):
        FencePolygon(inclusion=True, vertices=((1.0, 2.0), (1.0, 3.0)))
    with pytest.raises(ValueError, match="latitude"):
        FenceCircle(inclusion=True, lat_deg=95.0, lon_deg=0.0, radius_m=5.0)
    assert GeoFence().empty and not GeoFence(circles=(FenceCircle(inclusion=True, lat_deg=0, lon_deg=0,
                                                                  radius_m=1.0),)).empty
