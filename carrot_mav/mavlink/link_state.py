"""What the companion's link knows about its vehicle, updated packet by packet.

Pure bookkeeping (no sockets, no clock: ``now_s`` is an argument), used by
``carrot_mav.mavlink.link.Link`` on every parsed packet:

- BAD_DATA (garbage, bad CRC, unknown id, bad or missing signature when signing is
  on) is counted (``bad_data`` / ``bad_signature``) and dropped;
- the first autopilot heartbeat (not a GCS, not an onboard controller, not
  MAV_AUTOPILOT_INVALID) of the wanted system and component (any, by default) fixes the
  target; packets from any other system or component, or addressed to someone else,
  are counted as ``foreign`` and dropped. Other autopilots heard (``other_autopilots``)
  are warned about once each; other onboard controllers' heartbeats and setpoints
  (``controllers_heard``: who -> when) and MISSION_ACKs the vehicle sent to someone else
  (``foreign_mission_acks``) are remembered, for the companion to notice a second
  controller or ground station;
- decoded values (carrot_mav.mavlink.telemetry) become ``latest[name]``; impossible ones are
  counted as ``bad_values`` and dropped;
- a ``time_boot_ms`` that starts again (``carrot_mav.core.vehicle_clock``: back by more
  than 1 s to under half its last value, to no more than the vehicle could have counted
  since, confirmed by the next sample) is a vehicle reboot (``reboots``), which forgets the
  latest HOME_POSITION and HEARTBEAT (its mode is unknown until it says); UDP reordering
  at a fake vehicle's speed-up does not look like one, nor does a jump ahead and back. No
  heartbeat for ``heartbeat_timeout_s`` sets ``vehicle_lost`` until
  one comes back (``link_losses``);
- STATUSTEXT chunks are joined and the recent texts kept in ``texts``
  (carrot_mav.mavlink.texts).

Every COMMAND_ACK is also kept, in order, in ``acks`` (the last ``ACK_HISTORY``, numbered
by ``acks_total``), so that a caller that does not wait for an ACK (carrot_mav.mavlink.
do_commands) still sees each one, however many other messages came since.

Pymavlink's message objects are read, never changed: ``decoded`` counts the values
stored in ``latest``, so a caller that compares it before and after ``accept`` knows
whether that message was decoded.
"""

from __future__ import annotations

import logging
from collections import deque
from dataclasses import dataclass
from typing import Any

from carrot_mav.core.vehicle_clock import Tick, VehicleClock
from carrot_mav.mavlink import telemetry
from carrot_mav.mavlink.decoders import CommandAck, StatusText
from carrot_mav.mavlink.texts import TextLog

log = logging.getLogger("carrot_mav.mavlink.link")

SETPOINT_MESSAGES = frozenset({"SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT",
                               "SET_ATTITUDE_TARGET"})
"""Messages that only a controller sends: seen from someone else, they are another controller's."""
MAV_MISSION_ACCEPTED = 0
ACK_HISTORY = 64
"""COMMAND_ACKs kept in ``LinkState.acks``."""


@dataclass(frozen=True, kw_only=True, slots=True)
class LinkStats:
    """Counters since the link opened."""

    received: int = 0
    sent: int = 0
    bad_data: int = 0
    bad_signature: int = 0
    bad_values: int = 0
    foreign: int = 0
    io_errors: int = 0
    reboots: int = 0
    link_losses: int = 0

    def as_dict(self) -> dict[str, int]:
        """Counter name -> value."""
        return {name: getattr(self, name) for name in self.__slots__}


