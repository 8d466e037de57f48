"""A `.plan`'s geofence and rally points travel over MAVLink with the mission (mission_type
FENCE 1 / RALLY 2, items as QGroundControl writes them) and the fake vehicle holds them.

The state machines are joined in memory (the pipe of test_mission_client_pair); the
commands run in-process against a real ``python -m sitl`` over loopback UDP, arduplane and
px4 personalities. A raw pymavlink ground station (not the companion's client) sends the
broken fence uploads. Test data: tests/data/fence.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.core.errors import MissionFileError, ProtocolError
from carrot_mav.core.geofence import FenceCircle, GeoFence, RallyPoint
from carrot_mav.files.mission_files import dropped_by_format, load_mission, loads_mission, save_mission
from carrot_mav.mavlink.fence_items import (
    MISSION_TYPE_FENCE,
    MISSION_TYPE_RALLY,
    compare_fence,
    fence_from_items,
    fence_items,
    rally_from_items,
    rally_items,
)
from carrot_mav.mavlink.mission_client import MissionClient
from tests.test_mission_client_pair import HOME, Pipe, run
from tests.test_upload_download import fake_vehicle, run_cli

mission_server = pytest.importorskip("sitl.mission_server")
personality = pytest.importorskip("sitl.personality")

DATA = Path(__file__).resolve().parent / "data" / "fence"
FENCED = DATA / "fenced_land.plan"
TOL_DEG = 1e-7


def assert_same_fence(expected: GeoFence, got: GeoFence | None) -> None:
    """Same polygons (vertices within 1e-7 deg) and circles (centre within 1e-7 deg, radius within 1 mm)."""
    assert got is not None
    assert [p.inclusion for p in got.polygons] == [p.inclusion for p in expected.polygons]
    for mine, theirs in zip(expected.polygons, got.polygons):
        assert len(theirs.vertices) == len(mine.vertices)
        for a, b in zip(mine.vertices, theirs.vertices):
            assert a == pytest.approx(b, abs=TOL_DEG)
    assert [c.inclusion for c in got.circles] == [c.inclusion for c in expected.circles]
    for mine, theirs in zip(expected.circles, got.circles):
        assert (theirs.lat_deg, theirs.lon_deg) == pytest.approx((mine.lat_deg, mine.lon_deg), abs=TOL_DEG)
        assert theirs.radius_m == pytest.approx(mine.radius_m, abs=1e-3)


def assert_same_rally(expected, got) -> None:
    assert len(got) == len(expected)
    for mine, theirs in zip(expected, got):
        assert (theirs.lat_deg, theirs.lon_deg) == pytest.approx((mine.lat_deg, mine.lon_deg), abs=TOL_DEG)
        assert theirs.alt_m == pytest.approx(mine.alt_m, abs=1e-3)


# ---- items, both ways ---------------------------------------------------------------------

def test_given_the_fenced_plan_then_its_items_are_as_qgc_sends_them_and_read_back_to_the_same_fence():
    mission = load_mission(FENCED)
    items = fence_items(mission.fence)
    assert [i.command for i in items] == [5001] * 4 + [5004]
    assert {i.frame for i in items} == {0} and not any(i.autocontinue for i in items)
    assert [i.param1 for i in items] == [4.0] * 4 + [45.5]
    assert [i.seq for i in items] == list(range(5))
    assert fence_from_items(items) == mission.fence
    rally = rally_items(mission.rally_points)
    assert [(i.command, i.frame, i.alt_m) for i in rally] == [(5100, 3, 50.0), (5100, 3, 75.0)]
    assert rally_from_items(rally) == mission.rally_points


def test_given_a_polygon_whose_count_changes_midway_or_that_ends_early_then_the_list_is_unreadable():
    items = list(fence_items(load_mission(FENCED).fence))
    with pytest.raises(ProtocolError, match="item 2"):
        fence_from_items([*items[:2], items[2].__class__(**{**_fields(items[2]), "param1": 5.0}), *items[3:]])
    with pytest.raises(ProtocolError, match="ends after 3"):
        fence_from_items([*items[:3], items[4]])
    with pytest.raises(ProtocolError, match="not NAV_RALLY_POINT"):
        rally_from_items(items[:1])


def _fields(item) -> dict:
    return {name: getattr(item, name) for name in item.__slots__}


# ---- the state machines, in memory -------------------------------------------------------

@pytest.mark.parametrize("name", ["generic", "arduplane", "px4"])
def test_given_each_personality_when_fence_and_rally_go_up_then_each_list_is_held_apart_from_the_mission(name):
    mission = load_mission(FENCED)
    server = mission_server.MissionServer(personality=personality.personality(name), home=HOME)
    pipe = Pipe(loss=0.0, seed=0)
    for kind, items in ((MISSION_TYPE_FENCE, fence_items(mission.fence)),
                        (MISSION_TYPE_RALLY, rally_items(mission.rally_points))):
        client = MissionClient(target_system=1, target_component=1, mission_type=kind)
        run(client, server, client.start_upload(items, 0.0), pipe)
        assert client.ok, client.error
        run(client, server, client.start_download(0.0), pipe)
        assert client.ok, client.error
        got = client.items
        if kind == MISSION_TYPE_FENCE:
            assert compare_fence(items, got) == []
            assert_same_fence(mission.fence, fence_from_items(got))
        else:
            assert_same_rally(mission.rally_points, rally_from_items(got))
    assert server.items == () or len(server.items) <= 1  # the mission list is untouched
    if name == "arduplane":  # ArduPilot's get_item: frame 0, no altitude for fence items
        assert {i.frame for i in server.lists[MISSION_TYPE_FENCE]} == {0}


def test_given_a_held_fence_when_an_upload_is_cut_midway_then_the_old_fence_stays():
    mission = load_mission(FENCED)
    items = fence_items(mission.fence)
    server = mission_server.MissionServer(personality=personality.personality("arduplane"), home=HOME)
    pipe = Pipe(loss=0.0, seed=0)
    client = MissionClient(target_system=1, target_component=1, mission_type=MISSION_TYPE_FENCE)
    run(client, server, client.start_upload(items, 0.0), pipe)
    held = server.lists[MISSION_TYPE_FENCE]
    assert len(held) == 5
    run(client, server, client.start_upload(items[:4], 0.0), pipe, kill_after=0.12)
    assert not client.ok
    for t in (20.0, 40.0):  # the vehicle's own 8 s timeout ends the upload
        server.poll(t)
    assert not server.busy and server.lists[MISSION_TYPE_FENCE] == held


# ---- the commands over UDP ---------------------------------------------------------------

@pytest.fixture(scope="module", params=["arduplane", "px4"])
def vehicle(request):
    with fake_vehicle(request.param) as url:
        yield request.param, url


def _download(capsys, url: str, out: Path):
    code, summary, err = run_cli(capsys, "download", "--connect", url, "-o", str(out), "--json")
    assert code == 0, err
    return summary, load_mission(out), err


def test_given_a_fenced_plan_when_uploaded_and_downloaded_then_fence_and_rally_come_back_by_value(
        vehicle, capsys, tmp_path):
    name, url = vehicle
    code, summary, err = run_cli(capsys, "upload", "--connect", url, str(FENCED), "--json")
    assert code == 0, (summary, err)
    assert (summary["fence_items"], summary["fence_verified"]) == (5, True)
    assert (summary["rally_items"], summary["rally_verified"]) == (2, True)
    down, got, _ = _download(capsys, url, tmp_path / "back.plan")
    assert (down["fence_items"], down["rally_items"]) == (5, 2)
    sent = load_mission(FENCED)
    assert_same_fence(sent.fence, got.fence)
    assert_same_rally(sent.rally_points, got.rally_points)


def test_given_a_fenced_vehicle_when_a_plan_without_fence_is_uploaded_then_the_fence_is_left_as_it_was(
        vehicle, capsys, tmp_path):
    _, url = vehicle
    assert run_cli(capsys, "upload", "--connect", url, str(FENCED), "--json")[0] == 0
    code, summary, err = run_cli(capsys, "upload", "--connect", url, str(DATA / "no_fence.plan"), "--json")
    assert code == 0, err
    assert summary["fence_items"] is None and summary["rally_items"] is None
    _, got, _ = _download(capsys, url, tmp_path / "back.plan")
    assert_same_fence(load_mission(FENCED).fence, got.fence)
    assert len(got.rally_points) == 2


def test_given_a_plan_with_a_null_vertex_when_uploaded_then_refused_at_load_and_the_vehicle_keeps_its_fence(
        vehicle, capsys, tmp_path):
    _, url = vehicle
    assert run_cli(capsys, "upload", "--connect", url, str(FENCED), "--json")[0] == 0
    with pytest.raises(Exception) as refused:  # noqa: PT011 - the CLI's own error, whatever its class
        load_mission(DATA / "null_vertex.plan")
    assert "null_vertex.plan" in str(refused.value) and "geoFence.polygons[0].polygon[2]" in str(refused.value)
    code = run_cli(capsys, "upload", "--connect", url, str(DATA / "null_vertex.plan"))[0]
    assert code == 2
    _, got, _ = _download(capsys, url, tmp_path / "back.plan")
    assert_same_fence(load_mission(FENCED).fence, got.fence)


class RawGcs:
    """A bare pymavlink ground station for fence uploads the companion would never send."""

    def __init__(self, url: str) -> None:
        self.conn = mavutil.mavlink_connection(url, source_system=250,
                                               source_component=190)
        self.conn.wait_heartbeat(timeout=10)

    def close(self) -> None:
        self.conn.close()

    def wait(self, types: set[str], timeout_s: float = 5.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(type=list(types), blocking=True, timeout=0.5)
            if msg is not None and getattr(msg, "mission_type", 0) == MISSION_TYPE_FENCE:
                return msg
        raise AssertionError(f"no {types} within {timeout_s} s")

    def upload(self, items, *, bad_x_at: int | None = None, cancel_after: int | None = None) -> int | None:
        """Send a fence; item ``bad_x_at`` with latitude 214 deg; cancel after ``cancel_after``
        items. The vehicle's MISSION_ACK result (None when we cancelled)."""
        self.conn.mav.mission_count_send(1, 1, len(items), MISSION_TYPE_FENCE)
        sent = 0
        while True:
            msg = self.wait({"MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"})
            if msg.get_type() == "MISSION_ACK":
                return int(msg.type)
            if cancel_after is not None and sent >= cancel_after:
                self.conn.mav.mission_ack_send(1, 1, M.MAV_MISSION_OPERATION_CANCELLED, MISSION_TYPE_FENCE)
                return None
            item = items[msg.seq]
            x = 2_140_000_000 if msg.seq == bad_x_at else round(item.lat_deg * 1e7)
            self.conn.mav.mission_item_int_send(1, 1, item.seq, item.frame, item.command, 0, 0, item.param1,
                                                0, 0, 0, x, round(item.lon_deg * 1e7), 0, MISSION_TYPE_FENCE)
            sent += 1


