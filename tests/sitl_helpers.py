"""Test-side tools for driving the fake vehicle over loopback UDP.

``running_sitl(...)`` starts a real ``python -m sitl`` subprocess (bounded by
``--duration-s`` and killed on exit) talking to a ``Gcs``: a pymavlink ground station
bound on 127.0.0.1 with a free port. The Gcs has a small, independent mission uploader
and downloader (it does not use sitl's codec) and bounded waits on the wall clock;
every measurement is made in the vehicle's simulated time (time_boot_ms).
"""

from __future__ import annotations

import contextlib
import math
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

os.environ["MAVLINK20"] = "1"
import itertools

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as M

from carrot_mav.core.mission import MissionItem
from carrot_mav.core.modes import ArduPlaneMode

ROOT = Path(__file__).resolve().parents[1]
GLOBAL_FRAMES = {0, 3, 5, 6, 10, 11}
GUIDED, LOITER, AUTO, RTL, FBWA = (int(m) for m in (ArduPlaneMode.GUIDED, ArduPlaneMode.LOITER, ArduPlaneMode.AUTO,
                                                   ArduPlaneMode.RTL, ArduPlaneMode.FBWA))


class Gcs:
    """A pymavlink ground station on ``udpin:127.0.0.1:<free port>``."""

    def __init__(self, *, source_system: int = 255, source_component: int = 190) -> None:
        self.conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=source_system,
                                               source_component=source_component)
        self.port = self.conn.port.getsockname()[1]
        with contextlib.suppress(OSError):  # room for bursts while a test looks elsewhere
            self.conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 * 1024 * 1024)
        self.target = (1, 1)
        self.sim_time_s = 0.0
        self.texts: list[str] = []

    def close(self) -> None:
        self.conn.close()

    def flush(self, limit: int = 100_000) -> None:
        """Read and drop whatever is queued (keeping the simulated time up to date)."""
        for _ in range(limit):
            msg = self.conn.recv_msg()
            if msg is None:
                return
            if hasattr(msg, "time_boot_ms") and msg.get_srcSystem() == self.target[0]:
                self.sim_time_s = max(self.sim_time_s, msg.time_boot_ms / 1000.0)

    # ---- receiving ---------------------------------------------------------------------
    def recv(self, timeout_s: float = 0.5):
        msg = self.conn.recv_match(blocking=True, timeout=timeout_s)
        if msg is None:
            return None
        if msg.get_type() == "BAD_DATA":
            return None
        if hasattr(msg, "time_boot_ms") and msg.get_srcSystem() == self.target[0]:
            self.sim_time_s = max(self.sim_time_s, msg.time_boot_ms / 1000.0)
        if msg.get_type() == "STATUSTEXT":
            self.texts.append(msg.text)
        return msg

    def wait(self, types: str | list[str], cond: Callable | None = None, timeout_s: float = 5.0):
        """The next message of ``types`` for which ``cond`` holds; AssertionError after the timeout."""
        wanted = {types} if isinstance(types, str) else set(types)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.recv(min(0.2, max(deadline - time.monotonic(), 0.01)))
            if msg is not None and msg.get_type() in wanted and (cond is None or cond(msg)):
                return msg
        raise AssertionError(f"no {sorted(wanted)} within {timeout_s} s")

    def collect(self, types: str | list[str], sim_s: float, timeout_s: float = 20.0) -> list:
        """Every message of ``types`` over the next ``sim_s`` simulated seconds."""
        wanted = {types} if isinstance(types, str) else set(types)
        start = self.sim_time_s
        got = []
        deadline = time.monotonic() + timeout_s
        while self.sim_time_s < start + sim_s:
            assert time.monotonic() < deadline, f"simulated time stuck at {self.sim_time_s}"
            msg = self.recv(0.2)
            if msg is not None and msg.get_type() in wanted:
                got.append(msg)
        return got

    def run_for(self, sim_s: float, timeout_s: float = 20.0) -> None:
        self.collect([], sim_s, timeout_s)

    # ---- commands ----------------------------------------------------------------------
    def command_long(self, command: int, *params: float, timeout_s: float = 3.0) -> int:
        p = [*params, *([0.0] * (7 - len(params)))]
        self.conn.mav.command_long_send(*self.target, command, 0, *p)
        return self.wait("COMMAND_ACK", lambda m: m.command == command, timeout_s).result

    def command_int(self, command: int, *params: float, frame: int = M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                    x: int = 0, y: int = 0, z: float = 0.0, timeout_s: float = 3.0) -> int:
        p = [*params, *([0.0] * (4 - len(params)))]
        self.conn.mav.command_int_send(*self.target, frame, command, 0, 0, *p, x, y, z)
        return self.wait("COMMAND_ACK", lambda m: m.command == command, timeout_s).result

    def set_mode(self, mode: int) -> None:
        result = self.command_long(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)
        assert result == M.MAV_RESULT_ACCEPTED, result
        self.wait("HEARTBEAT", lambda m: m.custom_mode == mode)

    def set_rate(self, msg_id: int, hz: float) -> int:
        return self.command_long(M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)

    def param_set(self, name: str, value: float):
        self.conn.mav.param_set_send(*self.target, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
        return self.wait("PARAM_VALUE", lambda m: m.param_id == name)

    # ---- missions ----------------------------------------------------------------------
    def upload(self, items: list[MissionItem], *, use_int: bool = True, timeout_s: float = 15.0,
               stop_after: int | None = None) -> int:
        """Upload; the MISSION_ACK result. ``stop_after`` = go silent after sending that many items."""
        self.conn.mav.mission_count_send(*self.target, len(items), 0)
        sent = 0
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.recv(0.5)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "MISSION_ACK":
                return msg.type
            if kind in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
                if stop_after is not None and sent >= stop_after:
                    return -1
                self.conn.mav.send(encode_item(items[msg.seq], self.target, use_int))
                sent += 1
        raise AssertionError("upload did not finish")

    def download(self, *, use_int: bool = True, timeout_s: float = 15.0) -> list[MissionItem]:
        deadline = time.monotonic() + timeout_s
        self.conn.mav.mission_request_list_send(*self.target, 0)
        count = self.wait("MISSION_COUNT", timeout_s=3.0).count
        items: list[MissionItem] = []
        while len(items) < count:
            assert time.monotonic() < deadline, "download did not finish"
            seq = len(items)
            if use_int:
                self.conn.mav.mission_request_int_send(*self.target, seq, 0)
            else:
                self.conn.mav.mission_request_send(*self.target, seq, 0)
            kind = "MISSION_ITEM_INT" if use_int else "MISSION_ITEM"
            with contextlib.suppress(AssertionError):
                msg = self.wait(kind, lambda m, s=seq: m.seq == s, timeout_s=1.0)
                items.append(decode_item(msg))
        self.conn.mav.mission_ack_send(*self.target, M.MAV_MISSION_ACCEPTED, 0)
        return items


def encode_item(item: MissionItem, target: tuple[int, int], use_int: bool):
    """A MissionItem as MISSION_ITEM_INT (degE7 in global frames) or float MISSION_ITEM."""
    if use_int:
        scale = 1e7 if item.frame in GLOBAL_FRAMES else 1.0
        x = 0 if math.isnan(item.lat_deg) else round(item.lat_deg * scale)
        y = 0 if math.isnan(item.lon_deg) else round(item.lon_deg * scale)
        return M.MAVLink_mission_item_int_message(*target, item.seq, item.frame, item.command, 0,
                                                  int(item.autocontinue), *item.params, x, y, item.alt_m, 0)
    return M.MAVLink_mission_item_message(*target, item.seq, item.frame, item.command, 0, int(item.autocontinue),
                                          *item.params, item.lat_deg, item.lon_deg, item.alt_m, 0)


def decode_item(msg) -> MissionItem:
    is_int = msg.get_type() == "MISSION_ITEM_INT"
    scale = 1e-7 if is_int and msg.frame in GLOBAL_FRAMES else 1.0
    return MissionItem(seq=msg.seq, frame=msg.frame, command=msg.command, param1=msg.param1, param2=msg.param2,
                       param3=msg.param3, param4=msg.param4, lat_deg=msg.x * scale, lon_deg=msg.y * scale,
                       alt_m=msg.z, autocontinue=bool(msg.autocontinue))


@dataclass
class SitlProcess:
    proc: subprocess.Popen
    log_path: Path

    def log(self) -> str:
        return self.log_path.read_text(encoding="utf-8", errors="replace")


@contextlib.contextmanager
def running_sitl(*args: str, personality: str = "generic", speedup: float = 20.0, duration_s: float = 600.0,
                 gcs: Gcs | None = None, wait_heartbeat: bool = True) -> Iterator[tuple[Gcs, SitlProcess]]:
    """A ``python -m sitl`` subprocess sending to a fresh Gcs (or ``gcs``); stopped on exit."""
    own = gcs is None
    gcs = gcs or Gcs()
    cmd = [sys.executable, "-m", "sitl", "--endpoint", f"udpout:127.0.0.1:{gcs.port}", "--speedup", str(speedup),
           "--duration-s", str(duration_s), "--personality", personality, *args]
    with tempfile.TemporaryDirectory(prefix="sitl-") as tmp:
        log_path = Path(tmp) / "sitl.log"
        with log_path.open("wb") as log_file:
            proc = subprocess.Popen(cmd, cwd=ROOT, stdin=subprocess.DEVNULL, stdout=log_file, stderr=log_file)
        handle = SitlProcess(proc=proc, log_path=log_path)
        try:
            if wait_heartbeat:
                gcs.wait("HEARTBEAT", lambda m: m.get_srcSystem() == gcs.target[0], timeout_s=15.0)
            yield gcs, handle
        finally:
            stop_process(proc)
            if own:
                gcs.close()


def stop_process(proc: subprocess.Popen, timeout_s: float = 5.0) -> int:
    if proc.poll() is None:
        proc.terminate()
        try:
            return proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            return proc.wait(timeout_s)
    return proc.returncode


def wrap_deg(angle_deg: float) -> float:
    return (angle_deg + 180.0) % 360.0 - 180.0


def turn_rate_deg_s(samples: list) -> float:
    """Mean heading rate [deg/s] of ATTITUDE samples over their simulated time span."""
    total = sum(wrap_deg(math.degrees(b.yaw - a.yaw)) for a, b in itertools.pairwise(samples))
    span = (samples[-1].time_boot_ms - samples[0].time_boot_ms) / 1000.0
    return total / span


@contextlib.contextmanager
def threaded_sitl(*urls: str, personality: str = "generic", speedup: float = 20.0,
                  params: dict[str, float] | None = None):
    """The fake vehicle's server object running in a thread of this process (so a test can
    read ``server.autopilot.received`` / ``last_received_s`` / ``server.stats``); stopped on exit."""
    import threading

    from carrot_mav.core.geo import GeoPoint
    from sitl.autopilot import Autopilot
    from sitl.params import ParamStore, Tuning
    from sitl.personality import personality as lookup
    from sitl.server import SitlServer
    from sitl.vehicle import Vehicle

    pers = lookup(personality)
    store = ParamStore({"SIM_TURN_EFF": pers.turn_efficiency, **(params or {})})
    home = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
    vehicle = Vehicle(home=home, personality=pers, tuning=Tuning.from_params(store))
    server = SitlServer(Autopilot(vehicle=vehicle, params=store, personality=pers, sysid=1), list(urls),
                        speedup=speedup)
    thread = threading.Thread(target=server.run, name="sitl", daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.stop()
        thread.join(5.0)
        server.close()
