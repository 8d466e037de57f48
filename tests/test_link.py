"""The Link over real loopback UDP, against a small pymavlink autopilot written here.

The peer runs in a thread for one test (bounded lifetime), streams in its own vehicle
time (``speedup`` x wall time, so rates are judged from ``time_boot_ms`` as the
companion must), answers commands with COMMAND_ACK and can misbehave on request.
"""

from __future__ import annotations

import hashlib
import logging
import os
import queue
import threading
import time

import pytest

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.errors import LinkTimeout, ProtocolError
from carrot_mav.mavlink.endpoints import signing_key_from_file
from carrot_mav.mavlink.link import Link
from carrot_mav.mavlink.telemetry import AutopilotKind

M = mavlink2
STREAM_OF_ID = {M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: "GLOBAL_POSITION_INT", M.MAVLINK_MSG_ID_ATTITUDE: "ATTITUDE"}
HOME = (-35.3632621, 149.1652374, 584.0)


class Peer:
    """A loopback autopilot: heartbeats, two streams, COMMAND_ACKs, an optional mission server."""

    def __init__(self, port: int, *, sysid: int = 1, autopilot: int = M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                 max_rate_hz: float = 40.0, answer_intervals: bool = True, speedup: float = 1.0,
                 signing_key: bytes | None = None, decoys: bool = False, home_position: bool = True,
                 mission_server=None, lifetime_s: float = 20.0) -> None:
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid,
                                               source_component=1, dialect="ardupilotmega")
        if signing_key is not None:
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        self.sysid, self.autopilot, self.max_rate_hz = sysid, autopilot, max_rate_hz
        self.answer_intervals, self.speedup, self.decoys = answer_intervals, speedup, decoys
        self.home_position, self.mission_server = home_position, mission_server
        self.rates = {"GLOBAL_POSITION_INT": 1.0, "ATTITUDE": 1.0}
        self.custom_mode = 12
        self.received: list = []
        self.foreign_ack_first = False
        self._actions: queue.Queue = queue.Queue()
        self._stop = threading.Event()
        self._t0 = time.monotonic()
        self._hb_paused_until = 0.0
        self._end = time.monotonic() + lifetime_s
        self._due = dict.fromkeys(self.rates, 0.0)
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> Peer:  # noqa: PYI034
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.conn.close()

    # -- controls (called from the test thread) ----------------------------------------
    def reboot(self) -> None:
        self._actions.put(("reboot", None))

    def pause_heartbeats(self, seconds: float) -> None:
        self._actions.put(("pause", seconds))

    def inject(self, data: bytes) -> None:
        self._actions.put(("raw", data))

    def received_types(self) -> list[str]:
        return [m.get_type() for m in list(self.received)]

    # -- the peer's loop -----------------------------------------------------------------
    def vehicle_time_s(self) -> float:
        return (time.monotonic() - self._t0) * self.speedup

    def _send_as(self, msg, system: int, component: int) -> None:
        mav = self.conn.mav
        saved = (mav.srcSystem, mav.srcComponent)
        mav.srcSystem, mav.srcComponent = system, component
        try:
            mav.send(msg)
        finally:
            mav.srcSystem, mav.srcComponent = saved

    def _heartbeats(self) -> None:
        if self.decoys:
            self._send_as(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3), 255, 190)
            self._send_as(M.MAVLink_heartbeat_message(M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID,
                                                      0, 0, 4, 3), self.sysid, 191)
            self._send_as(M.MAVLink_heartbeat_message(M.MAV_TYPE_CAMERA, M.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3),
                          self.sysid, 100)
            self._send_as(M.MAVLink_heartbeat_message(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4, 0, 0, 4, 3),
                          self.sysid + 1, 2)
            if time.monotonic() - self._t0 < 0.3:
                return  # decoys only, at first
        if time.monotonic() >= self._hb_paused_until:
            self.conn.mav.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, self.autopilot, 129,
                                                           self.custom_mode, 4, 3))

    def _stream(self, name: str, t_s: float) -> None:
        ms = int(t_s * 1000)
        if name == "GLOBAL_POSITION_INT":
            msg = M.MAVLink_global_position_int_message(ms, int(HOME[0] * 1e7), int(HOME[1] * 1e7),
                                                        684000, 100000, 2200, 0, 0, 0)
        else:
            msg = M.MAVLink_attitude_message(ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.conn.mav.send(msg)

    def _run(self) -> None:
        next_hb = 0.0
        due = self._due
        while not self._stop.is_set() and time.monotonic() < self._end:
            self._do_actions()
            for _ in range(100):
                msg = self.conn.recv_msg()
                if msg is None:
                    break
                self._handle(msg)
            now = time.monotonic()
            if now >= next_hb:
                self._heartbeats()
                next_hb = now + 0.25
            t = self.vehicle_time_s()
            for name, rate in self.rates.items():
                if due[name] > t + 1.0:  # rebooted: the clock went back
                    due[name] = t
                if t - due[name] > 1.0:
                    due[name] = t
                while due[name] <= t:
                    self._stream(name, due[name])
                    due[name] += 1.0 / rate
            if self.mission_server is not None:
                for reply in self.mission_server.poll(t):
                    self.conn.mav.send(reply)
            self.conn.select(0.002)

    def _do_actions(self) -> None:
        while True:
            try:
                kind, arg = self._actions.get_nowait()
            except queue.Empty:
                return
            if kind == "reboot":
                self._t0 = time.monotonic()
            elif kind == "pause":
                self._hb_paused_until = time.monotonic() + arg
            elif kind == "raw":
                self.conn.write(arg)

    def _ack(self, command: int, result: int, target=(255, 191)) -> None:
        self.conn.mav.send(M.MAVLink_command_ack_message(command, result, 0, 0, *target))

    def _handle(self, msg) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return
        self.received.append(msg)
        if kind == "COMMAND_LONG":
            self._command(msg)
        elif kind == "REQUEST_DATA_STREAM":
            name = {M.MAV_DATA_STREAM_POSITION: "GLOBAL_POSITION_INT", M.MAV_DATA_STREAM_EXTRA1: "ATTITUDE"}
            if msg.req_stream_id in name and msg.start_stop:
                self._set_rate(name[msg.req_stream_id], float(msg.req_message_rate))
        elif kind.startswith("MISSION_") and self.mission_server is not None:
            for reply in self.mission_server.handle(msg, self.vehicle_time_s()):
                self.conn.mav.send(reply)

    def _set_rate(self, name: str, rate_hz: float) -> None:
        self.rates[name] = rate_hz
        self._due[name] = self.vehicle_time_s()

    def _command(self, msg) -> None:
        cmd = msg.command
        if cmd == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            if not self.answer_intervals:
                return
            rate = 1e6 / msg.param2
            if rate > self.max_rate_hz + 1e-6 or int(msg.param1) not in STREAM_OF_ID:
                self._ack(cmd, M.MAV_RESULT_DENIED)
                return
            self._set_rate(STREAM_OF_ID[int(msg.param1)], rate)
            self._ack(cmd, M.MAV_RESULT_ACCEPTED)
        elif cmd == M.MAV_CMD_DO_SET_MODE:
            if self.foreign_ack_first:
                self._ack(cmd, M.MAV_RESULT_DENIED, target=(42, 1))
            ok = int(msg.param1) == 1 and int(msg.param2) in (0, 5, 10, 11, 12, 15)
            if ok:
                self.custom_mode = int(msg.param2)
            self._ack(cmd, M.MAV_RESULT_ACCEPTED if ok else M.MAV_RESULT_DENIED)
        elif cmd == M.MAV_CMD_REQUEST_MESSAGE:
            if int(msg.param1) == M.MAVLINK_MSG_ID_HOME_POSITION and self.home_position:
                self._ack(cmd, M.MAV_RESULT_ACCEPTED)
                self.conn.mav.send(M.MAVLink_home_position_message(
                    int(HOME[0] * 1e7), int(HOME[1] * 1e7), int(HOME[2] * 1000), 0, 0, 0, [1, 0, 0, 0], 0, 0, 0))
            else:
                self._ack(cmd, M.MAV_RESULT_UNSUPPORTED)
        else:
            self._ack(cmd, M.MAV_RESULT_UNSUPPORTED)


def open_link(**kwargs) -> Link:
    return Link.connect("udpin:127.0.0.1:0", **kwargs)


def pump(link: Link, seconds: float) -> None:
    """Run the caller's loop for a while (bounded)."""
    end = link.now() + seconds
    while link.now() < end:
        link.recv(end - link.now())


# -- identity and heartbeat ---------------------------------------------------------------


def test_wait_heartbeat_ignores_gcs_companions_and_other_components():
    """Given a GCS, another companion, a camera and a second vehicle's component 2
    heartbeating first, the link locks onto system 7 component 1 and names ArduPilot."""
    with open_link(target_component=1) as link, Peer(link.local_port, sysid=7, decoys=True):
        info = link.wait_heartbeat(3.0)
        assert (info.system_id, info.component_id) == (7, 1)
        assert info.autopilot is AutopilotKind.ARDUPILOT and info.is_fixed_wing
        assert link.target_system == 7 and link.stats.foreign > 0


def test_wait_heartbeat_times_out_cleanly_with_nobody_there():
    with open_link() as link:
        t0 = time.monotonic()
        with pytest.raises(LinkTimeout):
            link.wait_heartbeat(0.3)
        assert time.monotonic() - t0 < 1.0


def test_companion_heartbeats_as_onboard_controller_component_191():
    with open_link(heartbeat_period_s=0.2) as link, Peer(link.local_port, autopilot=M.MAV_AUTOPILOT_GENERIC) as peer:
        assert link.wait_heartbeat(3.0).autopilot is AutopilotKind.GENERIC
        pump(link, 1.0)
        beats = [m for m in list(peer.received) if m.get_type() == "HEARTBEAT"]
        assert 4 <= len(beats) <= 7
        assert all(b.type == M.MAV_TYPE_ONBOARD_CONTROLLER and b.autopilot == M.MAV_AUTOPILOT_INVALID for b in beats)
        assert {(b.get_srcSystem(), b.get_srcComponent()) for b in beats} == {(255, 191)}


def test_default_heartbeat_period_is_one_second():
    import inspect

    assert inspect.signature(Link.connect).parameters["heartbeat_period_s"].default == 1.0


# -- streams ------------------------------------------------------------------------------


def test_denied_rate_is_lowered_and_the_granted_rate_is_measured_in_vehicle_time():
    """Given a vehicle that caps at 40 Hz and runs 4x faster than the wall, when 50 Hz is
    asked, then 40 Hz is granted and measured from time_boot_ms (not wall arrival)."""
    with open_link() as link, Peer(link.local_port, max_rate_hz=40.0, speedup=4.0):
        link.wait_heartbeat(3.0)
        report = link.request_streams(50.0, measure_s=1.5)
        assert report.method == {"GLOBAL_POSITION_INT": "interval", "ATTITUDE": "interval"}
        assert report.granted_hz["GLOBAL_POSITION_INT"] == pytest.approx(40.0)
        assert report.measured_hz["GLOBAL_POSITION_INT"] == pytest.approx(40.0, rel=0.1)
        assert report.rate_hz == pytest.approx(40.0, rel=0.1)


def test_no_answer_to_set_message_interval_falls_back_to_request_data_stream():
    with open_link() as link, Peer(link.local_port, answer_intervals=False, speedup=2.0) as peer:
        link.wait_heartbeat(3.0)
        report = link.request_streams(10.0, timeout_s=0.2, measure_s=1.5)
        assert set(report.method.values()) == {"data_stream"}
        assert "REQUEST_DATA_STREAM" in peer.received_types()
        assert report.measured_hz["ATTITUDE"] == pytest.approx(10.0, rel=0.1)


def test_latest_typed_values_and_their_age():
    with open_link() as link, Peer(link.local_port, speedup=1.0):
        link.wait_heartbeat(3.0)
        link.request_streams(20.0, measure_s=0.3)
        value = None
        end = link.now() + 2.0
        while value is None and link.now() < end:
            got = link.recv_decoded(0.5)
            value = got if type(got).__name__ == "Position" else None
        assert value is not None and value.lat_deg == pytest.approx(HOME[0], abs=1e-7)
        assert value.rel_alt_m == 100.0 and value.vn_m_s == 22.0
        assert link.position == value and link.age_s("GLOBAL_POSITION_INT") < 0.5
        assert link.age_s("NEVER_SENT") == float("inf")


# -- commands, modes, home ----------------------------------------------------------------


def test_set_mode_checks_the_ack_and_ignores_acks_for_others():
    with open_link() as link, Peer(link.local_port) as peer:
        peer.foreign_ack_first = True  # a DENIED addressed to system 42 comes first
        link.wait_heartbeat(3.0)
        assert link.set_mode(15).accepted
        with pytest.raises(ProtocolError, match="DENIED"):
            link.set_mode(99)
        pump(link, 0.3)
        assert link.heartbeat.custom_mode == 15


def test_read_home_from_home_position():
    with open_link() as link, Peer(link.local_port):
        link.wait_heartbeat(3.0)
        home = link.read_home(2.0)
        assert (home.lat_deg, home.lon_deg, home.alt_m) == (pytest.approx(HOME[0]), pytest.approx(HOME[1]), 584.0)


def test_read_home_falls_back_to_mission_item_0():
    from carrot_mav.core.geo import GeoPoint

    server_mod = pytest.importorskip("sitl.mission_server")
    personality = pytest.importorskip("sitl.personality")
    server = server_mod.MissionServer(personality=personality.ARDUPLANE,
                                      home=GeoPoint(lat_deg=-35.0, lon_deg=149.0, alt_m=600.0))
    with open_link() as link, Peer(link.local_port, home_position=False, mission_server=server):
        link.wait_heartbeat(3.0)
        home = link.read_home(4.0)
        assert (home.lat_deg, home.lon_deg, home.alt_m) == (pytest.approx(-35.0), pytest.approx(149.0), 600.0)


def test_setpoints_reach_the_vehicle_as_encoded():
    with open_link() as link, Peer(link.local_port) as peer:
        link.wait_heartbeat(3.0)
        link.send_yaw_rate(0.1, 100.0)
        link.send_bank(0.3, 1.0)
        link.send_altitude(120.0)
        link.change_heading(1.0, 2.0)
        link.change_speed(23.0)
        link.change_altitude(110.0)
        end = link.now() + 2.0
        want = {"SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_GLOBAL_INT",
                "COMMAND_INT"}
        def commands_seen() -> set[int]:
            return {m.command for m in list(peer.received) if m.get_type() == "COMMAND_INT"}

        while link.now() < end and not (want <= set(peer.received_types()) and len(commands_seen()) == 3):
            link.recv(0.05)
        got = {m.get_type(): m for m in list(peer.received)}
        assert got["SET_POSITION_TARGET_LOCAL_NED"].coordinate_frame == 1
        assert got["SET_POSITION_TARGET_LOCAL_NED"].type_mask == 0x5FB
        assert got["SET_ATTITUDE_TARGET"].type_mask == 0xC6
        assert commands_seen() == {43000, 43001, 43002}


# -- a hostile link -----------------------------------------------------------------------


def _corrupted_frame() -> bytes:
    mav = M.MAVLink(None, srcSystem=1, srcComponent=1)
    frame = bytearray(M.MAVLink_attitude_message(1, 0, 0, 0, 0, 0, 0).pack(mav))
    frame[12] ^= 0xFF
    return bytes(frame)


def test_garbage_and_corrupted_frames_are_counted_and_the_link_keeps_going():
    with open_link() as link, Peer(link.local_port, speedup=1.0) as peer:
        link.wait_heartbeat(3.0)
        link.request_streams(20.0, measure_s=0.2)
        for data in (os.urandom(64), b"\xfd\x09" + os.urandom(20), _corrupted_frame(), b"\xfe" * 7,
                     _corrupted_frame()[:9], b"\x00" * 300):
            peer.inject(data)
        pump(link, 0.4)
        assert link.stats.bad_data >= 3
        before = link.stats.received
        pump(link, 0.3)
        assert link.stats.received > before and link.age_s("GLOBAL_POSITION_INT") < 0.3


def test_a_cut_frame_does_not_swallow_the_next_datagram():
    """A datagram holds whole frames: a frame header promising 254 bytes that never come
    must not eat the good frame in the next datagram."""
    with open_link() as link, Peer(link.local_port) as peer:
        link.wait_heartbeat(3.0)
        mav = M.MAVLink(None, srcSystem=1, srcComponent=1)
        peer.inject(b"\xfe\xfe\x00\x01\x01")
        peer.inject(bytes(M.MAVLink_statustext_message(6, b"still here").pack(mav)))
        got = link.wait_for(lambda m: m.get_type() == "STATUSTEXT", 1.0)
        assert got is not None and link.latest["STATUSTEXT"].text == "still here"
        assert link.stats.bad_data >= 1


def test_reboot_is_detected_when_time_boot_goes_back():
    with open_link() as link, Peer(link.local_port, speedup=5.0) as peer:
        link.wait_heartbeat(3.0)
        link.request_streams(20.0, measure_s=0.3)
        pump(link, 0.4)
        assert link.reboot_count == 0
        peer.reboot()
        pump(link, 0.4)
        assert link.reboot_count == 1


def test_heartbeat_gap_is_exposed_and_its_end_counted():
    with open_link(heartbeat_timeout_s=0.4) as link, Peer(link.local_port) as peer:
        link.wait_heartbeat(3.0)
        peer.pause_heartbeats(1.0)
        pump(link, 0.8)
        assert link.vehicle_lost
        pump(link, 0.8)
        assert not link.vehicle_lost and link.link_loss_count == 1


# -- signing ------------------------------------------------------------------------------

KEY = hashlib.sha256(b"correct horse battery staple").digest()


def test_signing_key_is_sha256_of_the_stripped_passphrase(tmp_path):
    path = tmp_path / "key.txt"
    path.write_text("  correct horse battery staple\n")
    assert signing_key_from_file(path) == KEY


def test_signed_link_talks_to_a_signed_vehicle_and_signs_its_own_packets(caplog):
    caplog.set_level(logging.DEBUG)
    with open_link(signing_key=KEY) as link, Peer(link.local_port, signing_key=KEY):
        assert link.wait_heartbeat(3.0).system_id == 1
        link.set_mode(15)  # the peer only hears signed packets: its ACK proves ours were signed
        assert link.stats.bad_signature == 0
    text = " ".join(r.getMessage() for r in caplog.records)
    assert KEY.hex() not in text and "correct horse" not in text and str(KEY) not in text


@pytest.mark.parametrize("peer_key", [None, hashlib.sha256(b"wrong").digest()], ids=["unsigned", "wrong_key"])
def test_signed_link_ignores_unsigned_or_wrongly_signed_telemetry(peer_key):
    with open_link(signing_key=KEY) as link, Peer(link.local_port, signing_key=peer_key):
        with pytest.raises(LinkTimeout):
            link.wait_heartbeat(0.8)
        assert link.stats.bad_signature > 0 and link.position is None


def test_bad_connection_strings_are_config_errors():
    from carrot_mav.core.errors import ConfigError

    for url in ("foo", "udpfoo:1.2.3.4", "/tmp/replay.tlog", "udpin:127.0.0.1", "/dev/ttyUSB0,fast"):
        with pytest.raises(ConfigError):
            Link.connect(url)
