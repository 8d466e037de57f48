"""The MAVLink mission protocol, client (ground/companion) side, as a plain state machine.

Bring your own I/O (as h11): the client never touches a socket or a clock. Feed it
every received message with ``handle(msg, now_s)`` and call ``poll(now_s)`` when
``deadline_s`` has passed; both return the messages to send. ``carrot_mav.mavlink.mission_transfer``
runs it over a Link.

Protocol (mavlink.io "Mission Protocol"): upload = MISSION_COUNT, then the vehicle pulls
every item with MISSION_REQUEST_INT (or the legacy MISSION_REQUEST, which ArduPlane
sends; both are answered with MISSION_ITEM_INT), then MISSION_ACK. Download =
MISSION_REQUEST_LIST -> MISSION_COUNT, then MISSION_REQUEST_INT per item ->
MISSION_ITEM_INT (a legacy float MISSION_ITEM is accepted too), then our MISSION_ACK.
Clear = MISSION_CLEAR_ALL -> MISSION_ACK. Timeouts per the spec: 1.5 s by default,
0.25 s for an item in a download, at most 5 resends without progress; then the client
sends MISSION_ACK OPERATION_CANCELLED (so that the vehicle is idle again) and fails
with LinkTimeout. A MISSION_ACK with an error fails with ProtocolError naming the
MAV_MISSION_RESULT, except INVALID_SEQUENCE during an upload, which ArduPilot sends for
a duplicated item without ending its upload (timeouts still bound the transaction), and
OPERATION_CANCELLED during an upload, which is the vehicle's own timeout: LinkTimeout.

Which system sent a message is the link's business (it drops foreign packets);
the client only checks the message type and mission_type. One client serves one
mission_type (MISSION 0, FENCE 1 or RALLY 2, ``carrot_mav.mavlink.fence_items``): the
same protocol moves all three lists, and every message it sends carries that type. Items on the wire and the
timing are in ``carrot_mav.mavlink.mission_wire``; the client's phases and its one
transition table are here (its phases: ``carrot_mav.mavlink.mission_phases``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from carrot_mav.core.errors import LinkTimeout, MissionError, ProtocolError
from carrot_mav.core.mission import MissionItem
from carrot_mav.mavlink.mission_phases import ACTIVE, Phase, stalled
from carrot_mav.mavlink.mission_wire import (
    MAV_MISSION_ACCEPTED,
    MAV_MISSION_INVALID_SEQUENCE,
    MAV_MISSION_OPERATION_CANCELLED,
    MAV_MISSION_TYPE_MISSION,
    SPEC_TIMING,
    MissionMessages,
    MissionTiming,
    item_to_message,
    message_to_item,
    mission_result_name,
)

MISSION_MESSAGES = frozenset(
    {"MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM"}
)
"""The message types the client reads; every other type is passed over."""
MISSION_TYPE_LABELS = {MAV_MISSION_TYPE_MISSION: "mission", 1: "fence", 2: "rally point list"}
"""MAV_MISSION_TYPE -> what the client's errors call that list."""


