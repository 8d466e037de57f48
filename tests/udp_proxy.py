"""A bounded loopback UDP relay between the fake vehicle and the companion, for tests.

    vehicle (udpout -> vehicle_port)  <->  proxy  <->  (udpin on companion_port) companion

Faults, each direction on its own: drop probability, duplication, reordering (hold one
datagram back), extra delay, corruption (flip a byte), injected garbage, and a full
pause. Datagrams from the companion are also parsed (pymavlink) and recorded with the
wall time they passed, so tests can see exactly what reached the vehicle. Loopback only;
the thread stops by itself after ``max_s`` wall seconds.
"""

from __future__ import annotations

import os
import random
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import ardupilotmega as mavlink2


@dataclass
class Faults:
    drop: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    corrupt: float = 0.0
    garbage: float = 0.0
    delay_s: float = 0.0
    paused: bool = False
    paused_until: float = 0.0  # time.monotonic() until which nothing passes
    held_until: float = 0.0  # time.monotonic() until which datagrams are kept, then sent in one burst


@dataclass
class Direction:
    faults: Faults = field(default_factory=Faults)
    passed: int = 0
    dropped: int = 0
    corrupted: int = 0
    injected: int = 0
    duplicated: int = 0
    reordered: int = 0
    held: bytes | None = None
    burst: list = field(default_factory=list)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


class UdpProxy:
    """Start with ``with UdpProxy(...) as proxy:``; ``proxy.vehicle_port`` and
    ``proxy.companion_port`` are the two ends."""

    def __init__(self, *, seed: int = 1, max_s: float = 120.0, record_downlink: bool = False) -> None:
        self.vehicle_port = free_udp_port()
        self.companion_port = free_udp_port()
        self.down = Direction()  # vehicle -> companion
        self.up = Direction()  # companion -> vehicle
        self.uplink_log: list[tuple[float, str, object]] = []
        self.downlink_log: list[tuple[float, str, object]] = []
        self._record_downlink = record_downlink
        self._down_parser = mavlink2.MAVLink(None)
        self._down_parser.robust_parsing = True
        self._rng = random.Random(seed)
        self._cut_when: Callable[[str, object], bool] | None = None
        self.cut_at: float | None = None
        """time.monotonic() when ``cut_when`` killed the link (None: not yet)."""
        self._max_s = max_s
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._uplink_seen = threading.Condition(self._lock)
        self._vehicle_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._vehicle_sock.bind(("127.0.0.1", self.vehicle_port))
        self._companion_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._companion_sock.bind(("127.0.0.1", 0))
        self._vehicle_addr: tuple[str, int] | None = None
        self._parser = mavlink2.MAVLink(None)
        self._parser.robust_parsing = True
        self._delayed: list[tuple[float, socket.socket, bytes, tuple[str, int]]] = []
        self._thread = threading.Thread(target=self._run, name="udp-proxy", daemon=True)

    def __enter__(self) -> UdpProxy:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)
        self._vehicle_sock.close()
        self._companion_sock.close()

    def uplink_messages(self, name: str) -> list[tuple[float, object]]:
        with self._lock:
            return [(t, m) for t, n, m in self.uplink_log if n == name]

    def wait_uplink(self, predicate, timeout_s: float) -> bool:
        """Block until ``predicate(uplink_log)`` holds (re-checked on every message), or the timeout."""
        with self._uplink_seen:
            return self._uplink_seen.wait_for(lambda: predicate(self.uplink_log), timeout=timeout_s)

    def cut_when(self, predicate: Callable[[str, object], bool]) -> None:
        """Kill the link (drop everything, both ways) from the first companion message for
        which ``predicate(type_name, msg)`` holds, that message included. Decided in the
        relay's thread, so nothing slips through between the match and the cut."""
        self._cut_when = predicate

    def _run(self) -> None:
        deadline = time.monotonic() + self._max_s
        for sock in (self._vehicle_sock, self._companion_sock):
            sock.settimeout(0.0)
        import select

        while not self._stop.is_set() and time.monotonic() < deadline:
            ready, _, _ = select.select([self._vehicle_sock, self._companion_sock], [], [], 0.01)
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65535)
                except (BlockingIOError, OSError):
                    continue
                if sock is self._vehicle_sock:
                    received = time.monotonic()
                    self._vehicle_addr = addr
                    self._forward(self.down, self._companion_sock, data, ("127.0.0.1", self.companion_port))
                    if self._record_downlink:
                        self._observe_down(data, received)
                elif self._vehicle_addr is not None:
                    self._maybe_cut(self._observe(data))
                    self._forward(self.up, self._vehicle_sock, data, self._vehicle_addr)
            self._flush_delayed()
            for way in (self.down, self.up):
                if way.burst and time.monotonic() >= way.faults.held_until:
                    self._release(way)

    def _observe(self, data: bytes) -> list:
        try:
            messages = self._parser.parse_buffer(data) or []
        except mavlink2.MAVError:
            return []
        now = time.monotonic()
        with self._lock:
            for msg in messages:
                self.uplink_log.append((now, msg.get_type(), msg))
            self._uplink_seen.notify_all()
        return messages

    def _maybe_cut(self, messages: list) -> None:
        if self._cut_when is None or self.cut_at is not None:
            return
        if any(self._cut_when(msg.get_type(), msg) for msg in messages):
            self.cut_at = time.monotonic()
            self.up.faults.drop = self.down.faults.drop = 1.0

    def _observe_down(self, data: bytes, now: float) -> None:
        try:
            messages = self._down_parser.parse_buffer(data) or []
        except mavlink2.MAVError:
            return
        with self._lock:
            self.downlink_log.extend((now, msg.get_type(), msg) for msg in messages)

    def _forward(self, way: Direction, sock: socket.socket, data: bytes, addr: tuple[str, int]) -> None:
        f = way.faults
        rng = self._rng
        if time.monotonic() < f.held_until:
            way.burst.append((sock, data, addr))
            return
        self._release(way)
        if f.paused or time.monotonic() < f.paused_until or rng.random() < f.drop:
            way.dropped += 1
            return
        if rng.random() < f.garbage:
            self._send(sock, bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64))), addr, f.delay_s)
            way.injected += 1
        if rng.random() < f.corrupt and len(data) > 4:
            index = rng.randrange(len(data))
            data = data[:index] + bytes([data[index] ^ (1 + rng.randrange(255))]) + data[index + 1:]
            way.corrupted += 1
        if rng.random() < f.reorder and way.held is None:
            way.held = data
            way.reordered += 1
            return
        self._send(sock, data, addr, f.delay_s)
        if rng.random() < f.duplicate:
            self._send(sock, data, addr, f.delay_s)
            way.duplicated += 1
        if way.held is not None:
            self._send(sock, way.held, addr, f.delay_s)
            way.held = None
        way.passed += 1

    def _release(self, way: Direction) -> None:
        burst, way.burst = way.burst, []
        for sock, data, addr in burst:
            self._send(sock, data, addr, 0.0)
            way.passed += 1

    def _send(self, sock: socket.socket, data: bytes, addr: tuple[str, int], delay_s: float) -> None:
        if delay_s > 0.0:
            self._delayed.append((time.monotonic() + delay_s, sock, data, addr))
            return
        try:
            sock.sendto(data, addr)
        except OSError:
            pass

    def _flush_delayed(self) -> None:
        if not self._delayed:
            return
        now = time.monotonic()
        due = [d for d in self._delayed if d[0] <= now]
        self._delayed = [d for d in self._delayed if d[0] > now]
        for _, sock, data, addr in due:
            try:
                sock.sendto(data, addr)
            except OSError:
                pass
