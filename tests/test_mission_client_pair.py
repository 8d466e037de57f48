"""The companion's MissionClient against the fake vehicle's MissionServer, joined in memory.

Every message is packed to MAVLink 2 bytes and parsed again on the other side (as on a
real link), may be dropped by a seeded lossy pipe, and arrives one tick later. Time is
simulated (50 ms ticks), so the spec's timeouts run exactly and fast.
"""

from __future__ import annotations

import random

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.errors import LinkTimeout
from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import MissionItem
from carrot_mav.mavlink.mission_client import MissionClient
from carrot_mav.mavlink.mission_transfer import compare_missions

mission_server = pytest.importorskip("sitl.mission_server")
personality = pytest.importorskip("sitl.personality")

HOME = GeoPoint(lat_deg=-35.3632621, lon_deg=149.1652374, alt_m=584.0)
TICK_S = 0.05


def demo_items() -> list[MissionItem]:
    """Home, waypoints in frame 6 and 3, a loiter, a speed change, a jump (frame 2)."""
    return [
        MissionItem(seq=0, frame=0, command=16, lat_deg=HOME.lat_deg, lon_deg=HOME.lon_deg, alt_m=HOME.alt_m),
        MissionItem(seq=1, frame=6, command=16, lat_deg=-35.3600001, lon_deg=149.1700009, alt_m=100.0),
        MissionItem(seq=2, frame=3, command=16, param2=25.0, lat_deg=-35.3550123, lon_deg=149.1750456, alt_m=110.5),
        MissionItem(seq=3, frame=2, command=178, param1=0.0, param2=24.0, param3=-1.0),
        MissionItem(seq=4, frame=3, command=18, param1=2.0, param3=-80.0, lat_deg=-35.3580777,
                    lon_deg=149.1620333, alt_m=120.0),
        MissionItem(seq=5, frame=2, command=177, param1=2.0, param2=1.0),
        MissionItem(seq=6, frame=3, command=20),
    ]


class Pipe:
    """Two parsers, a lossy one-tick delay in each direction."""

    def __init__(self, loss: float, seed: int) -> None:
        self.rng = random.Random(seed)
        self.loss = loss
        self.companion = mavlink2.MAVLink(None, srcSystem=255, srcComponent=191)
        self.vehicle = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        self.to_vehicle: list = []
        self.to_companion: list = []
        self.dead = False

    def _carry(self, msgs, packer, parser, queue) -> None:
        for msg in msgs:
            if msg.get_type() == "STATUSTEXT":
                continue
            if self.dead or self.rng.random() < self.loss:
                continue
            queue.append(parser.decode(bytearray(msg.pack(packer))))

    def send_to_vehicle(self, msgs) -> None:
        self._carry(msgs, self.companion, mavlink2.MAVLink(None), self.to_vehicle)

    def send_to_companion(self, msgs) -> None:
        self._carry(msgs, self.vehicle, mavlink2.MAVLink(None), self.to_companion)


def run(client: MissionClient, server, first, pipe: Pipe, *, limit_s: float = 120.0, kill_after=None) -> float:
    """Tick both state machines until the client is done; returns the simulated time."""
    t = 0.0
    pipe.send_to_vehicle(first)
    while not client.done and t < limit_s:
        t += TICK_S
        if kill_after is not None and t >= kill_after:
            pipe.dead = True
        inbound, pipe.to_vehicle = pipe.to_vehicle, []
        for msg in inbound:
            pipe.send_to_companion(server.handle(msg, t))
        pipe.send_to_companion(server.poll(t))
        inbound, pipe.to_companion = pipe.to_companion, []
        for msg in inbound:
            pipe.send_to_vehicle(client.handle(msg, t))
        pipe.send_to_vehicle(client.poll(t))
    return t


def make(name: str):
    server = mission_server.MissionServer(personality=personality.personality(name), home=HOME)
    return server, MissionClient(target_system=1, target_component=1)


@pytest.mark.parametrize("name", ["generic", "arduplane"])
def test_upload_then_download_returns_the_same_items(name):
    """Given either personality, when a mission is uploaded then read back, then the
    items match (arduplane: item 0 is its own home and frame 6 comes back as 3)."""
    server, client = make(name)
    pipe = Pipe(loss=0.0, seed=0)
    run(client, server, client.start_upload(demo_items(), 0.0), pipe)
    assert client.ok, client.error
    run(client, server, client.start_download(0.0), pipe)
    assert client.ok, client.error
    got = list(client.items)
    keeps_home = name == "arduplane"
    assert compare_missions(demo_items(), got, keeps_home=keeps_home) == []
    if keeps_home:
        assert (got[0].lat_deg, got[0].lon_deg) == pytest.approx((HOME.lat_deg, HOME.lon_deg), abs=1e-7)
        assert got[1].frame == 3
    else:
        assert got[0].matches(demo_items()[0], position_tol_deg=1e-7)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("name", ["generic", "arduplane"])
def test_upload_and_read_back_survive_thirty_percent_loss(name, seed):
    """At 30 % loss each way, the spec's timeouts and retries carry the upload through,
    and the read-back (one retry allowed, as upload_and_verify does) matches."""
    server, client = make(name)
    pipe = Pipe(loss=0.3, seed=seed)
    run(client, server, client.start_upload(demo_items(), 0.0), pipe)
    assert client.ok, client.error
    for _ in range(3):
        run(client, server, client.start_download(0.0), pipe)
        if client.ok:
            break
    assert client.ok, client.error
    assert compare_missions(demo_items(), list(client.items), keeps_home=name == "arduplane") == []


def test_dead_link_fails_cleanly_and_keeps_the_old_mission():
    """Given a stored mission, when the link dies mid upload, then the client fails with
    LinkTimeout in bounded time, the old mission is intact and the server is idle again."""
    server, client = make("generic")
    pipe = Pipe(loss=0.0, seed=0)
    run(client, server, client.start_upload(demo_items()[:3], 0.0), pipe)
    assert client.ok
    old = server.items
    t = run(client, server, client.start_upload(demo_items(), 0.0), pipe, kill_after=0.2)
    assert isinstance(client.error, LinkTimeout)
    assert t < 15.0
    for _ in range(200):  # let the server's own 8 s silence timeout pass
        t += TICK_S
        server.poll(t + 10.0)
    assert server.items == old and not server.busy


def test_clear_then_download_is_empty():
    server, client = make("generic")
    pipe = Pipe(loss=0.0, seed=1)
    run(client, server, client.start_upload(demo_items(), 0.0), pipe)
    run(client, server, client.start_clear(0.0), pipe)
    assert client.ok
    run(client, server, client.start_download(0.0), pipe)
    assert client.ok and client.items == ()
