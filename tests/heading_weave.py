"""Counting the weave of a flown leg: zero crossings of the cross-track error and the peaks
between them (AUTOPILOTS.md measured a real ArduPlane under MAV_CMD_GUIDED_CHANGE_HEADING
at 124 -> -33 -> +11 -> -4 m, a crossing every ~8.6 s)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

BAND_M = 1.0
"""A crossing counts once the error is past this on the other side [m] (noise is not a weave)."""


@dataclass(frozen=True, kw_only=True, slots=True)
class Weave:
    """crossing_times_s: when the error changed side [s]; peaks_m: the largest error before
    the first crossing, then between crossings, then after the last [m]."""

    crossing_times_s: tuple[float, ...]
    peaks_m: tuple[float, ...]

    @property
    def crossings(self) -> int:
        """How many times the error changed side."""
        return len(self.crossing_times_s)


def weave(times_s: Sequence[float], xtrack_m: Sequence[float], band_m: float = BAND_M) -> Weave:
    """The zero crossings (with a ``band_m`` hysteresis) and peaks of one leg's cross-track."""
    side, peak = 0, 0.0
    crossings: list[float] = []
    peaks: list[float] = []
    for t, e in zip(times_s, xtrack_m):
        now = 1 if e > band_m else -1 if e < -band_m else 0
        if now and side and now != side:
            crossings.append(float(t))
            peaks.append(peak)
            peak = 0.0
        if abs(e) > abs(peak):
            peak = float(e)
        side = now or side
    peaks.append(peak)
    return Weave(crossing_times_s=tuple(crossings), peaks_m=tuple(peaks))
