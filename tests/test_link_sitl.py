"""The Link against the real fake vehicle (``python -m sitl``, 10x speed-up, loopback UDP)."""

from __future__ import annotations

import math

import pytest

from carrot_mav.core.modes import ArduPlaneMode as PLANE_MODES
from carrot_mav.mavlink.link import Link
from carrot_mav.mavlink.telemetry import AutopilotKind
from tests.test_upload_download import fake_vehicle

pytest.importorskip("sitl.server")


@pytest.fixture(scope="module", params=["generic", "arduplane"])
def link(request):
    with fake_vehicle(request.param) as url, Link.connect(url) as link:
        link.wait_heartbeat(10.0)
        yield request.param, link


def test_identity(link):
    name, link = link
    expected = AutopilotKind.ARDUPILOT if name == "arduplane" else AutopilotKind.GENERIC
    assert link.vehicle.autopilot is expected and link.vehicle.is_fixed_wing


def test_streams_granted_and_measured_in_vehicle_time(link):
    """50 Hz: the arduplane personality denies it (cap 40) and 40 is granted; the
    generic one grants 50. Measured from time_boot_ms despite the 10x speed-up."""
    name, link = link
    report = link.request_streams(50.0, measure_s=3.0)
    expected = 40.0 if name == "arduplane" else 50.0
    assert report.granted_hz == {"GLOBAL_POSITION_INT": expected, "ATTITUDE": expected}
    assert report.rate_hz == pytest.approx(expected, rel=0.1)
    pos = link.position
    assert pos is not None and abs(pos.lat_deg + 35.36) < 0.05 and pos.ground_speed_m_s > 10.0


def test_guided_mode_home_and_a_heading_command(link):
    _, link = link
    assert link.set_mode(PLANE_MODES["GUIDED"]).accepted
    home = link.read_home(3.0)
    assert home is not None and home.lat_deg == pytest.approx(-35.363261, abs=1e-5)
    ack = link.change_heading(math.radians(90.0), 3.0, wait_s=1.0)
    assert ack is not None and ack.accepted
    link.wait_for(lambda m: m.get_type() == "HEARTBEAT", 2.0)
    assert link.heartbeat.mode_name == "GUIDED"
    assert link.stats.bad_data == 0
