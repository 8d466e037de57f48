"""The companion's MAVLink link: the only module of carrot_mav that uses pymavlink's mavutil.

Threading and timing: there is no background thread. The caller owns the loop and
calls ``recv(timeout_s)`` (or ``service()``) often; every method that waits does so
for at most its ``timeout_s`` and sends the companion's HEARTBEAT (1 Hz by default)
whenever one is due, so a loop that calls ``recv`` with waits under a second keeps
the heartbeat going. The clock is monotonic wall time (``now()``); vehicle time comes
from the messages' ``time_boot_ms``.

Every packet read goes through ``link_state.LinkState``: garbage, bad CRC, bad or
missing signatures (with signing on) and packets of other systems/components are
counted and dropped, never raised; decoded values become ``latest``; vehicle reboots
(``reboot_count``) and heartbeat gaps (``vehicle_lost``, ``link_loss_count``) are
exposed. The companion re-requests streams and re-syncs the mission on either.
On UDP, each datagram is parsed on its own: a frame cut short in one datagram cannot
swallow the good frames of the next.

Messages consumed while a method waits for an answer (a COMMAND_ACK, a mission
message) still update the latest values but are not queued for ``recv``.
Stream requests, commands, modes, home and setpoints are in ``link_ops.LinkOps``,
mixed in here.
"""

from __future__ import annotations

import hashlib
import logging
import os
import struct
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.errors import ConfigError, LinkTimeout
from carrot_mav.core.geo import GeoPoint
from carrot_mav.mavlink import decoders, encode, telemetry
from carrot_mav.mavlink.link_ops import LinkOps
from carrot_mav.mavlink.link_state import LinkState, LinkStats

log = logging.getLogger(__name__)

NETWORK_PREFIXES = ("udpin:", "udpout:", "udp:", "udpbcast:", "tcp:", "tcpin:")
_READ_BURST = 200
"""Packets read before the clock and the heartbeat are checked again (flood bound)."""
_PARSE_ERRORS = (mavlink2.MAVError, struct.error, ValueError, IndexError, TypeError, KeyError)


def signing_key_from_file(path: str | Path) -> bytes:
    """MAVLink 2 signing key: SHA-256 of the file's passphrase (stripped), as MAVProxy's
    ``signing setup PASSPHRASE`` derives it. The key is never logged."""
    try:
        passphrase = Path(path).read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"signing key file {path}: cannot read it ({exc.__class__.__name__})") from None
    if not passphrase:
        raise ConfigError(f"signing key file {path}: empty passphrase")
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def _open(url: str, source_system: int, source_component: int) -> Any:
    if url.startswith(NETWORK_PREFIXES):
        device, baud = url, 115200
    else:
        device = url.removeprefix("serial:")
        baud = 57600
        for sep in (",", "@"):
            if sep in device:
                device, _, baud_text = device.rpartition(sep)
                try:
                    baud = int(baud_text)
                except ValueError:
                    raise ConfigError(f"--connect {url}: bad baud rate {baud_text!r}") from None
        if not (device.startswith("/dev/") or device.upper().startswith("COM")):
            raise ConfigError(
                f"--connect {url}: not a connection string (udpin:HOST:PORT, udpout:HOST:PORT, "
                "tcp:HOST:PORT or a serial device such as /dev/ttyUSB0,57600)"
            )
    try:
        conn = mavutil.mavlink_connection(
            device, baud=baud, source_system=source_system, source_component=source_component,
            dialect="ardupilotmega", robust_parsing=True, autoreconnect=True,
        )
    except ValueError as exc:
        raise ConfigError(f"--connect {url}: {exc}") from None
    except OSError as exc:
        raise LinkTimeout(f"cannot open {url}: {exc}") from None
    conn.first_byte = False  # MAVLink 2 always: no protocol guessing from the first byte
    conn.mav.robust_parsing = True
    return conn


