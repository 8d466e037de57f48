"""Asking the vehicle for telemetry streams, and measuring the rate that actually arrives.

Plain functions of a port (``carrot_mav.mavlink.port``). ``request_streams`` tries
SET_MESSAGE_INTERVAL per message (a DENIED rate is retried lower), falls back to the
legacy REQUEST_DATA_STREAM groups, then measures each stream in vehicle time; the
outcome is a ``StreamReport``.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from carrot_mav.core.errors import LinkTimeout
from carrot_mav.mavlink import encode
from carrot_mav.mavlink.commands import MAV_RESULT_UNSUPPORTED, command_long
from carrot_mav.mavlink.port import MessagePort, target_of

log = logging.getLogger("carrot_mav.mavlink.link")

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
        """A JSON-ready copy, with ``rate_hz``."""
        return {
            "requested_hz": self.requested_hz,
            "granted_hz": dict(self.granted_hz),
            "method": dict(self.method),
            "measured_hz": dict(self.measured_hz),
            "rate_hz": self.rate_hz,
        }


def request_streams(
    port: MessagePort,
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
        rate = _set_interval(port, encode.message_id(name), rate_hz, timeout_s)
        if rate is not None:
            granted[name], method[name] = rate, "interval"
    fallback = [name for name in names if name not in granted]
    streams = sorted({DATA_STREAM_OF[n] for n in fallback if n in DATA_STREAM_OF})
    for _ in range(2):  # no ACK exists for this message: say it twice
        for stream in streams:
            port.send(encode.request_data_stream(target_of(port), stream, rate_hz))
    for name in fallback:
        granted[name], method[name] = float(max(1, round(rate_hz))), "data_stream"
    report = StreamReport(
        requested_hz=rate_hz, granted_hz=granted, method=method,
        measured_hz=measure_rates(port, names, measure_s),
    )
    rate = report.rate_hz
    if rate is not None and rate < 0.9 * rate_hz:
        log.warning("vehicle grants %.1f Hz of the %.1f Hz asked: running at %.1f Hz", rate, rate_hz, rate)
    return report


def _set_interval(port: MessagePort, msg_id: int, rate_hz: float, timeout_s: float) -> float | None:
    for step in RATE_STEPS:
        rate = rate_hz * step
        try:
            ack = command_long(
                port, encode.MAV_CMD_SET_MESSAGE_INTERVAL, (msg_id, round(1e6 / rate)),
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
    port: MessagePort, names: Iterable[str], window_s: float, *, samples: int = 12
) -> dict[str, float | None]:
    """Rate of each message over at most ``window_s`` wall seconds, in vehicle time.

    Vehicle time is ``time_boot_ms`` (wall time for messages without it): messages per
    second from the second sample on (the first may still be on the old rate). An
    autopilot's scheduler ticks (ArduPlane's 50 Hz loop) make single intervals uneven, so
    the mean over the window is what the companion will actually get (losses included).
    """
    stamps: dict[str, list[float]] = {name: [] for name in names}
    deadline = port.now() + window_s
    while port.now() < deadline and any(len(s) < samples for s in stamps.values()):
        msg = port.recv(deadline - port.now())
        if msg is None or msg.get_type() not in stamps:
            continue
        t = getattr(msg, "time_boot_ms", None)
        stamps[msg.get_type()].append(port.now() if t is None else t / 1000.0)
    rates: dict[str, float | None] = {}
    for name, times in stamps.items():
        times = sorted(set(times))[1:]
        span = times[-1] - times[0] if len(times) >= 2 else 0.0
        rates[name] = (len(times) - 1) / span if span > 0 else None
    return rates