def test_given_a_held_fence_when_a_broken_fence_upload_fails_then_the_vehicle_keeps_the_old_one(
        vehicle, capsys, tmp_path):
    _, url = vehicle
    assert run_cli(capsys, "upload", "--connect", url, str(FENCED), "--json")[0] == 0
    other = [item.__class__(**{**_fields(item), "lat_deg": item.lat_deg + 0.01})
             for item in fence_items(load_mission(FENCED).fence)]
    gcs = RawGcs(url)
    try:
        assert gcs.upload(other, bad_x_at=2) == M.MAV_MISSION_INVALID_PARAM5_X
        assert gcs.upload(other, cancel_after=3) is None
    finally:
        gcs.close()
    _, got, _ = _download(capsys, url, tmp_path / "back.plan")
    assert_same_fence(load_mission(FENCED).fence, got.fence)


def test_given_a_fenced_vehicle_when_saved_as_waypoints_then_a_warning_names_what_was_dropped(
        vehicle, capsys, tmp_path):
    _, url = vehicle
    assert run_cli(capsys, "upload", "--connect", url, str(FENCED), "--json")[0] == 0
    out = tmp_path / "back.waypoints"
    code, summary, err = run_cli(capsys, "download", "--connect", url, "-o", str(out), "--json")
    assert code == 0
    assert summary["dropped"] == ["the geofence (1 inclusion polygon, 1 exclusion circle)", "2 rally points"]
    assert f"{out} cannot hold the geofence (1 inclusion polygon, 1 exclusion circle) and 2 rally points" in err
    assert load_mission(out).fence is None and len(load_mission(out).items) == 5


