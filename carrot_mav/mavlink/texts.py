"""The vehicle's STATUSTEXT lines as whole texts: MAVLink 2 chunks joined, recent ones kept.

A text longer than the 50 characters of one STATUSTEXT comes in chunks that share an ``id``
(non-zero), numbered by ``chunk_seq``; the last chunk is shorter than 50 characters (it holds
the NUL). PX4 sends its long texts so ("Mission rejected: Landing waypoint/pattern
required." is 52). ``TextLog`` joins them and keeps the last ``keep`` complete texts with
the time they were completed, so that a caller can ask what the vehicle said since a
moment (e.g. a refusal after a mission upload). Pure: ``now_s`` is an argument.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from carrot_mav.mavlink.decoders import StatusText

CHUNK_CHARS = 50
"""Characters in one STATUSTEXT."""


@dataclass(frozen=True, kw_only=True, slots=True)
class TimedText:
    """A complete text and when it was completed (the link's clock) [s]."""

    time_s: float
    severity: int
    text: str


class TextLog:
    """Joins chunked STATUSTEXT and keeps the latest ``keep`` complete texts."""

    def __init__(self, keep: int = 64) -> None:
        self._done: deque[TimedText] = deque(maxlen=keep)
        self._open: dict[int, list[StatusText]] = {}

    def add(self, value: StatusText, now_s: float) -> TimedText | None:
        """One received STATUSTEXT; the complete text it finishes, if any."""
        if value.chunk_id == 0:
            return self._finish(value.severity, value.text, now_s)
        parts = self._open.setdefault(value.chunk_id, [])
        if value.chunk_seq == 0:
            parts.clear()
        parts.append(value)
        if len(value.text) >= CHUNK_CHARS:
            return None
        del self._open[value.chunk_id]
        ordered = sorted(parts, key=lambda part: part.chunk_seq)
        return self._finish(value.severity, "".join(part.text for part in ordered), now_s)

    def _finish(self, severity: int, text: str, now_s: float) -> TimedText:
        done = TimedText(time_s=now_s, severity=severity, text=text)
        self._done.append(done)
        return done

    def since(self, time_s: float) -> list[TimedText]:
        """The complete texts completed at or after ``time_s``, oldest first."""
        return [t for t in self._done if t.time_s >= time_s]
