"""DO commands executed in place: mission items sent as commands, their ACKs checked
without holding up the control loop.

``command_message`` turns a core ``DoCommand`` into its message: COMMAND_LONG with the
item's seven params, or, for a command with a location (DO_SET_ROI_LOCATION), COMMAND_INT
in the item's frame with x/y in degE7 (ArduPlane takes located commands as COMMAND_INT).

``CommandQueue`` sends them one at a time, in mission order (an ACK names only the
command number, and the autopilot itself runs DO commands one after another): the
loop calls ``service()`` often; the command in flight is resent on silence
(``timeout_s``, up to ``retries`` more times); its ACK, found among every ACK the link
heard (``acks_since``), settles it. A refusal (DENIED, UNSUPPORTED, FAILED, ...) is
recorded and never sent again; no ACK after the retries is recorded as ``"no ACK"``.
``results`` holds one ``CommandResult`` per command, for the flight's summary.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from dataclasses import dataclass
from typing import Any, Protocol

from carrot_mav.core.actions import DoCommand
from carrot_mav.core.mission import FRAME_CANONICAL
from carrot_mav.mavlink import encode
from carrot_mav.mavlink.decoders import CommandAck
from carrot_mav.mavlink.port import MessagePort, target_of

log = logging.getLogger(__name__)

MAV_RESULT_IN_PROGRESS = 5
NO_ACK = "no ACK"


class AckPort(MessagePort, Protocol):
    """A port that keeps every COMMAND_ACK it heard (carrot_mav.mavlink.link.Link does)."""

    def acks_since(self, mark: int) -> tuple[list[CommandAck], int]:
        """The ACKs heard after number ``mark``, and the new mark."""
        ...


def command_message(target: encode.Target, command: DoCommand, *, confirmation: int = 0) -> Any:
    """The COMMAND_LONG (or, with a location, COMMAND_INT) that executes ``command``."""
    if not command.located:
        return encode.command_long(target, command.command, command.params, confirmation=confirmation)
    lat, lon, alt = command.params[4:]
    return encode.command_int(target, command.command, command.params[:4],
                              frame=FRAME_CANONICAL.get(command.frame, command.frame),
                              x=round(lat * 1e7), y=round(lon * 1e7), z=alt)


@dataclass(frozen=True, kw_only=True, slots=True)
class CommandResult:
    """How one DO command went: ``result`` is the MAV_RESULT name (``"ACCEPTED"``,
    ``"DENIED"``, ...) or ``"no ACK"``."""

    seq: int
    command: str
    result: str

    @property
    def accepted(self) -> bool:
        """True when the autopilot ACKed it ACCEPTED."""
        return self.result == "ACCEPTED"

    def as_dict(self) -> dict[str, Any]:
        """``{seq, command, result}`` for the summary."""
        return {"seq": self.seq, "command": self.command, "result": self.result}


@dataclass(slots=True)
class _InFlight:
    command: DoCommand
    sent_s: float
    tries: int


class CommandQueue:
    """DO commands waiting, the one in flight, and the results so far."""

    def __init__(self, port: AckPort, *, timeout_s: float = 1.0, retries: int = 2) -> None:
        if not (timeout_s > 0 and retries >= 0):
            raise ValueError("timeout_s > 0 and retries >= 0")
        self.port = port
        self.timeout_s = timeout_s
        self.retries = retries
        self.results: list[CommandResult] = []
        self._waiting: deque[DoCommand] = deque()
        self._flight: _InFlight | None = None
        self._mark = port.acks_since(0)[1]

    @property
    def busy(self) -> bool:
        """True while a command waits or is in flight."""
        return self._flight is not None or bool(self._waiting)

    def submit(self, command: DoCommand) -> None:
        """Queue ``command``; it goes out with the next ``service()`` once those before it are done."""
        if not all(math.isfinite(p) for p in command.params):
            self._settle(command, "not sent: a parameter is not finite")
            return
        self._waiting.append(command)

    def service(self) -> None:
        """Read the ACKs heard since the last call; resend, give up or send the next as due."""
        acks, self._mark = self.port.acks_since(self._mark)
        flight = self._flight
        if flight is not None:
            for ack in acks:
                if ack.command == flight.command.command and ack.result != MAV_RESULT_IN_PROGRESS:
                    self._settle(flight.command, ack.result_name)
                    break
                if ack.command == flight.command.command:
                    flight.sent_s = self.port.now()  # in progress: the wait starts again
        self._resend_or_give_up()
        if self._flight is None and self._waiting:
            self._send(_InFlight(command=self._waiting.popleft(), sent_s=self.port.now(), tries=0))

    def _resend_or_give_up(self) -> None:
        flight = self._flight
        if flight is None or self.port.now() - flight.sent_s < self.timeout_s:
            return
        if flight.tries > self.retries:
            self._settle(flight.command, NO_ACK)
        else:
            self._send(flight)

    def _send(self, flight: _InFlight) -> None:
        self.port.send(command_message(target_of(self.port), flight.command, confirmation=flight.tries))
        flight.sent_s = self.port.now()
        flight.tries += 1
        self._flight = flight
        if flight.tries == 1:
            log.info("item %d: %s sent", flight.command.seq, flight.command.name)

    def _settle(self, command: DoCommand, result: str) -> None:
        self._flight = None
        outcome = CommandResult(seq=command.seq, command=command.name, result=result)
        self.results.append(outcome)
        if outcome.accepted:
            log.info("item %d: %s accepted", command.seq, command.name)
        else:
            log.warning("item %d: %s %s (not sent again)", command.seq, command.name,
                        "refused: " + result if result != NO_ACK else "got no ACK")
