"""The vehicle side of the MAVLink mission protocol, as a plain state machine.

No sockets and no clock ("bring your own I/O"): ``handle(msg, now_s)`` takes one received
mission message and returns the messages to send back; ``poll(now_s)`` returns the
re-requests and cancellations due by then. Timing follows ArduPlane
(MissionItemProtocol.cpp): an item not received within 1 s is asked for again; 8 s of
silence cancels the upload (MISSION_ACK OPERATION_CANCELLED).

Upload: MISSION_COUNT -> MISSION_REQUEST_INT (MISSION_REQUEST in the arduplane
personality) per item -> MISSION_ITEM_INT or MISSION_ITEM -> ... -> MISSION_ACK. The
stored mission is replaced only when the last item has arrived and every item was valid;
an error ACK, a cancel or a timeout leaves the old mission. An item with the wrong seq is
not stored: an earlier one (a duplicate) gets the expected item asked for again; a later
one is answered MISSION_ACK INVALID_SEQUENCE (as ArduPilot, without ending the upload)
and the expected item is asked for again. The last item sent again after the final ACK
(the client missed it) is ACKed again.

Download: MISSION_REQUEST_LIST -> MISSION_COUNT; MISSION_REQUEST_INT -> MISSION_ITEM_INT;
MISSION_REQUEST -> MISSION_ITEM (with a warning in the arduplane personality).
Fence and rally lists (mission_type 1 / 2) are held beside the mission, each on its own,
with the same protocol and the same rule (a failed or cancelled upload keeps the old list);
they have no home item, and ``sitl.plan_lists`` says which items they take and how they
are stored. Every reply carries the mission_type it answers.
In the arduplane personality item 0 is the vehicle's home (frame 0, AMSL), uploaded
item 0 is discarded, frames 5 / 6 / 11 are stored as 0 / 3 / 10, and a command ArduPilot
stores without a location (everything but ``STORED_IN_LOCATION``: DO_JUMP,
DO_CHANGE_SPEED, DO_SET_SERVO, ...) is read back in frame 0 (AUTOPILOTS.md); a download
gives back only the params ArduPlane keeps, as it keeps them, zeros elsewhere, and
autocontinue 1 (``kept_params.ardupilot_read_back``); AUTO flies those forms (sitl/auto.py). In the px4
personality items are checked and stored by PX4's rules (sitl/px4_mission.py): item 0 is
the first mission item, and an item PX4 refuses ends the upload with its error ACK.

MISSION_CLEAR_ALL empties the mission (MAV_MISSION_ERROR during an upload); in the
arduplane personality also while ``running`` (the owner sets it while AUTO flies the
mission), as ArduPilot refuses to clear a running mission.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import Cmd, Frame, MissionItem
from carrot_mav.mavlink.kept_params import ardupilot_read_back
from sitl import plan_lists, px4_mission
from sitl.mission_codec import STORED_IN_LOCATION, arduplane_frame, decode_item, encode_item_float, encode_item_int
from sitl.personality import Personality

__all__ = ["STORED_IN_LOCATION", "MissionServer"]
log = logging.getLogger(__name__)

REQUEST_TIMEOUT_S = 1.0
UPLOAD_TIMEOUT_S = 8.0
MISSION = mavlink2.MAV_MISSION_TYPE_MISSION
ALL_TYPES = mavlink2.MAV_MISSION_TYPE_ALL


@dataclass(slots=True)
class _Upload:
    partner: tuple[int, int]
    count: int
    started_s: float
    last_receive_s: float
    last_request_s: float
    mission_type: int = 0
    items: list[MissionItem] = field(default_factory=list)

    @property
    def expected(self) -> int:
        return len(self.items)


class MissionServer:
    """Stores the mission (``items``, item seq == index) and answers the protocol."""

    def __init__(self, *, personality: Personality, home: GeoPoint, capacity: int = 700) -> None:
        self.personality = personality
        self.home = home
        self.capacity = capacity
        self._items: tuple[MissionItem, ...] = ()
        self.lists: dict[int, tuple[MissionItem, ...]] = {kind: () for kind in plan_lists.LIST_TYPES}
        """The fence (1) and rally (2) lists, item seq == index."""
        self.current_seq = 0
        self.revision = 0  # +1 each time the stored mission changes
        self.running = False  # AUTO is flying the stored mission (set by the owner)
        self._upload: _Upload | None = None
        self._last_upload: tuple[tuple[int, int], int, int] | None = None  # (partner, count, type), last ACCEPTED

    # ---- the stored mission ---------------------------------------------------------
    @property
    def items(self) -> tuple[MissionItem, ...]:
        """The mission as it is read back (arduplane: item 0 = the vehicle's home)."""
        if not self.personality.home_is_item0:
            return self._items
        home = MissionItem(seq=0, frame=Frame.GLOBAL, command=Cmd.NAV_WAYPOINT, lat_deg=self.home.lat_deg,
                           lon_deg=self.home.lon_deg, alt_m=self.home.alt_m)
        return (home, *self._items[1:])

    @property
    def busy(self) -> bool:
        """An upload is in progress."""
        return self._upload is not None

    def set_current(self, seq: int) -> bool:
        """Make ``seq`` the current item; False if there is no such item."""
        if not 0 <= seq < len(self.items):
            return False
        self.current_seq = seq
        return True

    def _held(self, mission_type: int) -> tuple[MissionItem, ...]:
        return self.items if mission_type == MISSION else self.lists[mission_type]

    def _keep(self, items: list[MissionItem], mission_type: int) -> None:
        if mission_type == MISSION:
            return self._store(items)
        self.lists[mission_type] = tuple(plan_lists.stored_item(item, mission_type, self.personality)
                                         for item in items)

    def _store(self, items: list[MissionItem]) -> None:
        if self.personality.frameless_commands:
            items = [replace(item, frame=arduplane_frame(item)) for item in items]
        elif self.personality.is_px4:
            items = [px4_mission.stored_item(item) for item in items]
        self._items = tuple(replace(item, current=False) for item in items)
        if not 0 < self.current_seq < len(self.items):
            self.current_seq = 1 if len(self.items) > 1 else 0
        self.revision += 1

    # ---- protocol -------------------------------------------------------------------
    def handle(self, msg, now_s: float) -> list:
        """Replies to one received mission-protocol message."""
        kind = msg.get_type()
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = int(getattr(msg, "mission_type", MISSION))
        handler = {
            "MISSION_COUNT": self._on_count,
            "MISSION_ITEM_INT": self._on_item,
            "MISSION_ITEM": self._on_item,
            "MISSION_REQUEST_LIST": self._on_request_list,
            "MISSION_REQUEST_INT": self._on_request,
            "MISSION_REQUEST": self._on_request,
            "MISSION_CLEAR_ALL": self._on_clear_all,
            "MISSION_SET_CURRENT": self._on_set_current,
            "MISSION_ACK": self._on_ack,
        }.get(kind)
        if handler is None:
            return []
        return handler(msg, partner, mission_type, now_s)

    def poll(self, now_s: float) -> list:
        """Re-request the expected item after 1 s; cancel after 8 s of silence."""
        upload = self._upload
        if upload is None:
            return []
        if now_s - upload.last_receive_s > UPLOAD_TIMEOUT_S:
            self._upload = None
            log.info("mission upload from %s timed out at item %d of %d", upload.partner,
                     upload.expected, upload.count)
            return [self._ack(upload.partner, mavlink2.MAV_MISSION_OPERATION_CANCELLED, upload.mission_type)]
        if now_s - upload.last_request_s >= REQUEST_TIMEOUT_S:
            upload.last_request_s = now_s
            return [self._request(upload)]
        return []

    def _ack(self, partner: tuple[int, int], result: int, mission_type: int):
        return mavlink2.MAVLink_mission_ack_message(partner[0], partner[1], result, mission_type)

    def _request(self, upload: _Upload):
        sysid, compid = upload.partner
        kind = upload.mission_type
        if self.personality.legacy_mission_requests:
            return mavlink2.MAVLink_mission_request_message(sysid, compid, upload.expected, kind)
        return mavlink2.MAVLink_mission_request_int_message(sysid, compid, upload.expected, kind)

    def _on_count(self, msg, partner, mission_type, now_s) -> list:
        count = int(msg.count)
        if mission_type != MISSION and mission_type not in plan_lists.LIST_TYPES:
            return [self._ack(partner, mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)]
        if self._upload is not None and self._upload.partner != partner:
            return [self._ack(partner, mavlink2.MAV_MISSION_DENIED, mission_type)]
        self._upload = None
        if count > self.capacity:
            return [self._ack(partner, mavlink2.MAV_MISSION_NO_SPACE, mission_type),
                    _text(mavlink2.MAV_SEVERITY_WARNING, f"Only {self.capacity} items are supported")]
        if count == 0:
            self._keep([], mission_type)
            self._last_upload = (partner, 0, mission_type)
            return [self._ack(partner, mavlink2.MAV_MISSION_ACCEPTED, mission_type)]
        self._upload = _Upload(partner=partner, count=count, started_s=now_s, last_receive_s=now_s,
                               last_request_s=now_s, mission_type=mission_type)
        return [self._request(self._upload)]

    def _on_item(self, msg, partner, mission_type, now_s) -> list:
        seq = int(msg.seq)
        upload = self._upload
        if upload is None:
            if self._last_upload is not None and self._last_upload == (partner, seq + 1, mission_type):
                return [self._ack(partner, mavlink2.MAV_MISSION_ACCEPTED, mission_type)]
            return [] if mission_type in (MISSION, *plan_lists.LIST_TYPES) else [
                self._ack(partner, mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)]
        if partner != upload.partner or mission_type != upload.mission_type:
            return [self._ack(partner, mavlink2.MAV_MISSION_DENIED, mission_type)]
        upload.last_receive_s = now_s
        if seq != upload.expected:
            upload.last_request_s = now_s
            replies = [] if seq < upload.expected else [
                self._ack(partner, mavlink2.MAV_MISSION_INVALID_SEQUENCE, mission_type)]
            return [*replies, self._request(upload)]
        item, result = self._checked(msg, mission_type)
        if item is None:
            self._upload = None
            log.info("upload (type %d) from %s rejected at item %d: result %d", mission_type, partner, seq, result)
            return [self._ack(partner, result, mission_type)]
        upload.items.append(item)
        if upload.expected < upload.count:
            upload.last_request_s = now_s
            return [self._request(upload)]
        return self._complete(upload)

    def _checked(self, msg, mission_type: int) -> tuple[MissionItem | None, int]:
        if mission_type != MISSION:
            return plan_lists.check_item(msg, mission_type, self.personality)
        item, result = decode_item(msg)
        if item is not None and self.personality.is_px4:
            result = px4_mission.check_item(item)
            item = item if result == mavlink2.MAV_MISSION_ACCEPTED else None
        return item, result

    def _complete(self, upload: _Upload) -> list:
        self._upload = None
        kind, partner = upload.mission_type, upload.partner
        problem = plan_lists.check_list(upload.items, kind)
        if problem is not None:
            log.info("fence upload from %s refused: %s", partner, problem)
            return [self._ack(partner, mavlink2.MAV_MISSION_ERROR, kind)]
        self._keep(upload.items, kind)
        self._last_upload = (partner, upload.count, kind)
        ack = self._ack(partner, mavlink2.MAV_MISSION_ACCEPTED, kind)
        if self.personality.is_px4 or kind != MISSION:
            return [ack]  # PX4 says nothing more; nor does ArduPilot for a fence
        return [ack, _text(mavlink2.MAV_SEVERITY_INFO, "Flight plan received")]

    def _on_request_list(self, msg, partner, mission_type, now_s) -> list:
        if mission_type != MISSION and mission_type not in plan_lists.LIST_TYPES:
            return [self._ack(partner, mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)]
        if self._upload is not None:
            return [self._ack(partner, mavlink2.MAV_MISSION_DENIED, mission_type)]
        count = len(self._held(mission_type))
        return [mavlink2.MAVLink_mission_count_message(partner[0], partner[1], count, mission_type)]

    def _on_request(self, msg, partner, mission_type, now_s) -> list:
        seq = int(msg.seq)
        if self._upload is not None and self._upload.mission_type == mission_type:
            return [self._ack(partner, mavlink2.MAV_MISSION_DENIED, mission_type)]
        items = self._held(mission_type) if mission_type in (MISSION, *plan_lists.LIST_TYPES) else ()
        if not 0 <= seq < len(items):
            return [self._ack(partner, mavlink2.MAV_MISSION_INVALID_SEQUENCE, mission_type)]
        item, current = items[seq], seq == self.current_seq and mission_type == MISSION
        if self.personality.frameless_commands and mission_type == MISSION:
            item = ardupilot_read_back(item)  # only the params ArduPlane keeps, as it keeps them
        if msg.get_type() == "MISSION_REQUEST_INT":
            return [encode_item_int(item, partner[0], partner[1], mission_type, current=current)]
        replies = [encode_item_float(item, partner[0], partner[1], mission_type, current=current)]
        if self.personality.legacy_mission_requests:
            replies.append(_text(mavlink2.MAV_SEVERITY_WARNING, "got MISSION_REQUEST; use MISSION_REQUEST_INT!"))
        return replies

    def _on_clear_all(self, msg, partner, mission_type, now_s) -> list:
        if mission_type not in (MISSION, ALL_TYPES, *plan_lists.LIST_TYPES):
            return [self._ack(partner, mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)]
        refused = self.running and self.personality.clear_refused_while_running and mission_type in (MISSION, ALL_TYPES)
        if self._upload is not None or refused:
            return [self._ack(partner, mavlink2.MAV_MISSION_ERROR, mission_type)]
        for kind in (MISSION, *plan_lists.LIST_TYPES) if mission_type == ALL_TYPES else (mission_type,):
            self._keep([], kind)
        return [self._ack(partner, mavlink2.MAV_MISSION_ACCEPTED, mission_type)]

    def _on_set_current(self, msg, partner, mission_type, now_s) -> list:
        seq = int(msg.seq)
        if not self.set_current(seq):
            return [_text(mavlink2.MAV_SEVERITY_WARNING, f"Mission item {seq} does not exist")]
        return []

    def _on_ack(self, msg, partner, mission_type, now_s) -> list:
        upload = self._upload
        if upload is not None and upload.partner == partner and mission_type == upload.mission_type:
            log.info("mission upload from %s ended by the client (result %d)", partner, int(msg.type))
            self._upload = None
        return []


def _text(severity: int, text: str):
    return mavlink2.MAVLink_statustext_message(severity, text.encode()[:50])
