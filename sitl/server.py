"""The fake vehicle's I/O: MAVLink endpoints (pymavlink mavutil), the simulated clock
and the loop that joins them to the Autopilot.

Several endpoints at once, like an autopilot's serial ports (``udpout:``, ``udpin:``,
``tcpin:``, ``tcp:``, serial devices). Simulated time advances with wall time x speedup in
fixed 50 Hz steps; if the machine cannot keep up, simulated time slips rather than
running in bursts. Sockets are polled with ``select`` and bounded timeouts.

Robustness: every received datagram is parsed on its own; garbage, bad CRCs, bad
lengths and truncated frames are counted (``stats.malformed``) and dropped; with a
signing key, unsigned or wrongly signed messages are refused and counted
(``stats.signing_rejected``), except RADIO_STATUS (as ArduPilot). A message that upsets a
handler is logged and counted, never fatal; so is an outgoing message that cannot be packed
(``stats.unsent``): it is dropped and everything else is still sent.
"""

from __future__ import annotations

import logging
import os
import select
import struct
import time
from dataclasses import dataclass, field
from typing import Any

os.environ["MAVLINK20"] = "1"
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from sitl.autopilot import Autopilot, Outgoing
from sitl.telemetry import LinkStats
from sitl.vehicle import PHYSICS_DT_S

log = logging.getLogger(__name__)
MAX_SLIP_S = PHYSICS_DT_S
"""Simulated seconds the loop may fall behind before it lets time slip. One step: a late
wake-up (a busy machine) is never made up by a burst of steps that the links cannot answer
in between, which at a speed-up would hand the companion a latency of the wake-up delay
times the speed-up (0.25 s here let 6 ms late at x40 fly 12 steps on one old setpoint)."""
MAX_MESSAGES_PER_POLL = 500
_SIGNATURE_REFUSED = "Invalid signature"


@dataclass(slots=True)
class Endpoint:
    """One MAVLink endpoint: its connection string, pymavlink connection, link number and counters."""

    url: str
    conn: Any  # pymavlink's connection (untyped)
    link: int
    stats: LinkStats = field(default_factory=LinkStats)

    @property
    def datagram(self) -> bool:
        """The endpoint is UDP (each datagram is parsed on its own)."""
        return isinstance(self.conn, mavutil.mavudp)

    def fileno(self) -> int:
        """The file descriptor ``select`` waits on."""
        return self.conn.fd