class Link(LinkOps):
    """A MAVLink 2 connection to one autopilot. Build it with ``Link.connect``."""

    def __init__(
        self,
        conn: Any,
        *,
        url: str,
        target_system: int | None,
        target_component: int,
        heartbeat_period_s: float,
        heartbeat_timeout_s: float,
        clock: Callable[[], float],
        tlog: BinaryIO | None,
        signed: bool,
    ) -> None:
        self._conn = conn
        self.url = url
        self.signed = signed
        self.state = LinkState(
            source_system=conn.mav.srcSystem, source_component=conn.mav.srcComponent,
            target_system=target_system, target_component=target_component,
            heartbeat_timeout_s=heartbeat_timeout_s,
        )
        self._clock = clock
        self._t0 = clock()
        self._heartbeat_period_s = heartbeat_period_s
        self._next_heartbeat_s = self._t0
        self._tlog = tlog
        self._io_error_logged = False
        self._datagrams = isinstance(conn, mavutil.mavudp)
        self._parsed: deque[Any] = deque()

    @classmethod
    def connect(
        cls,
        url: str,
        *,
        source_system: int = 255,
        source_component: int = 191,
        target_system: int | None = None,
        target_component: int = 1,
        signing_key: bytes | None = None,
        heartbeat_period_s: float = 1.0,
        heartbeat_timeout_s: float = 3.0,
        tlog_path: str | Path | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> Link:
        """Open ``url`` (pymavlink connection string: udpin:, udpout:, tcp:, a serial device).

        ``target_system`` None locks onto the first autopilot heartbeat. With
        ``signing_key`` (32 bytes) outgoing packets are signed and incoming packets
        that are unsigned or wrongly signed are dropped.
        """
        if not (1 <= source_system <= 255 and 0 <= source_component <= 255):
            raise ConfigError(f"source system/component out of range: {source_system}/{source_component}")
        conn = _open(url, source_system, source_component)
        if signing_key is not None:
            if len(signing_key) != 32:
                raise ConfigError("signing key must be 32 bytes")
            conn.setup_signing(signing_key, sign_outgoing=True, allow_unsigned_callback=None)
        tlog = open(tlog_path, "wb") if tlog_path is not None else None  # noqa: SIM115
        link = cls(
            conn, url=url, target_system=target_system, target_component=target_component,
            heartbeat_period_s=heartbeat_period_s, heartbeat_timeout_s=heartbeat_timeout_s,
            clock=clock, tlog=tlog, signed=signing_key is not None,
        )
        log.info("link %s open as %d/%d%s", url, source_system, source_component,
                 " (signed)" if signing_key is not None else "")
        return link

    def __repr__(self) -> str:
        return f"Link({self.url!r}, target={self.target_system}/{self.target_component})"

    def __enter__(self) -> Link:  # noqa: PYI034
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        try:
            self._conn.close()
        except OSError:
            pass
        if self._tlog is not None:
            self._tlog.close()
            self._tlog = None

    # -- time, counters ---------------------------------------------------------------

    @property
    def local_port(self) -> int | None:
        """The local UDP/TCP port (useful with ``udpin:127.0.0.1:0``), None for serial."""
        sock = getattr(self._conn, "port", None)
        try:
            return int(sock.getsockname()[1])
        except (AttributeError, OSError, IndexError, TypeError):
            return None

    def now(self) -> float:
        return self._clock()

    def time_boot_ms(self) -> int:
        """The companion's own milliseconds since the link opened (for setpoint stamps)."""
        return int((self._clock() - self._t0) * 1000.0) & 0xFFFFFFFF

    @property
    def stats(self) -> LinkStats:
        return self.state.stats

    @property
    def target_system(self) -> int | None:
        return self.state.target_system

    @property
    def target_component(self) -> int:
        return self.state.target_component

    @property
    def vehicle(self) -> telemetry.VehicleInfo | None:
        return self.state.vehicle

    @property
    def vehicle_lost(self) -> bool:
        return self.state.vehicle_lost

    @property
    def latest(self) -> dict[str, Any]:
        """Message name -> latest typed value (see carrot_mav.mavlink.telemetry.DECODERS)."""
        return self.state.latest

    @property
    def reboot_count(self) -> int:
        return self.state.counts["reboots"]

    @property
    def link_loss_count(self) -> int:
        return self.state.counts["link_losses"]

    @property
    def target(self) -> encode.Target:
        if self.target_system is None:
            raise LinkTimeout("no autopilot heard yet (call wait_heartbeat first)")
        return encode.Target(system=self.target_system, component=self.target_component)

    @property
    def position(self) -> decoders.Position | None:
        return self.latest.get("GLOBAL_POSITION_INT")

    @property
    def attitude(self) -> decoders.Attitude | None:
        return self.latest.get("ATTITUDE")

    @property
    def heartbeat(self) -> telemetry.Heartbeat | None:
        return self.latest.get("HEARTBEAT")

    @property
    def home(self) -> GeoPoint | None:
        return self.latest.get("HOME_POSITION")

    def age_s(self, name: str) -> float:
        """Wall seconds since the latest ``name`` message arrived (inf if never)."""
        return self.state.age_s(name, self._clock())

    # -- sending ------------------------------------------------------------------------

    def send(self, msg: Any) -> None:
        """Send one message (signed when signing is on)."""
        try:
            self._conn.mav.send(msg)
        except OSError as exc:
            self.state.count("io_errors")
            log.debug("send failed: %s", exc)
            return
        self.state.count("sent")
        self._log_tlog(msg)

    def service(self) -> None:
        """Send the heartbeat if one is due; notice a silent vehicle."""
        now = self._clock()
        if now >= self._next_heartbeat_s:
            self.send(encode.heartbeat())
            self._next_heartbeat_s = max(self._next_heartbeat_s + self._heartbeat_period_s, now)
        self.state.check_silence(now)

    # -- receiving ----------------------------------------------------------------------

    def recv(self, timeout_s: float) -> Any | None:
        """The next accepted message from the autopilot, waiting at most ``timeout_s``."""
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
                self.state.count("io_errors")
                time.sleep(min(max(wait, 0.0), 0.05))

    def recv_decoded(self, timeout_s: float) -> telemetry.Telemetry | None:
        """The next typed value (messages without a decoder are skipped), or None."""
        deadline = self._clock() + max(0.0, timeout_s)
        while True:
            decoded_before = self.state.decoded
            msg = self.recv(deadline - self._clock())
            if msg is None:
                return None
            if self.state.decoded != decoded_before:
                value: telemetry.Telemetry = self.latest[msg.get_type()]
                return value

    def wait_for(self, match: Callable[[Any], bool], timeout_s: float) -> Any | None:
        """The first new accepted message for which ``match`` is true, or None after ``timeout_s``."""
        deadline = self._clock() + max(0.0, timeout_s)
        while True:
            msg = self.recv(deadline - self._clock())
            if msg is None or match(msg):
                return msg

    def wait_heartbeat(self, timeout_s: float) -> telemetry.VehicleInfo:
        """Wait for the autopilot's heartbeat; raise LinkTimeout after ``timeout_s``.

        Ground stations, other onboard controllers and components other than the
        autopilot's are ignored.
        """
        if self.vehicle is not None and self.age_s("HEARTBEAT") < self.state.heartbeat_timeout_s:
            return self.vehicle
        found = self.wait_for(lambda m: m.get_type() == "HEARTBEAT", timeout_s)
        if found is None or self.vehicle is None:
            refused = self.state.counts["bad_signature"]
            why = f" ({refused} packets dropped: unsigned or wrongly signed)" if self.signed and refused else ""
            raise LinkTimeout(f"no autopilot heartbeat on {self.url} within {timeout_s:g} s{why}")
        return self.vehicle

    def _read_available(self) -> Any | None:
        for _ in range(_READ_BURST):
            try:
                raw = self._next_raw()
            except _PARSE_ERRORS as exc:
                self.state.count("bad_data")
                log.debug("unparseable packet: %s", exc)
                continue
            except OSError as exc:
                self.state.count("io_errors")
                if not self._io_error_logged:
                    log.warning("link I/O error: %s", exc)
                    self._io_error_logged = True
                return None
            if raw is None:
                return None
            if self.state.accept(raw, self._clock()):
                self._log_tlog(raw)
                return raw
        return None

    def _next_raw(self) -> Any | None:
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
                self.state.count("bad_data")
                mav.buf, mav.buf_index = bytearray(), 0
                mav.expected_length = mavlink2.HEADER_LEN_V1 + 2
        return self._parsed.popleft() if self._parsed else None

    def _log_tlog(self, msg: Any) -> None:
        if self._tlog is None:
            return
        usec = int(time.time() * 1.0e6) & ~3
        self._tlog.write(struct.pack(">Q", usec) + bytes(msg.get_msgbuf()))