def test_given_a_fenced_mission_then_each_format_says_what_it_cannot_hold():
    mission = load_mission(FENCED)
    assert dropped_by_format(mission, "x.plan") == []
    assert dropped_by_format(mission, "x.waypoints") == dropped_by_format(mission, "x.txt") == [
        "the geofence (1 inclusion polygon, 1 exclusion circle)", "2 rally points"]
    assert dropped_by_format(load_mission(DATA / "no_fence.plan"), "x.waypoints") == []
    assert dropped_by_format(mission, "x.yaml") == []
    assert math.isclose(mission.fence.circles[0].radius_m, 45.5)


def test_given_a_fenced_mission_with_a_return_point_when_written_as_yaml_then_it_reads_back_equal(tmp_path):
    plan = load_mission(FENCED)
    fence = GeoFence(polygons=plan.fence.polygons,
                     circles=(*plan.fence.circles, FenceCircle(inclusion=True, lat_deg=-35.36, lon_deg=149.17,
                                                               radius_m=2500.25)),
                     breach_return=RallyPoint(lat_deg=-35.3622222, lon_deg=149.1644444, alt_m=60.5))
    mission = plan.__class__(items=plan.items, fence=fence, rally_points=plan.rally_points)
    assert save_mission(mission, tmp_path / "m.yaml") == []
    back = load_mission(tmp_path / "m.yaml")
    assert back.fence == fence and back.rally_points == plan.rally_points
    assert load_mission(tmp_path / "m.yaml").items == plan.items


