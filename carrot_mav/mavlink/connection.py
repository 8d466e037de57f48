"""Packets in and out of one open pymavlink connection: the link's transport.

``Connection`` owns the connection object that ``carrot_mav.mavlink.link`` opened (this
module never imports mavutil): it sends (counting, and logging to the tlog), sends the
companion's HEARTBEAT when one is due, waits on the socket with ``select`` and hands
every parsed packet to the ``LinkState`` it feeds, returning the accepted ones. The
clock is an argument (monotonic wall time by default), so ``now()`` is the link's time.

On UDP each datagram is parsed on its own (``FrameReader``): a frame cut short in one
datagram is counted as ``bad_data`` and thrown away, so it cannot swallow the good
frames of the next. On a stream (serial, TCP) pymavlink's own parser is used as is.
The tlog is MAVProxy's format: a big-endian microsecond stamp, then the packet's bytes.
"""

from __future__ import annotations

import logging
import struct
import time
from collections import deque
from collections.abc import Callable
from typing import Any, BinaryIO

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.mavlink import encode
from carrot_mav.mavlink.link_state import LinkState

log = logging.getLogger("carrot_mav.mavlink.link")

PARSE_ERRORS = (mavlink2.MAVError, struct.error, ValueError, IndexError, TypeError, KeyError)
"""What pymavlink's parser raises on garbage: counted as ``bad_data``, and reading goes on."""

READ_BURST = 200
"""Packets read before the clock and the heartbeat are checked again (flood bound)."""

class FrameReader:
    """The next parsed packet of a connection, or None when nothing more is waiting.

    ``count`` is called with ``"bad_data"`` for each partial frame a datagram leaves.
    Parse errors (``PARSE_ERRORS``) and ``OSError`` propagate to the caller.
    """

    def __init__(self, conn: Any, *, datagrams: bool, count: Callable[[str], None]) -> None:
        self._conn = conn
        self._datagrams = datagrams
        self._count = count
        self._parsed: deque[Any] = deque()

    def next_packet(self) -> Any | None:
        """The next packet already received, parsing one more datagram if needed."""
        if self._parsed:
            return self._parsed.popleft()
        if not self._datagrams:
            return self._conn.recv_msg()
        data = self._conn.recv()
        if not data:
            return None
        mav = self._conn.mav
        try:
            self._parsed.extend(mav.parse_buffer(data) or ())
        finally:
            if mav.buf_len() > 0:
                # A datagram holds whole frames: a partial one left over is garbage, and
                # must not swallow the next datagram's good frames.
                self._count("bad_data")
                mav.buf, mav.buf_index = bytearray(), 0
                mav.expected_length = mavlink2.HEADER_LEN_V1 + 2
        return self._parsed.popleft() if self._parsed else None


class Connection:
    """Sending, the heartbeat and bounded receiving over one pymavlink connection object."""

    def __init__(
        self,
        conn: Any,
        *,
        state: LinkState,
        datagrams: bool,
        heartbeat_period_s: float,
        clock: Callable[[], float],
        tlog: BinaryIO | None,
    ) -> None:
        self._conn = conn
        self._state = state
        self._clock = clock
        self._t0 = clock()
        self._heartbeat_period_s = heartbeat_period_s
        self._next_heartbeat_s = self._t0
        self._tlog = tlog
        self._io_error_logged = False
        self._reader = FrameReader(conn, datagrams=datagrams, count=state.count)

    def close(self) -> None:
        """Close the connection and the tlog (if any)."""
        try:
            self._conn.close()
        except OSError:
            pass
        if self._tlog is not None:
            self._tlog.close()
            self._tlog = None

    @property
    def local_port(self) -> int | None:
        """The local UDP/TCP port, None for serial."""
        try:
            return int(self._conn.port.getsockname()[1])
        except (AttributeError, OSError, IndexError, TypeError):
            return None

    def now(self) -> float:
        """The clock [s]."""
        return self._clock()

    def time_boot_ms(self) -> int:
        """Milliseconds since the connection was made, wrapped to 32 bits."""
        return int((self._clock() - self._t0) * 1000.0) & 0xFFFFFFFF

    def send(self, msg: Any) -> None:
        """Send one message (signed when the connection signs); an OSError is counted, not raised."""
        try:
            self._conn.mav.send(msg)
        except OSError as exc:
            self._state.count("io_errors")
            log.debug("send failed: %s", exc)
            return
        self._state.count("sent")
        self._write_tlog(msg)

    def service(self) -> None:
        """Send the heartbeat if one is due; let the state notice a silent vehicle."""
        now = self._clock()
        if now >= self._next_heartbeat_s:
            self.send(encode.heartbeat())
            self._next_heartbeat_s = max(self._next_heartbeat_s + self._heartbeat_period_s, now)
        self._state.check_silence(now)

    def recv(self, timeout_s: float) -> Any | None:
        """The next packet the state accepts, waiting at most ``timeout_s``."""
        deadline = self._clock() + max(0.0, timeout_s)
        while True:
            self.service()
            msg = self._read_available()
            if msg is not None:
                return msg
            now = self._clock()
            if now >= deadline:
                return None
            wait = min(deadline, self._next_heartbeat_s) - now
            try:
                self._conn.select(max(0.0, min(wait, 0.5)))
            except (OSError, ValueError):
                self._state.count("io_errors")
                time.sleep(min(max(wait, 0.0), 0.05))

    def _read_available(self) -> Any | None:
        for _ in range(READ_BURST):
            try:
                raw = self._reader.next_packet()
            except PARSE_ERRORS as exc:
                self._state.count("bad_data")
                log.debug("unparseable packet: %s", exc)
                continue
            except OSError as exc:
                self._state.count("io_errors")
                if not self._io_error_logged:
                    log.warning("link I/O error: %s", exc)
                    self._io_error_logged = True
                return None
            if raw is None:
                return None
            if self._state.accept(raw, self._clock()):
                self._write_tlog(raw)
                return raw
        return None

    def _write_tlog(self, msg: Any) -> None:
        if self._tlog is None:
            return
        usec = int(time.time() * 1.0e6) & ~3
        self._tlog.write(struct.pack(">Q", usec) + bytes(msg.get_msgbuf()))
