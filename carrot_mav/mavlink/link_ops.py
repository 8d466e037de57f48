"""Operations of the companion's link: commands with COMMAND_ACK, stream requests, modes,
home and setpoints. Mixed into ``carrot_mav.mavlink.link.Link`` and built only on its public
primitives (``send``, ``wait_for``, ``recv``, ``now``, ``target``, ``latest``), so this
module needs no mavutil. Every wait is bounded by the caller's ``timeout_s``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.errors import LinkTimeout, ProtocolError
from carrot_mav.core.geo import GeoPoint
from carrot_mav.core.mission import command_name
from carrot_mav.core.modes import arduplane_mode_name
from carrot_mav.mavlink import decoders, encode, telemetry

log = logging.getLogger("carrot_mav.mavlink.link")

MAV_RESULT_ACCEPTED = 0
MAV_RESULT_UNSUPPORTED = 3
MAV_RESULT_IN_PROGRESS = 5

DATA_STREAM_OF = {
    "GLOBAL_POSITION_INT": mavlink2.MAV_DATA_STREAM_POSITION,
    "ATTITUDE": mavlink2.MAV_DATA_STREAM_EXTRA1,
    "VFR_HUD": mavlink2.MAV_DATA_STREAM_EXTRA2,
    "SYS_STATUS": mavlink2.MAV_DATA_STREAM_EXTENDED_STATUS,
    "GPS_RAW_INT": mavlink2.MAV_DATA_STREAM_EXTENDED_STATUS,
    "MISSION_CURRENT": mavlink2.MAV_DATA_STREAM_EXTENDED_STATUS,
    "NAV_CONTROLLER_OUTPUT": mavlink2.MAV_DATA_STREAM_EXTENDED_STATUS,
}
"""Legacy REQUEST_DATA_STREAM group that carries each message (ArduPilot's grouping)."""

RATE_STEPS = (1.0, 0.8, 0.5, 0.25)
"""Fractions of the wanted rate tried in turn when the vehicle DENIES an interval."""


def message_id(name: str) -> int:
    try:
        return int(getattr(mavlink2, f"MAVLINK_MSG_ID_{name}"))
    except AttributeError:
        raise ValueError(f"unknown MAVLink message {name!r}") from None


@dataclass(frozen=True, kw_only=True, slots=True)
class StreamReport:
    """What ``request_streams`` asked for, what the vehicle granted, what arrives.

    ``method``: "interval" (SET_MESSAGE_INTERVAL accepted), "data_stream" (fallback).
    ``measured_hz`` is taken from the vehicle's ``time_boot_ms`` (None: too few samples).
    """

    requested_hz: float
    granted_hz: dict[str, float] = field(default_factory=dict)
    method: dict[str, str] = field(default_factory=dict)
    measured_hz: dict[str, float | None] = field(default_factory=dict)

    @property
    def rate_hz(self) -> float | None:
        """The rate to run at: the slowest measured stream, else the slowest granted."""
        measured = [r for r in self.measured_hz.values() if r is not None]
        if measured:
            return min(measured)
        return min(self.granted_hz.values()) if self.granted_hz else None

    def as_dict(self) -> dict[str, Any]:
        return {
            "requested_hz": self.requested_hz,
            "granted_hz": dict(self.granted_hz),
            "method": dict(self.method),
            "measured_hz": dict(self.measured_hz),
            "rate_hz": self.rate_hz,
        }


class LinkOps:
    """Commands and requests on top of ``Link``'s primitives (see carrot_mav.mavlink.link)."""

    # Provided by Link:
    latest: dict[str, Any]
    vehicle: telemetry.VehicleInfo | None
    send: Callable[[Any], None]
    recv: Callable[[float], Any]
    now: Callable[[], float]
    wait_for: Callable[[Callable[[Any], bool], float], Any]
    time_boot_ms: Callable[[], int]
    age_s: Callable[[str], float]
    target: encode.Target

    # -- commands -----------------------------------------------------------------------

    def command_long(
        self, command: int, params: tuple[float, ...] = (), *, timeout_s: float = 1.0, retries: int = 2
    ) -> decoders.CommandAck:
        """Send COMMAND_LONG and wait for its ACK, resending (confirmation + 1) on silence.

        Raises LinkTimeout after ``retries + 1`` silent tries of ``timeout_s`` each.
        """
        for attempt in range(retries + 1):
            self.send(encode.command_long(self.target, command, params, confirmation=attempt))
            ack = self._wait_ack(command, timeout_s)
            if ack is not None:
                return ack
        raise LinkTimeout(f"no COMMAND_ACK for {command_name(command)} after {retries + 1} tries")

    def command_int(
        self, msg: Any, *, timeout_s: float = 1.0, retries: int = 2
    ) -> decoders.CommandAck:
        """Send a prepared COMMAND_INT (see carrot_mav.mavlink.encode) and wait for its ACK."""
        for _ in range(retries + 1):
            self.send(msg)
            ack = self._wait_ack(msg.command, timeout_s)
            if ack is not None:
                return ack
        raise LinkTimeout(f"no COMMAND_ACK for {command_name(msg.command)} after {retries + 1} tries")

    def _wait_ack(self, command: int, timeout_s: float) -> decoders.CommandAck | None:
        deadline = self.now() + timeout_s
        while True:
            msg = self.wait_for(
                lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, deadline - self.now()
            )
            if msg is None:
                return None
            ack = decoders.decode_command_ack(msg)
            if ack.result != MAV_RESULT_IN_PROGRESS:
                return ack
            deadline = max(deadline, self.now() + timeout_s)

    def _send_maybe_wait(self, msg: Any, wait_s: float | None) -> decoders.CommandAck | None:
        if wait_s is None:
            self.send(msg)
            return None
        return self.command_int(msg, timeout_s=wait_s, retries=0)

    def set_mode(self, custom_mode: int, *, timeout_s: float = 3.0) -> decoders.CommandAck:
        """MAV_CMD_DO_SET_MODE (param1 = 1, param2 = mode); ProtocolError unless ACCEPTED.

        Up to 5 tries within ``timeout_s``. On a lossy link the command may get through while
        every ACK is lost: a heartbeat in the new mode, heard after the first try, counts as
        the ACK then (LinkTimeout only when neither came)."""
        started = self.now()
        try:
            ack = self.command_long(
                encode.MAV_CMD_DO_SET_MODE, (encode.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode),
                timeout_s=max(0.2, timeout_s / 5.0), retries=4,
            )
        except LinkTimeout:
            beat = self.latest.get("HEARTBEAT")
            if beat is None or beat.custom_mode != custom_mode or self.age_s("HEARTBEAT") > self.now() - started:
                raise
            log.info("mode %s: no ACK heard, but the heartbeat shows it", arduplane_mode_name(custom_mode))
            ack = decoders.CommandAck(command=encode.MAV_CMD_DO_SET_MODE, result=MAV_RESULT_ACCEPTED)
        if not ack.accepted:
            raise ProtocolError(
                f"DO_SET_MODE {arduplane_mode_name(custom_mode)} refused: MAV_RESULT_{ack.result_name}"
            )
        log.info("mode %s accepted", arduplane_mode_name(custom_mode))
        return ack

    # -- streams ------------------------------------------------------------------------

    def request_streams(
        self,
        rate_hz: float,
        messages: Iterable[str] = ("GLOBAL_POSITION_INT", "ATTITUDE"),
        *,
        timeout_s: float = 1.0,
        measure_s: float = 2.0,
    ) -> StreamReport:
        """Ask for ``messages`` at ``rate_hz`` and measure what arrives.

        SET_MESSAGE_INTERVAL first; a DENIED rate is retried lower (80 %, 50 %, 25 %);
        no ACK or UNSUPPORTED falls back to REQUEST_DATA_STREAM. The rate actually
        granted is measured from the vehicle's ``time_boot_ms`` for up to ``measure_s``.
        """
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        names = tuple(messages)
        granted: dict[str, float] = {}
        method: dict[str, str] = {}
        for name in names:
            rate = self._set_interval(message_id(name), rate_hz, timeout_s)
            if rate is not None:
                granted[name], method[name] = rate, "interval"
        fallback = [name for name in names if name not in granted]
        streams = sorted({DATA_STREAM_OF[n] for n in fallback if n in DATA_STREAM_OF})
        for _ in range(2):  # no ACK exists for this message: say it twice
            for stream in streams:
                self.send(encode.request_data_stream(self.target, stream, rate_hz))
        for name in fallback:
            granted[name], method[name] = float(max(1, round(rate_hz))), "data_stream"
        report = StreamReport(
            requested_hz=rate_hz, granted_hz=granted, method=method,
            measured_hz=self.measure_rates(names, measure_s),
        )
        rate = report.rate_hz
        if rate is not None and rate < 0.9 * rate_hz:
            log.warning("vehicle grants %.1f Hz of the %.1f Hz asked: running at %.1f Hz", rate, rate_hz, rate)
        return report

    def _set_interval(self, msg_id: int, rate_hz: float, timeout_s: float) -> float | None:
        for step in RATE_STEPS:
            rate = rate_hz * step
            try:
                ack = self.command_long(
                    encode.MAV_CMD_SET_MESSAGE_INTERVAL, (msg_id, round(1e6 / rate)),
                    timeout_s=timeout_s, retries=1,
                )
            except LinkTimeout:
                log.info("no answer to SET_MESSAGE_INTERVAL: falling back to REQUEST_DATA_STREAM")
                return None
            if ack.accepted:
                return rate
            if ack.result == MAV_RESULT_UNSUPPORTED:
                return None
            log.info("SET_MESSAGE_INTERVAL %d at %.1f Hz: %s", msg_id, rate, ack.result_name)
        return None

    def measure_rates(
        self, names: Iterable[str], window_s: float, *, samples: int = 12
    ) -> dict[str, float | None]:
        """Rate of each message over at most ``window_s`` wall seconds, in vehicle time
        (``time_boot_ms``; wall time for messages without it): messages per second from
        the second sample on (the first may still be on the old rate). An autopilot's
        scheduler ticks (ArduPlane's 50 Hz loop) make single intervals uneven, so the
        mean over the window is what the companion will actually get (losses included)."""
        stamps: dict[str, list[float]] = {name: [] for name in names}
        deadline = self.now() + window_s
        while self.now() < deadline and any(len(s) < samples for s in stamps.values()):
            msg = self.recv(deadline - self.now())
            if msg is None or msg.get_type() not in stamps:
                continue
            t = getattr(msg, "time_boot_ms", None)
            stamps[msg.get_type()].append(self.now() if t is None else t / 1000.0)
        rates: dict[str, float | None] = {}
        for name, times in stamps.items():
            times = sorted(set(times))[1:]
            span = times[-1] - times[0] if len(times) >= 2 else 0.0
            rates[name] = (len(times) - 1) / span if span > 0 else None
        return rates

    # -- home ---------------------------------------------------------------------------

    def read_home(self, timeout_s: float = 3.0) -> GeoPoint | None:
        """The vehicle's home: HOME_POSITION (asked with REQUEST_MESSAGE), else mission
        item 0; None when the vehicle has neither."""
        home = self.latest.get("HOME_POSITION")
        if home is not None:
            return home
        deadline = self.now() + timeout_s
        home_id = message_id("HOME_POSITION")
        try:
            ack = self.command_long(
                encode.MAV_CMD_REQUEST_MESSAGE, (home_id,), timeout_s=min(1.0, timeout_s / 3), retries=0
            )
            asked = ack.accepted
        except LinkTimeout:
            asked = True  # maybe only the ACK was lost
        if asked and "HOME_POSITION" not in self.latest:
            self.wait_for(lambda m: m.get_type() == "HOME_POSITION", min(1.0, deadline - self.now()))
        home = self.latest.get("HOME_POSITION")
        if home is not None:
            return home
        from carrot_mav.mavlink.mission_transfer import download_mission

        try:
            items = download_mission(self, timeout_s=max(0.1, deadline - self.now()))
        except (LinkTimeout, ProtocolError) as exc:
            log.info("no home: HOME_POSITION not sent and mission read failed (%s)", exc)
            return None
        if items and items[0].has_position:
            item = items[0]
            log.info("home from mission item 0 (frame %d)", item.frame)
            return GeoPoint(lat_deg=item.lat_deg, lon_deg=item.lon_deg, alt_m=item.alt_m)
        return None

    # -- setpoints (streamed: no ACK expected) ------------------------------------------

    def send_yaw_rate(self, yaw_rate_rad_s: float, alt_above_origin_m: float) -> None:
        """``yaw-rate`` profile setpoint (SET_POSITION_TARGET_LOCAL_NED, frame 1, 0x5FB)."""
        self.send(encode.yaw_rate_setpoint(
            self.target, time_boot_ms=self.time_boot_ms(), yaw_rate_rad_s=yaw_rate_rad_s,
            alt_above_origin_m=alt_above_origin_m,
        ))

    def send_bank(self, roll_rad: float, yaw_rad: float) -> None:
        """``attitude`` profile setpoint (SET_ATTITUDE_TARGET, mask 0xC6, roll only)."""
        self.send(encode.attitude_setpoint(
            self.target, time_boot_ms=self.time_boot_ms(), roll_rad=roll_rad, yaw_rad=yaw_rad
        ))

    def send_altitude(self, alt_m: float, *, frame: int = encode.FRAME_GLOBAL_RELATIVE_ALT_INT) -> None:
        """Altitude target through SET_POSITION_TARGET_GLOBAL_INT (ArduPlane reads only it)."""
        self.send(encode.altitude_setpoint(self.target, time_boot_ms=self.time_boot_ms(), alt_m=alt_m, frame=frame))

    def change_altitude(
        self, alt_m: float, *, frame: int = encode.FRAME_GLOBAL_RELATIVE_ALT_INT, wait_s: float | None = None
    ) -> decoders.CommandAck | None:
        """MAV_CMD_GUIDED_CHANGE_ALTITUDE; with ``wait_s`` waits for (and returns) the ACK."""
        return self._send_maybe_wait(encode.change_altitude_command(self.target, alt_m, frame=frame), wait_s)

    def change_speed(self, airspeed_m_s: float, *, wait_s: float | None = None) -> decoders.CommandAck | None:
        """MAV_CMD_GUIDED_CHANGE_SPEED (airspeed)."""
        return self._send_maybe_wait(encode.change_speed_command(self.target, airspeed_m_s), wait_s)

    def change_heading(
        self, course_rad: float, max_lateral_accel_m_s2: float, *, wait_s: float | None = None
    ) -> decoders.CommandAck | None:
        """``heading`` profile: MAV_CMD_GUIDED_CHANGE_HEADING (course over ground)."""
        return self._send_maybe_wait(
            encode.change_heading_command(self.target, course_rad, max_lateral_accel_m_s2), wait_s
        )