YAML_BASE = "origin: {lat_deg: -35.36, lon_deg: 149.16}\nitems:\n  - {command: waypoint, lat_deg: -35.361, lon_deg: 149.163, alt_m: 80}\n"


@pytest.mark.parametrize(("extra", "expected"), [
    ("fence: 3\n", "m.yaml:4: fence: must be a mapping"),
    ("fence:\n  polygon: []\n", "m.yaml:5: fence: unknown key 'polygon'"),
    ("fence:\n  polygons:\n    - {inclusion: true, vertices: [[1, 2], [3, .nan], [5, 6]]}\n",
     "m.yaml:6: fence.polygons[0].vertices[1]: must be [lat_deg, lon_deg]"),
    ("fence:\n  polygons:\n    - {inclusion: true, vertices: [[1, 2], [3, 4]]}\n",
     "m.yaml:6: fence.polygons[0]: a fence polygon needs at least 3 vertices"),
    ("fence:\n  circles:\n    - {inclusion: false, lat_deg: 1, lon_deg: 2, radius_m: -1}\n",
     "m.yaml:6: fence.circles[0]: a fence circle radius must be a finite number > 0 m"),
    ("rally_points:\n  - {lat_deg: 95, lon_deg: 1, alt_m: 3}\n", "m.yaml:5: rally_points[0]: latitude must be"),
    ("rally_points:\n  - {lat_deg: 5, lon_deg: 1}\n", "m.yaml:5: rally_points[0]: missing key 'alt_m'"),
])
def test_given_a_bad_yaml_fence_or_rally_point_then_refused_naming_the_key_and_line(extra, expected):
    with pytest.raises(MissionFileError) as refused:
        loads_mission(YAML_BASE + extra, "m.yaml")
    assert str(refused.value).startswith(expected), str(refused.value)


def test_given_fly_upload_then_the_fence_and_rally_points_follow_the_verified_mission(vehicle):
    from carrot_mav.app.commands.fly import _upload
    from carrot_mav.mavlink.link import Link

    _, url = vehicle
    link = Link.connect(url)
    try:
        sent = _upload(link, link.wait_heartbeat(10.0), load_mission(FENCED))
    finally:
        link.close()
    assert sent == {"fence_items": 5, "fence_verified": True, "rally_items": 2, "rally_verified": True}


def test_given_the_fence_example_in_missions_readme_then_it_loads_as_documented():
    readme = (Path(__file__).resolve().parents[1] / "missions" / "README.md").read_text(encoding="utf-8")
    blocks = [block.split("```", 1)[0] for block in readme.split("```yaml\n")[1:]]
    example = next(block for block in blocks if block.startswith("fence:"))
    mission = loads_mission(YAML_BASE + example, "readme-fence.yaml")
    assert [p.inclusion for p in mission.fence.polygons] == [True] and len(mission.fence.polygons[0].vertices) == 3
    assert [(c.inclusion, c.radius_m) for c in mission.fence.circles] == [(False, 45.5)]
    assert [(p.lat_deg, p.alt_m) for p in mission.rally_points] == [(-35.3654, 50.0)]


class NoFenceServer(mission_server.MissionServer):
    """A vehicle without fence or rally support: it refuses both lists (MAV_MISSION_UNSUPPORTED)."""

    def handle(self, msg, now_s):
        kind = int(getattr(msg, "mission_type", 0))
        if kind in (MISSION_TYPE_FENCE, MISSION_TYPE_RALLY) and msg.get_type().startswith("MISSION_"):
            return [M.MAVLink_mission_ack_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  M.MAV_MISSION_UNSUPPORTED, kind)]
        return super().handle(msg, now_s)


def test_given_a_vehicle_without_fence_support_then_upload_fails_naming_it_and_download_saves_with_a_warning(
        capsys, tmp_path):
    from tests.test_upload_download import free_udp_port, peer_with_server

    server = NoFenceServer(personality=personality.GENERIC, home=HOME)
    port = free_udp_port()
    url = f"udpin:127.0.0.1:{port}"
    with peer_with_server(port, server):
        code, summary, err = run_cli(capsys, "upload", "--connect", url, str(FENCED), "--json", "--timeout-s", "10")
        assert code == 1 and summary["verified"] is True and summary["ok"] is False
        assert "vehicle rejected the fence upload: MAV_MISSION_UNSUPPORTED" in summary["error"]
        code, summary, err = run_cli(capsys, "download", "--connect", url, "-o", str(tmp_path / "back.plan"),
                                     "--json", "--timeout-s", "10")
    assert code == 0 and summary["fence_items"] is None and summary["rally_items"] is None
    assert "fence and rally points could not be read" in err and len(summary["warnings"]) == 1
    assert load_mission(tmp_path / "back.plan").fence is None and len(load_mission(tmp_path / "back.plan").items) == 5