class SitlServer:
    """Joins an Autopilot to its endpoints and runs the simulated clock (see the module doc)."""

    def __init__(self, autopilot: Autopilot, urls: list[str], *, speedup: float = 1.0,
                 signing_key: bytes | None = None, duration_s: float | None = None) -> None:
        if speedup <= 0.0:
            raise ValueError(f"speedup must be > 0, got {speedup}")
        self.autopilot = autopilot
        self.speedup = speedup
        self.duration_s = duration_s
        self.stats = autopilot.stats
        self.handler_errors = 0
        self._stop = False
        self.endpoints: list[Endpoint] = []
        for link, url in enumerate(urls):
            conn = mavutil.mavlink_connection(url, source_system=autopilot.sysid,
                                              source_component=autopilot.compid, autoreconnect=True)
            conn.first_byte = False  # never let the first byte switch the protocol version
            conn.mav.robust_parsing = True
            if signing_key is not None:
                conn.setup_signing(signing_key, sign_outgoing=True, allow_unsigned_callback=_allow_unsigned,
                                   link_id=link + 1)
            self.endpoints.append(Endpoint(url=url, conn=conn, link=link))
            autopilot.add_link(link)
            log.info("endpoint %d: %s", link, url)

    def stop(self) -> None:
        """Ask the loop to end (safe from a signal handler)."""
        self._stop = True

    def close(self) -> None:
        """Close every endpoint."""
        for endpoint in self.endpoints:
            try:
                endpoint.conn.close()
            except OSError:
                pass

    # ---- the loop ------------------------------------------------------------------
    def run(self) -> None:
        """Step the vehicle in simulated time and answer input until stopped or the duration is reached."""
        vehicle = self.autopilot.vehicle
        wall0, sim0 = time.monotonic(), vehicle.time_s
        while not self._stop:
            target = sim0 + (time.monotonic() - wall0) * self.speedup
            while vehicle.time_s + PHYSICS_DT_S <= target + 1e-9 and not self._stop:
                self._send(self.autopilot.step())
                if self.duration_s is not None and vehicle.time_s >= self.duration_s - 1e-9:
                    log.info("simulated duration %.1f s reached", self.duration_s)
                    return
                if target - vehicle.time_s > MAX_SLIP_S:
                    break
                self.poll_input(0.0)
            if target - vehicle.time_s > MAX_SLIP_S:  # behind: let simulated time slip
                wall0, sim0 = time.monotonic(), vehicle.time_s
            wait = (vehicle.time_s + PHYSICS_DT_S - target) / self.speedup
            self.poll_input(min(max(wait, 0.0), 0.05))

    def poll_input(self, timeout_s: float) -> None:
        """Wait up to ``timeout_s`` for input, then handle whatever has arrived."""
        by_fd = {e.fileno(): e for e in self.endpoints}
        try:
            ready, _, _ = select.select(list(by_fd), [], [], timeout_s)
        except (OSError, ValueError):
            ready = list(by_fd)
        for fd in ready:
            self._drain(by_fd[fd])

    def _drain(self, endpoint: Endpoint) -> None:
        for _ in range(MAX_MESSAGES_PER_POLL):
            messages = self._receive(endpoint)
            if messages is None:
                return
            for msg in messages:
                self._dispatch(endpoint, msg)

    def _receive(self, endpoint: Endpoint) -> list | None:
        """The messages of one datagram (UDP) or one read (streams); None when nothing came."""
        conn = endpoint.conn
        try:
            if not endpoint.datagram:
                msg = conn.recv_msg()
                return None if msg is None else [msg]
            data = conn.recv()
        except (OSError, mavutil.mavlink.MAVError) as exc:
            log.debug("receive error on %s: %s", endpoint.url, exc)
            return None
        if not data:
            return None
        messages = conn.mav.parse_buffer(bytearray(data)) or []
        if conn.mav.buf_len() > 0:  # a frame cut short at the end of the datagram
            messages.append(mavlink2.MAVLink_bad_data(bytearray(b""), "truncated frame"))
            _reset_parser(conn.mav)
        if any(m.get_type() == "BAD_DATA" and m.reason != _SIGNATURE_REFUSED for m in messages):
            self._count(endpoint, "malformed")
        return [m for m in messages if m.get_type() != "BAD_DATA" or m.reason == _SIGNATURE_REFUSED]

    def _count(self, endpoint: Endpoint, name: str) -> None:
        setattr(endpoint.stats, name, getattr(endpoint.stats, name) + 1)
        setattr(self.stats, name, getattr(self.stats, name) + 1)

    def _dispatch(self, endpoint: Endpoint, msg) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            if msg.reason == _SIGNATURE_REFUSED:
                self._count(endpoint, "signing_rejected")
            elif not endpoint.datagram:
                self._count(endpoint, "malformed")
            return
        if msg.get_msgId() < 0 or kind.startswith("UNKNOWN"):
            self._count(endpoint, "unknown")
            return
        self._count(endpoint, "received")
        if endpoint.datagram:
            endpoint.conn.post_message(msg)
        try:
            replies = self.autopilot.handle(msg, endpoint.link)
        except (ValueError, TypeError, ArithmeticError, KeyError, IndexError, AttributeError) as exc:
            self.handler_errors += 1
            log.warning("message %s from %d/%d not handled: %s", kind, msg.get_srcSystem(),
                        msg.get_srcComponent(), exc)
            return
        self._send(replies)

    def _send(self, outgoing: list[Outgoing]) -> None:
        for out in outgoing:
            targets = self.endpoints if out.link is None else [self.endpoints[out.link]]
            for endpoint in targets:
                try:
                    endpoint.conn.mav.send(out.msg)
                except (OSError, mavutil.mavlink.MAVError) as exc:
                    log.debug("send error on %s: %s", endpoint.url, exc)
                except (struct.error, OverflowError, ValueError) as exc:  # does not fit its field: never fatal
                    self.handler_errors += 1
                    self.stats.unsent += 1
                    log.warning("cannot pack %s: %s", out.msg.get_type(), exc)
                    break


def _allow_unsigned(mav, msg_id: int) -> bool:
    return msg_id == mavlink2.MAVLINK_MSG_ID_RADIO_STATUS


def _reset_parser(mav) -> None:
    mav.buf = bytearray()
    mav.buf_index = 0
    mav.expected_length = mavlink2.HEADER_LEN_V1 + 2
