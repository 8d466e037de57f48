"""The fake vehicle's MAVLink face, without sockets: messages in, messages out.

``Autopilot.handle(msg, link)`` takes one decoded message that arrived on ``link`` and
returns what to send; ``Autopilot.step()`` advances the vehicle one physics step and
returns the telemetry, mission re-requests and notices that are due. Links are small
integers owned by the caller (sitl/server.py); ``Outgoing.link is None`` means every link.
Replies go back on the link the request came from; STATUSTEXT, PARAM_VALUE after a
PARAM_SET, MISSION_ITEM_REACHED and CAMERA_FEEDBACK go to every link (as ArduPilot). A
telemetry message that cannot be built is dropped and counted in ``stats.unsent``, never
fatal: the other streams keep flowing. In the ``px4`` personality, modes, offboard setpoints
and the mission's numbering and feasibility go through sitl/px4*.py.
"""

from __future__ import annotations

import logging
import struct
from collections import Counter
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.actions import DoCommand
from carrot_mav.core.modes import ArduPlaneMode
from sitl import commands, px4_mission, px4_setpoints, setpoints
from sitl.mission_server import MissionServer
from sitl.params import ParamStore
from sitl.personality import Personality
from sitl.px4 import SEVERITY_CRITICAL, Px4Vehicle
from sitl.telemetry import (
    DATA_STREAM_GROUPS,
    ON_REQUEST,
    STREAMS,
    Encoder,
    LinkStats,
    StreamSchedule,
    identity_for,
)
from sitl.vehicle import Vehicle
from sitl.vehicle_values import SEVERITY_INFO, ItemReached, StatusText

log = logging.getLogger(__name__)
M = mavlink2
LINK_REPORT_INTERVAL_S = 5.0
_MISSION_MESSAGES = frozenset({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_REQUEST_LIST",
                               "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_CLEAR_ALL",
                               "MISSION_SET_CURRENT", "MISSION_ACK"})


@dataclass(frozen=True, slots=True)
class Outgoing:
    """A message to send: on ``link``, or on every link when ``link`` is None."""

    link: int | None
    msg: mavlink2.MAVLink_message


