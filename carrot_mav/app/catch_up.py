"""Catching up with the telemetry: when the companion has fallen behind the vehicle, act once
on the newest position sample and pass over the older ones queued before it.

This module owns the drain of what is already queued on the link and the count (and log) of
the samples passed over; the loop that acts on the sample is carrot_mav.app.companion.
"""

from __future__ import annotations

import logging

from carrot_mav.app.flight_record import FlightRecord
from carrot_mav.app.trusted import TrustedTelemetry

log = logging.getLogger(__name__)

DRAIN_MAX = 500
"""Messages read in one go before the loop checks its clock again."""
BEHIND_WARN_S = 0.5
"""Vehicle seconds of queued position samples that one catch-up may pass over before it is
logged as a fault (WARNING). The rule: the companion acts on the newest sample and skips the
older ones; when the skipped samples span at most this long (a sample or two at a --speedup,
a scheduling hiccup) that is normal and logged at DEBUG; longer means the companion is
really behind the vehicle (a starved CPU, a radio that buffered its telemetry)."""


def newest_message(link, msg, trusted: TrustedTelemetry, record: FlightRecord):
    """Read whatever else is already queued after ``msg`` (None: nothing came, returned as is):
    if the companion has fallen behind (a starved CPU, a burst after a radio gap), the newest
    position is returned instead of every old one, and any other message in the queue (a mode
    change) is seen by ``trusted`` before the caller acts; skipped samples count in ``record``."""
    if msg is None:
        return None
    trusted.update(link)
    skipped, oldest_ms = 0, None
    for _ in range(DRAIN_MAX):
        queued = link.recv(0.0)
        if queued is None:
            break
        trusted.update(link)
        if queued.get_type() == "GLOBAL_POSITION_INT":
            if msg.get_type() == "GLOBAL_POSITION_INT":
                skipped += 1
                oldest_ms = msg.time_boot_ms if oldest_ms is None else oldest_ms
            msg = queued
        elif msg.get_type() != "GLOBAL_POSITION_INT":
            msg = queued
    if skipped:
        note_skipped(record, skipped, (msg.time_boot_ms - oldest_ms) / 1000.0)
    return msg


def note_skipped(record: FlightRecord, skipped: int, behind_s: float) -> None:
    """Count the samples one catch-up passed over; a WARNING only when they spanned more
    than ``BEHIND_WARN_S`` of vehicle time (see there), DEBUG otherwise."""
    record.skipped_samples += skipped
    level = logging.WARNING if behind_s > BEHIND_WARN_S else logging.DEBUG
    log.log(level, "behind the telemetry by %.2f s of vehicle time: %d old position sample(s) skipped "
            "(%d so far)", behind_s, skipped, record.skipped_samples)
