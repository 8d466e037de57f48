"""What the link's operations need of a link: two small Protocols and a bounded wait.

The operations above the link (commands with ACK, stream requests, reading home, the
mission transfer) are plain functions of a *port*: anything that sends and receives
messages for one vehicle and has a clock. ``carrot_mav.mavlink.link.Link`` is one; a
test's fake is another. So these modules never import the link, and the link imports
them, never the other way round.

- ``MessagePort``: ``now()``, ``send(msg)``, ``recv(timeout_s)``, ``target_system``,
  ``target_component``; enough for the mission protocol and for commands.
- ``VehiclePort``: a MessagePort that also keeps the latest decoded values
  (``latest``, ``age_s``) and stamps setpoints (``time_boot_ms``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

from carrot_mav.core.errors import LinkTimeout
from carrot_mav.mavlink import encode


class MessagePort(Protocol):
    """Sends to and receives from one vehicle component, with a monotonic clock [s]."""

    @property
    def target_system(self) -> int | None:
        """The vehicle's system id (None until its heartbeat is heard)."""
        ...

    @property
    def target_component(self) -> int | None:
        """The vehicle's component id (the autopilot's; None, like ``target_system``, until its
        heartbeat is heard, unless given)."""
        ...

    def now(self) -> float:
        """Monotonic time [s]."""
        ...

    def recv(self, timeout_s: float) -> Any | None:
        """The next accepted message, waiting at most ``timeout_s``; None when none came."""
        ...

    def send(self, msg: Any) -> None:
        """Send one message to the vehicle."""
        ...


class VehiclePort(MessagePort, Protocol):
    """A MessagePort that keeps the latest decoded value of each message type."""

    @property
    def latest(self) -> Mapping[str, Any]:
        """Message name -> latest typed value (carrot_mav.mavlink.telemetry.DECODERS)."""
        ...

    def age_s(self, name: str) -> float:
        """Seconds since the latest ``name`` value arrived (inf if never)."""
        ...

    def time_boot_ms(self) -> int:
        """The companion's own milliseconds since the link opened (setpoint stamps)."""
        ...


def target_of(port: MessagePort) -> encode.Target:
    """The vehicle the port talks to; LinkTimeout before its heartbeat was heard."""
    if port.target_system is None or port.target_component is None:
        raise LinkTimeout("no autopilot heard yet (call wait_heartbeat first)")
    return encode.Target(system=port.target_system, component=port.target_component)


def wait_for(port: MessagePort, match: Callable[[Any], bool], timeout_s: float) -> Any | None:
    """The first new message for which ``match`` is true, or None after ``timeout_s``.

    Messages that do not match are consumed (a link still updates its latest values).
    """
    deadline = port.now() + max(0.0, timeout_s)
    while True:
        msg = port.recv(deadline - port.now())
        if msg is None or match(msg):
            return msg