class Autopilot:
    """The fake vehicle's MAVLink face: messages in, messages out (see the module doc)."""

    def __init__(self, *, vehicle: Vehicle, params: ParamStore, personality: Personality, sysid: int,
                 compid: int = 1, seed: int | None = None) -> None:
        self.vehicle = vehicle
        self.params = params
        self.personality = personality
        self.sysid, self.compid = sysid, compid
        self.mission = MissionServer(personality=personality, home=vehicle.home)
        self.stats = LinkStats()
        self.encoder = Encoder(vehicle, identity_for(personality.name, sysid), self.stats, seed)
        self.encoder.mission_total = lambda: len(self.mission.items)
        self.payload = self.encoder.payload  # servos, relays, camera (sitl/payload.py)
        self._schedules: dict[int, StreamSchedule] = {}
        self._mission_link: int | None = None
        self._mission_revision = self.mission.revision
        self._current_seq = vehicle.runner.current_seq
        self._reported = (0, 0)
        self._next_report_s = LINK_REPORT_INTERVAL_S
        self.received: Counter[str] = Counter()  # accepted messages by type (for tests and logs)
        self.last_received_s: dict[str, float] = {}  # simulated time each type last arrived
        self._sync_mission()

    # ---- helpers used by sitl.commands --------------------------------------------
    def schedule(self, link: int) -> StreamSchedule:
        """The stream schedule of ``link`` (created at the default rates on first use)."""
        if link not in self._schedules:
            self._schedules[link] = StreamSchedule(self.vehicle.time_s)
        return self._schedules[link]

    def encode(self, msg_id: int):
        """The message ``msg_id`` (a key of telemetry.ON_REQUEST) as it would be sent now."""
        return getattr(self.encoder, ON_REQUEST[msg_id])()

    def text(self, severity: int, text: str) -> Outgoing:
        """A STATUSTEXT for every link."""
        return Outgoing(None, self.encoder.statustext(severity, text))

    def set_mission_current(self, seq: int) -> bool:
        """Make ``seq`` the current mission item; False if there is no such item."""
        if not self.mission.set_current(seq):
            return False
        self.vehicle.runner.set_current(seq + self.vehicle.mission_seq_offset)
        return True

    # ---- input ---------------------------------------------------------------------
    def add_link(self, link: int) -> None:
        """Start streaming telemetry on a new link at the default rates."""
        self.schedule(link)

    def handle(self, msg, link: int) -> list[Outgoing]:
        """What to send in answer to one received message."""
        if not self._for_us(msg):
            return []
        kind = msg.get_type()
        self.received[kind] += 1
        self.last_received_s[kind] = self.vehicle.time_s
        if kind in _MISSION_MESSAGES:
            return self._mission_message(msg, link)
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            args = commands.decode_command(msg, link)
            result, extra = commands.run_command(self, args)
            ack = M.MAVLink_command_ack_message(args.command, result, 0, 0, *args.source)
            return [Outgoing(link, ack), *(e if isinstance(e, Outgoing) else Outgoing(link, e) for e in extra)]
        if kind == "SET_MODE":
            result = self._set_mode_message(msg)
            ack = M.MAVLink_command_ack_message(M.MAVLINK_MSG_ID_SET_MODE, result, 0, 0,
                                                msg.get_srcSystem(), msg.get_srcComponent())
            return [Outgoing(link, ack)]
        if isinstance(self.vehicle, Px4Vehicle) and kind in _PX4_SETPOINTS:
            self._px4_setpoint(msg)
            return []
        if kind == "SET_POSITION_TARGET_LOCAL_NED":
            note = setpoints.local_ned(self.vehicle, msg, self.personality.obeys_yaw_rate)
            return [self.text(SEVERITY_INFO, note)] if note else []
        if kind == "SET_POSITION_TARGET_GLOBAL_INT":
            setpoints.global_int(self.vehicle, msg)
        elif kind == "SET_ATTITUDE_TARGET":
            setpoints.attitude_target(self.vehicle, msg)
        elif kind.startswith("PARAM_"):
            return self._param_message(msg, link)
        elif kind == "REQUEST_DATA_STREAM":
            self._request_data_stream(msg, link)
        return []

    def _set_mode_message(self, msg) -> int:
        if not int(msg.base_mode) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return M.MAV_RESULT_FAILED
        if isinstance(self.vehicle, Px4Vehicle):
            return self.vehicle.request_custom_mode(int(msg.custom_mode))
        return M.MAV_RESULT_ACCEPTED if self.vehicle.set_mode(int(msg.custom_mode)) else M.MAV_RESULT_FAILED

    def _px4_setpoint(self, msg) -> None:
        assert isinstance(self.vehicle, Px4Vehicle)
        v, kind, now = self.vehicle, msg.get_type(), self.vehicle.time_s
        if kind == "SET_POSITION_TARGET_LOCAL_NED":
            setpoint = px4_setpoints.local_ned(msg, now)
        elif kind == "SET_POSITION_TARGET_GLOBAL_INT":
            setpoint = px4_setpoints.global_int(msg, now, v.home, v.local)
        else:
            setpoint = px4_setpoints.attitude_target(msg, now)
        if setpoint is not None:
            v.offboard_setpoint(setpoint)

    def _for_us(self, msg) -> bool:
        target = getattr(msg, "target_system", None)
        if target is not None and target not in (0, self.sysid):
            return False
        component = getattr(msg, "target_component", None)
        return component is None or component in (0, self.compid)

    def _mission_message(self, msg, link: int) -> list[Outgoing]:
        if msg.get_type() == "MISSION_COUNT":
            self._mission_link = link
        runner = self.vehicle.runner
        self.mission.running = self.vehicle.mode == ArduPlaneMode.AUTO and runner.active and not runner.complete
        replies = self.mission.handle(msg, self.vehicle.time_s)
        out = [Outgoing(None if r.get_type() == "STATUSTEXT" else link, r) for r in replies]
        if msg.get_type() == "MISSION_SET_CURRENT" and self.mission.current_seq == int(msg.seq):
            self.set_mission_current(int(msg.seq))
            out.append(Outgoing(link, self.encoder.mission_current()))
        rejection = self._sync_mission()
        if rejection is not None:
            out.extend(Outgoing(None, m) for m in self.encoder.statustext_chunks(SEVERITY_CRITICAL, rejection))
        return out

    def _sync_mission(self) -> str | None:
        """Hand a changed mission to the vehicle; PX4's feasibility verdict, if it refuses it."""
        if self.mission.revision == self._mission_revision:
            return None
        self._mission_revision = self.mission.revision
        items = self.mission.items
        if not isinstance(self.vehicle, Px4Vehicle):
            self.vehicle.load_mission(items)
            return None
        self.vehicle.load_mission(px4_mission.runner_items(items, self.vehicle.home))
        rejection = px4_mission.feasibility(items, int(self.params["MIS_TKO_LAND_REQ"]))
        self.vehicle.mission_feasible = rejection is None
        if rejection is not None:
            log.info("%s", rejection)
        return rejection

    def _param_value(self, name: str):
        return M.MAVLink_param_value_message(name.encode(), self.params[name], M.MAV_PARAM_TYPE_REAL32,
                                             len(self.params), self.params.index(name))

    def _param_message(self, msg, link: int) -> list[Outgoing]:
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            return [Outgoing(link, self._param_value(name)) for name, _ in self.params.items()]
        if kind == "PARAM_REQUEST_READ":
            index = int(msg.param_index)
            names = [name for name, _ in self.params.items()]
            name = names[index] if 0 <= index < len(names) else _param_name(msg.param_id)
            return [Outgoing(link, self._param_value(name))] if name in self.params else []
        if kind == "PARAM_SET":
            name = _param_name(msg.param_id)
            if name not in self.params:
                log.info("PARAM_SET of unknown parameter %r ignored", name)
                return []
            if self.params.set(name, float(msg.param_value)):
                self.vehicle.set_tuning(self.params.tuning())
                log.info("parameter %s set to %g", name, self.params[name])
                return [Outgoing(None, self._param_value(name))]
            return [Outgoing(link, self._param_value(name))]  # refused: the old value
        return []

    def _request_data_stream(self, msg, link: int) -> None:
        stream, rate = int(msg.req_stream_id), int(msg.req_message_rate)
        ids = STREAMS if stream == M.MAV_DATA_STREAM_ALL else DATA_STREAM_GROUPS.get(stream, ())
        hz = min(float(rate), self.personality.max_stream_hz)
        interval = None if not msg.start_stop or hz <= 0 else 1.0 / hz
        for msg_id in ids:
            if msg_id != M.MAVLINK_MSG_ID_HEARTBEAT:
                self.schedule(link).set_interval(msg_id, interval, self.vehicle.time_s)

    # ---- time ----------------------------------------------------------------------
    def step(self) -> list[Outgoing]:
        """One physics step, then everything due at the new time."""
        v = self.vehicle
        v.step()
        now = v.time_s
        self.mission.current_seq = max(v.runner.current_seq - v.mission_seq_offset, 0) if self.mission.items else 0
        out: list[Outgoing] = []
        for action in v.runner.take_actions():  # AUTO runs its mission's DO commands itself
            self._run_mission_command(action)
        out.extend(Outgoing(None, m) for m in self.encoder.payload_messages(now))  # pictures taken
        for event in v.take_events():
            if isinstance(event, StatusText):
                out.append(self.text(event.severity, event.text))
            elif isinstance(event, ItemReached):
                out.append(Outgoing(None, M.MAVLink_mission_item_reached_message(event.seq)))
        if v.runner.current_seq != self._current_seq:
            self._current_seq = v.runner.current_seq
            out.append(Outgoing(None, self.encoder.mission_current()))
        out.extend(Outgoing(self._mission_link, r) for r in self.mission.poll(now))
        cache: dict[int, object] = {}
        for link, schedule in self._schedules.items():
            for msg_id in schedule.due(now):
                if msg_id not in cache:
                    cache[msg_id] = self._encode_stream(msg_id)
                if cache[msg_id] is not None:
                    out.append(Outgoing(link, cache[msg_id]))
        if now >= self._next_report_s:
            self._next_report_s = now + LINK_REPORT_INTERVAL_S
            out.extend(self._link_report())
        return out

    def _encode_stream(self, msg_id: int) -> object | None:
        try:
            return self.encode(msg_id)
        except (ValueError, ArithmeticError, TypeError, struct.error) as exc:
            self.stats.unsent += 1
            if self.stats.unsent == 1 or self.stats.unsent % 1000 == 0:
                log.warning("telemetry %s not sent (%d so far): %s", ON_REQUEST[msg_id], self.stats.unsent, exc)
            return None

    def _run_mission_command(self, action: DoCommand) -> None:
        """A DO command of the mission AUTO flies, as the autopilot runs it (a mission's speed is
        kept for the rest of the flight, held within the airframe's range when flown)."""
        if action.command != M.MAV_CMD_DO_CHANGE_SPEED:
            commands.run_command(self, commands.mission_args(action, (self.sysid, self.compid)))
        elif action.params[1] > 0:  # (a DoCommand carries no NaN; an infinite speed is held at the maximum)
            self.vehicle.set_speed(action.params[1])

    def _link_report(self) -> list[Outgoing]:
        counts = (self.stats.malformed, self.stats.signing_rejected)
        if counts == self._reported:
            return []
        self._reported = counts
        text = f"Link: {counts[0]} malformed, {counts[1]} refused (signing)"
        log.info(text)
        return [self.text(M.MAV_SEVERITY_WARNING, text)]


_PX4_SETPOINTS = frozenset({"SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT", "SET_ATTITUDE_TARGET"})


def _param_name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).split("\x00", 1)[0].strip()
