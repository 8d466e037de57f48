"""Real third-party clients against the fake vehicle (CLIENTS.md), bounded:
MAVProxy (non-interactive: ``wp load`` a mission file, ``mode GUIDED``) and MAVSDK 4.x
(connect, read the position, upload and download with mission_raw)."""

import asyncio
import socket
import subprocess
import sys
import time

import pytest

from carrot_mav.files.mission_files import load_mission
from carrot_mav.mavlink.mission_compare import same_meaning
from tests.corpus import CONFORMANCE_LIKE
from tests.sitl_helpers import GUIDED, ROOT, running_sitl, stop_process

WPL_FILE = CONFORMANCE_LIKE / "ardupilot/home_integer_zeros.txt"
PLAN_FILE = CONFORMANCE_LIKE / "qgroundcontrol/arduplane_altitude_modes.plan"
GLOBAL_FRAMES = {0, 3, 5, 6, 10, 11}


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _matches(sent, got) -> bool:
    """Same items by meaning (ArduPlane reads commands without a location back in frame 0)."""
    return len(sent) == len(got) and all(same_meaning(a, b) for a, b in zip(sent, got))


def _download_or_none(gcs) -> list:
    """The vehicle's items 1..N, or [] while another client's mission transfer holds the
    vehicle busy (MAVProxy reads the mission itself as it connects)."""
    try:
        return gcs.download()[1:]
    except AssertionError:
        return []


def test_given_mavproxy_non_interactive_when_it_loads_a_mission_and_sets_guided_then_the_vehicle_has_both(tmp_path):
    pytest.importorskip("MAVProxy")
    port = _free_udp_port()
    with running_sitl("--endpoint", f"udpin:127.0.0.1:{port}", personality="arduplane", speedup=5.0) as (gcs, _):
        out = (tmp_path / "mavproxy.out").open("w")
        proxy = subprocess.Popen(
            [sys.executable, "-m", "MAVProxy.mavproxy", f"--master=udpout:127.0.0.1:{port}", "--target-system=1",
             "--target-component=1", "--non-interactive", "--no-state", f"--cmd=wp load {WPL_FILE}; mode GUIDED"],
            cwd=tmp_path, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT)
        try:
            gcs.wait("HEARTBEAT", lambda m: m.custom_mode == GUIDED, timeout_s=60.0)  # MAVProxy starts slowly
            expected = list(load_mission(WPL_FILE).items)[1:]
            deadline = time.monotonic() + 30.0
            while not _matches(expected, _download_or_none(gcs)):
                assert time.monotonic() < deadline, "the vehicle never got MAVProxy's mission"
                gcs.run_for(1.0)
        finally:
            stop_process(proxy, timeout_s=10.0)
            out.close()
        log = (tmp_path / "mavproxy.out").read_text()
        assert f"Sent all {len(expected) + 1} waypoints" in log
        assert "MISSION_ACK: TYPE_MISSION: ACCEPTED" in log
        assert "DO_SET_MODE: ACCEPTED" in log


def _to_raw(item, current_seq: int):
    from mavsdk.plugins.mission_raw import MissionItem as RawItem

    scale = 1e7 if item.frame in GLOBAL_FRAMES else 1.0
    return RawItem(seq=item.seq, frame=item.frame, command=item.command, current=int(item.seq == current_seq),
                   autocontinue=int(item.autocontinue), param1=item.param1, param2=item.param2, param3=item.param3,
                   param4=item.param4, x=round(item.lat_deg * scale), y=round(item.lon_deg * scale), z=item.alt_m,
                   mission_type=0)


def _from_raw(raw):
    from carrot_mav.core.mission import MissionItem

    scale = 1e-7 if raw.frame in GLOBAL_FRAMES else 1.0
    return MissionItem(seq=raw.seq, frame=raw.frame, command=raw.command, param1=raw.param1, param2=raw.param2,
                       param3=raw.param3, param4=raw.param4, lat_deg=raw.x * scale, lon_deg=raw.y * scale,
                       alt_m=raw.z, autocontinue=bool(raw.autocontinue))


async def _mavsdk_session(port: int, items):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=10.0)
        assert system is not None, "MAVSDK found no autopilot"
        telemetry = TelemetryAsync(system)
        position = await telemetry.position()
        deadline = time.monotonic() + 5.0
        while position.latitude_deg != position.latitude_deg:  # NaN until the first message
            assert time.monotonic() < deadline
            await asyncio.sleep(0.1)
            position = await telemetry.position()
        mission = MissionRawAsync(system)
        try:
            await asyncio.wait_for(mission.upload_mission([_to_raw(i, 1) for i in items]), 15.0)
            back = await asyncio.wait_for(mission.download_mission(), 15.0)
        except asyncio.TimeoutError:
            await mission.cancel_mission_upload()
            raise
        return position, [_from_raw(r) for r in back]


@pytest.mark.parametrize("personality", ["generic", "arduplane"])
def test_given_mavsdk_4_then_it_connects_reads_position_and_round_trips_a_mission_with_mission_raw(personality):
    pytest.importorskip("mavsdk")
    from mavsdk.logging import log_subscribe

    logs = []
    log_subscribe(lambda level, message, file, line: logs.append(message) or True)  # keep stdout clean
    port = _free_udp_port()
    items = list(load_mission(PLAN_FILE).items)
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", personality=personality, speedup=5.0) as (gcs, _):
        position, back = asyncio.run(asyncio.wait_for(_mavsdk_session(port, items), 45.0))
        home = gcs.wait("HOME_POSITION")
    assert abs(position.latitude_deg - home.latitude * 1e-7) < 0.01
    assert position.relative_altitude_m == pytest.approx(100.0, abs=2.0)
    first = 1 if personality == "arduplane" else 0  # arduplane keeps its own home as item 0
    assert _matches(items[first:], back[first:])
    if personality == "arduplane":
        assert back[0].lat_deg == pytest.approx(home.latitude * 1e-7, abs=1e-7)


def test_given_mavsdk_4_and_the_px4_personality_then_it_round_trips_a_px4_numbered_mission():
    """PX4 has no home item: MAVSDK's mission_raw sends item 0 as the first waypoint and gets
    every item back as sent (frames 3 as 6, its _INT twin)."""
    pytest.importorskip("mavsdk")
    from mavsdk.logging import log_subscribe

    from carrot_mav.core.numbering import without_home

    logs = []
    log_subscribe(lambda level, message, file, line: logs.append(message) or True)  # keep stdout clean
    port = _free_udp_port()
    items = list(without_home(load_mission(ROOT / "carrot_mav/app/missions/demo-px4.plan").items))
    with running_sitl("--endpoint", f"udpout:127.0.0.1:{port}", "--param", "MIS_TKO_LAND_REQ=0",
                      personality="px4", speedup=5.0) as (gcs, _):
        position, back = asyncio.run(asyncio.wait_for(_mavsdk_session(port, items), 45.0))
        home = gcs.wait("HOME_POSITION")
    assert abs(position.latitude_deg - home.latitude * 1e-7) < 0.01
    assert back[0].command == 16 and back[0].seq == 0
    assert _matches(items, back)