class MissionClient:
    """One mission-protocol transaction at a time (upload, download or clear)."""

    def __init__(
        self,
        *,
        target_system: int,
        target_component: int = 1,
        mission_type: int = MAV_MISSION_TYPE_MISSION,
        timing: MissionTiming = SPEC_TIMING,
    ) -> None:
        self.target_system = target_system
        self.target_component = target_component
        self.mission_type = mission_type
        self.label = MISSION_TYPE_LABELS.get(mission_type, f"mission type {mission_type}")
        """What the list is called in errors: "mission", "fence" or "rally point list"."""
        self.timing = timing
        self._wire = MissionMessages(
            target_system=target_system, target_component=target_component, mission_type=mission_type
        )
        self.phase = Phase.IDLE
        self.operation = ""
        self.error: LinkTimeout | ProtocolError | None = None
        self.deadline_s: float | None = None
        self.resent = 0
        """Messages sent again after a timeout, over this client's life."""
        self.ignored = 0
        """Messages that did not fit the current phase (duplicates, stale answers)."""
        self._items: tuple[MissionItem, ...] = ()
        self._received: list[MissionItem] = []
        self._count = 0
        self._tries = 0
        self._highest_requested = -1
        self._last_sent: Any = None

    # -- public API -----------------------------------------------------------------

    @property
    def done(self) -> bool:
        """True once the transaction has ended, well or not."""
        return self.phase in (Phase.DONE, Phase.FAILED)

    @property
    def ok(self) -> bool:
        """True once the transaction has ended well."""
        return self.phase is Phase.DONE

    @property
    def items(self) -> tuple[MissionItem, ...]:
        """The downloaded items (after a successful download)."""
        return tuple(self._received)

    def start_upload(self, items: Sequence[MissionItem], now_s: float) -> list[Any]:
        """Begin an upload of ``items`` (seq must equal index). Returns MISSION_COUNT."""
        for index, item in enumerate(items):
            if item.seq != index:
                raise MissionError(f"item at index {index} has seq {item.seq}")
            item_to_message(item, target_system=0, target_component=0)  # fits the wire?
        self._begin("upload", Phase.AWAIT_FIRST_REQUEST)
        self._items = tuple(items)
        self._count = len(items)
        return self._send_first(self._wire.count(self._count), now_s, self.timing.timeout_s)

    def start_download(self, now_s: float) -> list[Any]:
        """Begin a download. Returns MISSION_REQUEST_LIST."""
        self._begin("download", Phase.AWAIT_COUNT)
        return self._send_first(self._wire.request_list(), now_s, self.timing.timeout_s)

    def start_clear(self, now_s: float) -> list[Any]:
        """Begin clearing the vehicle's mission. Returns MISSION_CLEAR_ALL."""
        self._begin("clear", Phase.CLEARING)
        return self._send_first(self._wire.clear_all(), now_s, self.timing.timeout_s)

    def handle(self, msg: Any, now_s: float) -> list[Any]:
        """Feed one received message; returns the messages to send in answer."""
        kind = msg.get_type()
        if kind not in MISSION_MESSAGES:
            return []
        if getattr(msg, "mission_type", MAV_MISSION_TYPE_MISSION) != self.mission_type:
            return []
        handler = _TRANSITIONS.get((self.phase, kind))
        if handler is None:
            self.ignored += 1
            return []
        return handler(self, msg, now_s)

    def poll(self, now_s: float) -> list[Any]:
        """Resend on timeout, or fail once the resends are used up."""
        if self.phase not in ACTIVE or self.deadline_s is None or now_s < self.deadline_s:
            return []
        self._tries += 1
        if self._tries > self.timing.retries:
            what = stalled(self.phase, highest_requested=self._highest_requested, received=len(self._received))
            cancel = self.phase is not Phase.CLEARING
            return self._fail(
                LinkTimeout(f"{self.label} {self.operation}: {what} after {self.timing.retries + 1} tries"),
                cancel=cancel,
            )
        self.resent += 1
        timeout = self.timing.item_timeout_s if self.phase is Phase.DOWNLOADING else self.timing.timeout_s
        self.deadline_s = now_s + timeout
        return [self._last_sent]

    def cancel(self, now_s: float) -> list[Any]:
        """Abandon the transaction (tell the vehicle, so it goes idle too)."""
        if self.phase not in ACTIVE:
            return []
        return self._fail(ProtocolError(f"{self.label} {self.operation} cancelled", remote=False), cancel=True)

    # -- transitions ------------------------------------------------------------------

    def _on_request(self, msg: Any, now_s: float) -> list[Any]:
        seq = int(msg.seq)
        if not 0 <= seq < self._count:
            self.ignored += 1
            return []
        self.phase = Phase.UPLOADING
        if seq > self._highest_requested:
            self._highest_requested = seq
            self._tries = 0
        self._last_sent = self._wire.item(self._items[seq])
        self.deadline_s = now_s + self.timing.timeout_s
        return [self._last_sent]

    def _on_upload_ack(self, msg: Any, now_s: float) -> list[Any]:
        result = int(msg.type)
        if result == MAV_MISSION_ACCEPTED:
            if self._highest_requested == self._count - 1:
                return self._finish()
            self.ignored += 1  # an ACCEPTED before every item was asked for is stale
            return []
        if result == MAV_MISSION_INVALID_SEQUENCE:
            # ArduPilot's answer to a duplicated item (its upload goes on), or a stale
            # answer from an earlier attempt: either way not the end of this upload.
            self.ignored += 1
            return []
        if result == MAV_MISSION_OPERATION_CANCELLED:
            # The vehicle gave up waiting for an item (ArduPilot after 8 s of silence): a
            # link failure, not a verdict on the mission, so a timeout (which may be retried).
            return self._fail(LinkTimeout(f"{self.label} upload: the vehicle timed out and cancelled it "
                                          f"(last item it asked for: {self._highest_requested})"))
        return self._fail(ProtocolError(f"vehicle rejected the {self.label} upload: {mission_result_name(result)}"))

    def _on_count(self, msg: Any, now_s: float) -> list[Any]:
        self._count = int(msg.count)
        self._received = []
        self._tries = 0
        if self._count == 0:
            return self._finish(ack=True)
        self.phase = Phase.DOWNLOADING
        self._last_sent = self._wire.request(0)
        self.deadline_s = now_s + self.timing.item_timeout_s
        return [self._last_sent]

    def _on_item(self, msg: Any, now_s: float) -> list[Any]:
        seq = int(msg.seq)
        expected = len(self._received)
        if seq != expected:
            self.ignored += 1
            if seq > expected:  # we missed one: ask again at once (spec)
                self.deadline_s = now_s + self.timing.item_timeout_s
                return [self._last_sent]
            return []
        try:
            self._received.append(message_to_item(msg))
        except (ValueError, TypeError) as exc:
            return self._fail(ProtocolError(f"vehicle sent an invalid mission item {seq}: {exc}"), cancel=True)
        self._tries = 0
        if len(self._received) == self._count:
            return self._finish(ack=True)
        self._last_sent = self._wire.request(len(self._received))
        self.deadline_s = now_s + self.timing.item_timeout_s
        return [self._last_sent]

    def _on_transfer_ack(self, msg: Any, now_s: float) -> list[Any]:
        result = int(msg.type)
        if result == MAV_MISSION_ACCEPTED:
            self.ignored += 1  # stale: nothing of ours is being acknowledged
            return []
        return self._fail(ProtocolError(f"vehicle ended the {self.label} download: {mission_result_name(result)}"))

    def _on_clear_ack(self, msg: Any, now_s: float) -> list[Any]:
        result = int(msg.type)
        if result == MAV_MISSION_ACCEPTED:
            return self._finish()
        return self._fail(ProtocolError(f"vehicle refused to clear the {self.label}: {mission_result_name(result)}"))

    # -- helpers ----------------------------------------------------------------------

    def _begin(self, operation: str, phase: Phase) -> None:
        if self.phase in ACTIVE:
            raise ProtocolError(f"{self.label} {self.operation} still running", remote=False)
        self.operation = operation
        self.phase = phase
        self.error = None
        self._tries = 0
        self._highest_requested = -1
        self._received = []

    def _send_first(self, msg: Any, now_s: float, timeout_s: float) -> list[Any]:
        self._last_sent = msg
        self.deadline_s = now_s + timeout_s
        return [msg]

    def _finish(self, *, ack: bool = False) -> list[Any]:
        self.phase = Phase.DONE
        self.deadline_s = None
        return [self._wire.ack(MAV_MISSION_ACCEPTED)] if ack else []

    def _fail(self, error: LinkTimeout | ProtocolError, *, cancel: bool = False) -> list[Any]:
        self.phase = Phase.FAILED
        self.error = error
        self.deadline_s = None
        return [self._wire.ack(MAV_MISSION_OPERATION_CANCELLED)] if cancel else []


