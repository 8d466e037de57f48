"""A loopback relay that rewrites the vehicle's telemetry on its way to the companion, and
injects messages as if the vehicle's side of a router had forwarded them: the attacker of
tests/test_hostile_telemetry.py. Built on tests/udp_proxy.py (same ports, same bounds)."""

from __future__ import annotations

import os
import socket
from collections.abc import Callable

os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from tests.udp_proxy import UdpProxy

Rewrite = Callable[[object], object | None]
"""A downlink message -> the same message (passed as it came), another (re-packed from the
same sender), or None (dropped)."""


class RewritingProxy(UdpProxy):
    """``UdpProxy`` whose downlink passes through ``rewrite``; ``inject_down`` sends more."""

    def __init__(self, rewrite: Rewrite, **kwargs) -> None:
        super().__init__(**kwargs)
        self.rewrite = rewrite
        self.rewritten = 0
        self._rw_parser = mavlink2.MAVLink(None)
        self._rw_parser.robust_parsing = True

    def _forward(self, way, sock: socket.socket, data: bytes, addr: tuple[str, int]) -> None:
        if way is self.down:
            data = self._rewrite(data)
            if not data:
                return
        super()._forward(way, sock, data, addr)

    def _rewrite(self, data: bytes) -> bytes:
        try:
            messages = self._rw_parser.parse_buffer(data) or []
        except mavlink2.MAVError:
            return data
        out = b""
        for msg in messages:
            if msg.get_type() == "BAD_DATA":
                continue
            new = self.rewrite(msg)
            if new is msg:
                out += bytes(msg.get_msgbuf())
            elif new is not None:
                self.rewritten += 1
                out += self._pack(new, msg.get_srcSystem(), msg.get_srcComponent())
        return out

    @staticmethod
    def _pack(msg, system: int, component: int) -> bytes:
        return bytes(msg.pack(mavlink2.MAVLink(None, srcSystem=system, srcComponent=component)))

    def inject_down(self, msg, *, source: tuple[int, int] = (1, 1)) -> None:
        """Send ``msg`` to the companion from ``source`` (system, component), through the relay's socket."""
        try:
            self._companion_sock.sendto(self._pack(msg, *source), ("127.0.0.1", self.companion_port))
        except OSError:
            pass