class LinkState:
    """The vehicle as seen through one link (see the module docstring)."""

    def __init__(
        self,
        *,
        source_system: int,
        source_component: int,
        target_system: int | None = None,
        target_component: int | None = None,
        heartbeat_timeout_s: float = 3.0,
    ) -> None:
        self.source_system = source_system
        self.source_component = source_component
        locked = target_system is not None and target_component is not None
        self.wanted = (target_system, target_component)
        """(system, component) asked for; None = any."""
        self.target_system = target_system if locked else None
        self.target_component = target_component if locked else None
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.vehicle: telemetry.VehicleInfo | None = None
        self.vehicle_lost = False
        self.latest: dict[str, Any] = {}
        """Message name -> latest typed value (see telemetry.DECODERS)."""
        self.texts = TextLog()
        """The vehicle's recent complete STATUSTEXT lines."""
        self.received_at_s: dict[str, float] = {}
        """Message name -> ``now_s`` when its latest value arrived."""
        self.counts = dict.fromkeys(LinkStats.__slots__, 0)
        self.decoded = 0
        """Values stored in ``latest`` so far (a sequence number: it grows by one per decoded message)."""
        self.other_autopilots: set[tuple[int, int]] = set()
        """Autopilots heard other than the target: (system, component)."""
        self.controllers_heard: dict[tuple[int, int], float] = {}
        """Other onboard controllers (heartbeat or setpoints) -> ``now_s`` when last heard."""
        self.foreign_mission_acks = 0
        """Accepting MISSION_ACKs the vehicle sent to someone else (an upload not ours)."""
        self.clock = VehicleClock()
        self.acks: deque[CommandAck] = deque(maxlen=ACK_HISTORY)
        self.acks_total = 0
        """COMMAND_ACKs decoded so far (the newest in ``acks`` is number ``acks_total``)."""

    @property
    def stats(self) -> LinkStats:
        """A snapshot of the counters."""
        return LinkStats(**self.counts)

    def acks_since(self, mark: int) -> tuple[list[CommandAck], int]:
        """The COMMAND_ACKs decoded after number ``mark`` (as many as are still kept) and the new mark."""
        new = min(self.acks_total - mark, len(self.acks))
        return (list(self.acks)[len(self.acks) - new:] if new > 0 else []), self.acks_total

    def count(self, name: str) -> None:
        """Add one to the counter ``name`` (a LinkStats field)."""
        self.counts[name] += 1

    def age_s(self, name: str, now_s: float) -> float:
        """Seconds from the latest ``name`` value to ``now_s`` (inf if none came)."""
        at = self.received_at_s.get(name)
        return float("inf") if at is None else now_s - at

    def check_silence(self, now_s: float) -> None:
        """Mark the vehicle lost once its heartbeats have stopped for the timeout."""
        if self.vehicle is None or self.vehicle_lost:
            return
        if self.age_s("HEARTBEAT", now_s) > self.heartbeat_timeout_s:
            self.vehicle_lost = True
            log.warning("no heartbeat from the vehicle for %.1f s", self.age_s("HEARTBEAT", now_s))

    def accept(self, msg: Any, now_s: float) -> bool:
        """True when ``msg`` is the autopilot's, for us and sound (state updated)."""
        kind = msg.get_type()
        if kind == "BAD_DATA":
            reason = str(getattr(msg, "reason", ""))
            self.count("bad_signature" if "signature" in reason.lower() else "bad_data")
            return False
        if kind.startswith("UNKNOWN"):
            self.count("bad_data")
            return False
        if self.target_system is None and kind == "HEARTBEAT":
            self._consider_autopilot(msg)
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if src != (self.target_system, self.target_component) or not self._addressed_to_us(msg):
            self._note_foreign(kind, msg, src, now_s)
            self.count("foreign")
            return False
        if kind in telemetry.DECODERS and not self._update(kind, msg, now_s):
            return False
        self.count("received")
        return True

    def _consider_autopilot(self, msg: Any) -> None:
        beat = telemetry.decode_heartbeat(msg)
        system, component = self.wanted
        if beat.is_autopilot_candidate and system in (None, beat.system_id) and component in (None, beat.component_id):
            self.target_system, self.target_component = beat.system_id, beat.component_id

    def _note_foreign(self, kind: str, msg: Any, src: tuple[int, int], now_s: float) -> None:
        """Remember who else is on the link: other autopilots, other controllers, others' uploads."""
        if src == (self.source_system, self.source_component):
            return
        if kind == "HEARTBEAT":
            try:
                beat = telemetry.decode_heartbeat(msg)
            except (ValueError, TypeError, AttributeError):
                return
            if beat.is_autopilot_candidate and src not in self.other_autopilots:
                self.other_autopilots.add(src)
                log.warning("another autopilot on the link: system %d component %d (%s; choose with "
                            "--target-system / --target-component)", *src,
                            f"flying {self.target_system}/{self.target_component}" if self.target_system
                            is not None else "not the one asked for")
            elif beat.mav_type == telemetry.MAV_TYPE_ONBOARD_CONTROLLER:
                self.controllers_heard[src] = now_s
        elif kind in SETPOINT_MESSAGES:
            self.controllers_heard[src] = now_s
        elif (kind == "MISSION_ACK" and src == (self.target_system, self.target_component)
              and getattr(msg, "type", None) == MAV_MISSION_ACCEPTED):
            self.foreign_mission_acks += 1
            log.warning("the vehicle accepted a mission upload from system %s component %s",
                        getattr(msg, "target_system", "?"), getattr(msg, "target_component", "?"))

    def _addressed_to_us(self, msg: Any) -> bool:
        system = getattr(msg, "target_system", 0)
        component = getattr(msg, "target_component", 0)
        return system in (0, self.source_system) and component in (0, self.source_component)

    def _update(self, kind: str, msg: Any, now_s: float) -> bool:
        try:
            value = telemetry.DECODERS[kind](msg)
        except (ValueError, TypeError, AttributeError) as exc:
            self.count("bad_values")
            log.debug("dropped %s: %s", kind, exc)
            return False
        if isinstance(value, telemetry.Heartbeat):
            if not value.is_autopilot_candidate:
                self.count("foreign")
                return False
            self._on_heartbeat(value, now_s)
        elif isinstance(value, StatusText):
            done = self.texts.add(value, now_s)
            if done is not None:
                log.info("vehicle: %s", done.text)
        elif isinstance(value, CommandAck):
            self.acks.append(value)
            self.acks_total += 1
        boot_s = getattr(value, "time_boot_s", None)
        if boot_s is not None:
            self._track_boot(boot_s, now_s)
        self.latest[kind] = value
        self.received_at_s[kind] = now_s
        self.decoded += 1
        return True

    def _on_heartbeat(self, beat: telemetry.Heartbeat, now_s: float) -> None:
        if self.vehicle is None:
            self.vehicle = telemetry.VehicleInfo(
                system_id=beat.system_id, component_id=beat.component_id,
                autopilot=telemetry.AutopilotKind.from_mav_autopilot(beat.autopilot),
                mav_type=beat.mav_type,
            )
            log.info("autopilot %s (system %d, MAV_TYPE %d)", self.vehicle.autopilot.value,
                     beat.system_id, beat.mav_type)
        if self.vehicle_lost:
            self.vehicle_lost = False
            self.count("link_losses")
            log.warning("vehicle heartbeat back after %.1f s", self.age_s("HEARTBEAT", now_s))

    def _track_boot(self, boot_s: float, now_s: float) -> None:
        last = self.clock.newest
        if self.clock.observe(boot_s, now_s) is Tick.RESTART:
            self.count("reboots")
            for stale in ("HOME_POSITION", "HEARTBEAT"):  # its home and mode are unknown until it says again
                self.latest.pop(stale, None)
            log.warning("vehicle rebooted (time_boot %.1f s -> %.1f s)", last[0] if last else 0.0, boot_s)
