"""The companion's MAVLink link: the only module of carrot_mav that uses pymavlink's mavutil.

The Link opens the connection, owns the pure state (``link_state.LinkState``) and moves
packets through a ``connection.Connection`` (sending, the heartbeat, reading each
datagram). The operations above it are plain functions of a port
(``carrot_mav.mavlink.port``) in ``commands`` (ACKed commands, modes), ``streams`` and
``home``; the Link's methods of the same names (``link_operations.LinkOperations``, a
mixin) call them with itself. Setpoints are built by ``encode`` and sent there.

Threading and timing: there is no background thread. The caller owns the loop and
calls ``recv(timeout_s)`` (or ``service()``) often; every method that waits does so
for at most its ``timeout_s`` and sends the companion's HEARTBEAT (1 Hz by default)
whenever one is due, so a loop that calls ``recv`` with waits under a second keeps
the heartbeat going. The clock is monotonic wall time (``now()``); vehicle time comes
from the messages' ``time_boot_ms``.

Every packet read goes through the LinkState: garbage, bad CRC, bad or missing
signatures (with signing on) and packets of other systems/components are counted and
dropped, never raised; decoded values become ``latest``; vehicle reboots
(``reboot_count``) and heartbeat gaps (``vehicle_lost``, ``link_loss_count``) are
exposed. The companion re-requests streams and re-syncs the mission on either.
Messages consumed while a method waits for an answer (a COMMAND_ACK, a mission
message) still update the latest values but are not queued for ``recv``.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil

from carrot_mav.core.errors import ConfigError, LinkTimeout
from carrot_mav.core.geo import GeoPoint
from carrot_mav.mavlink import port, telemetry
from carrot_mav.mavlink.connection import Connection
from carrot_mav.mavlink.decoders import Attitude, CommandAck, Position
from carrot_mav.mavlink.endpoints import parse_connect_url
from carrot_mav.mavlink.link_operations import LinkOperations
from carrot_mav.mavlink.link_state import LinkState, LinkStats
from carrot_mav.mavlink.texts import TimedText

log = logging.getLogger(__name__)


def _open(url: str, source_system: int, source_component: int) -> Any:
    device, baud = parse_connect_url(url)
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


class Link(LinkOperations):
    """A MAVLink 2 connection to one autopilot. Build it with ``Link.connect``; its
    operations (modes, streams, home, setpoints) come from ``LinkOperations``."""

    def __init__(
        self, conn: Any, *, url: str, target_system: int | None, target_component: int | None,
        heartbeat_period_s: float, heartbeat_timeout_s: float, clock: Callable[[], float],
        tlog: BinaryIO | None, signed: bool,
    ) -> None:
        self.url = url
        self.signed = signed
        self.state = LinkState(
            source_system=conn.mav.srcSystem, source_component=conn.mav.srcComponent,
            target_system=target_system, target_component=target_component,
            heartbeat_timeout_s=heartbeat_timeout_s,
        )
        self._io = Connection(
            conn, state=self.state, datagrams=isinstance(conn, mavutil.mavudp),
            heartbeat_period_s=heartbeat_period_s, clock=clock, tlog=tlog,
        )

    @classmethod
    def connect(
        cls, url: str, *, source_system: int = 255, source_component: int = 191,
        target_system: int | None = None, target_component: int | None = None, signing_key: bytes | None = None,
        heartbeat_period_s: float = 1.0, heartbeat_timeout_s: float = 3.0,
        tlog_path: str | Path | None = None, clock: Callable[[], float] = time.monotonic,
    ) -> Link:
        """Open ``url`` (pymavlink connection string: udpin:, udpout:, tcp:, a serial device).

        ``target_system`` / ``target_component`` None: the first autopilot heartbeat heard
        (any system, any component) fixes it; other autopilots heard are warned about. With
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
        """Close the connection and the tlog (if any)."""
        self._io.close()

    # -- time, counters, latest values --------------------------------------------------

    @property
    def local_port(self) -> int | None:
        """The local UDP/TCP port (useful with ``udpin:127.0.0.1:0``), None for serial."""
        return self._io.local_port

    def now(self) -> float:
        """The link's clock: monotonic wall time [s]."""
        return self._io.now()

    def time_boot_ms(self) -> int:
        """The companion's own milliseconds since the link opened (for setpoint stamps)."""
        return self._io.time_boot_ms()

    @property
    def stats(self) -> LinkStats:
        """The link's counters (packets received, sent, dropped and why)."""
        return self.state.stats

    @property
    def target_system(self) -> int | None:
        """The autopilot's system id (None until its heartbeat is heard)."""
        return self.state.target_system

    @property
    def target_component(self) -> int | None:
        """The autopilot's component id (None until its heartbeat is heard, unless given)."""
        return self.state.target_component

    @property
    def vehicle(self) -> telemetry.VehicleInfo | None:
        """Who the autopilot is, from its first heartbeat."""
        return self.state.vehicle

    @property
    def vehicle_lost(self) -> bool:
        """True while the autopilot's heartbeats have stopped for the heartbeat timeout."""
        return self.state.vehicle_lost

    @property
    def latest(self) -> dict[str, Any]:
        """Message name -> latest typed value (see carrot_mav.mavlink.telemetry.DECODERS)."""
        return self.state.latest

    @property
    def reboot_count(self) -> int:
        """Vehicle reboots seen (``time_boot_ms`` started again)."""
        return self.state.counts["reboots"]

    @property
    def link_loss_count(self) -> int:
        """Heartbeat gaps seen that ended with the heartbeat back."""
        return self.state.counts["link_losses"]

    @property
    def position(self) -> Position | None:
        """The latest GLOBAL_POSITION_INT."""
        return self.latest.get("GLOBAL_POSITION_INT")

    @property
    def attitude(self) -> Attitude | None:
        """The latest ATTITUDE."""
        return self.latest.get("ATTITUDE")

    @property
    def heartbeat(self) -> telemetry.Heartbeat | None:
        """The autopilot's latest HEARTBEAT (None again after a reboot until it sends one)."""
        return self.latest.get("HEARTBEAT")

    @property
    def home(self) -> GeoPoint | None:
        """The latest HOME_POSITION (see ``read_home`` to ask for it)."""
        return self.latest.get("HOME_POSITION")

    def texts_since(self, time_s: float) -> list[TimedText]:
        """The vehicle's complete STATUSTEXT lines since ``time_s`` (the link's clock), oldest first."""
        return self.state.texts.since(time_s)

    def age_s(self, name: str) -> float:
        """Wall seconds since the latest ``name`` message arrived (inf if never)."""
        return self.state.age_s(name, self._io.now())

    def acks_since(self, mark: int) -> tuple[list[CommandAck], int]:
        """Every COMMAND_ACK heard after number ``mark``, and the new mark (see LinkState)."""
        return self.state.acks_since(mark)

    # -- sending and receiving ----------------------------------------------------------

    def send(self, msg: Any) -> None:
        """Send one message (signed when signing is on)."""
        self._io.send(msg)

    def service(self) -> None:
        """Send the heartbeat if one is due; notice a silent vehicle."""
        self._io.service()

    def recv(self, timeout_s: float) -> Any | None:
        """The next accepted message from the autopilot, waiting at most ``timeout_s``."""
        return self._io.recv(timeout_s)

    def recv_decoded(self, timeout_s: float) -> telemetry.Telemetry | None:
        """The next typed value (messages without a decoder are skipped), or None."""
        deadline = self.now() + max(0.0, timeout_s)
        while True:
            decoded_before = self.state.decoded
            msg = self.recv(deadline - self.now())
            if msg is None:
                return None
            if self.state.decoded != decoded_before:
                value: telemetry.Telemetry = self.latest[msg.get_type()]
                return value

    def wait_for(self, match: Callable[[Any], bool], timeout_s: float) -> Any | None:
        """The first new accepted message for which ``match`` is true, or None after ``timeout_s``."""
        return port.wait_for(self, match, timeout_s)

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