_TRANSITIONS: dict[tuple[Phase, str], Callable[[MissionClient, Any, float], list[Any]]] = {
    (Phase.AWAIT_FIRST_REQUEST, "MISSION_REQUEST_INT"): MissionClient._on_request,
    (Phase.AWAIT_FIRST_REQUEST, "MISSION_REQUEST"): MissionClient._on_request,
    (Phase.AWAIT_FIRST_REQUEST, "MISSION_ACK"): MissionClient._on_upload_ack,
    (Phase.UPLOADING, "MISSION_REQUEST_INT"): MissionClient._on_request,
    (Phase.UPLOADING, "MISSION_REQUEST"): MissionClient._on_request,
    (Phase.UPLOADING, "MISSION_ACK"): MissionClient._on_upload_ack,
    (Phase.AWAIT_COUNT, "MISSION_COUNT"): MissionClient._on_count,
    (Phase.AWAIT_COUNT, "MISSION_ACK"): MissionClient._on_transfer_ack,
    (Phase.DOWNLOADING, "MISSION_ITEM_INT"): MissionClient._on_item,
    (Phase.DOWNLOADING, "MISSION_ITEM"): MissionClient._on_item,
    (Phase.DOWNLOADING, "MISSION_ACK"): MissionClient._on_transfer_ack,
    (Phase.CLEARING, "MISSION_ACK"): MissionClient._on_clear_ack,
}
"""(phase, message) -> transition; every other pair is ignored (and counted)."""
