"""What a companion flight measured and how it is reported: the per-step record, the flight
log's row for a step, the status line, and the summary (DESIGN.md keys plus the companion's
own: profile, pauses, skipped samples, link counters).

The record is flat in memory whatever the flight's length: running sums and maxima
(carrot_mav.core.flight_metrics), and the summary lists at most ``SUMMARY_LIST_MAX`` waypoints
and notes (with their full counts).

Pure bookkeeping: the caller (carrot_mav.app.companion) passes in the clock readings and
the link's state; nothing here reads the link.
"""

from __future__ import annotations

import math
import resource
from dataclasses import dataclass, field
from typing import Any

from carrot_mav.app.profiles import SentCommand
from carrot_mav.core.flight_metrics import PlanOutline, RunningTracking, bounded
from carrot_mav.core.follower import Sample, StepOutput
from carrot_mav.core.strong_wind import WindRecord
from carrot_mav.files.flightlog import leg_columns


@dataclass
class FlightRecord:
    """What the loop measured, for the summary (times in vehicle seconds, walls in link seconds);
    ``tracking`` is replaced, with the planned path's shapes, when following starts."""

    tracking: RunningTracking = field(default_factory=lambda: RunningTracking(()))
    first_time_s: float | None = None
    last_time_s: float | None = None
    first_wall_s: float | None = None
    last_wall_s: float | None = None
    paused_s: float = 0.0
    skipped_samples: int = 0
    stop_reason: str = ""

    def add(self, sample: Sample, xtrack_m: float, wall_s: float) -> None:
        """One control step: its time, the cross-track error to the active leg and the position."""
        if self.first_time_s is None:
            self.first_time_s = sample.time_s
            self.first_wall_s = wall_s
        self.last_time_s = sample.time_s
        self.last_wall_s = wall_s
        self.tracking.add(xtrack_m, sample.position.north_m, sample.position.east_m)


def log_row(sample: Sample, out: StepOutput, sent: SentCommand, position: Any, *, mode: str,
            profile: str) -> dict:
    """The flight log's row for one step (carrot_mav.files.flightlog): ``sent`` is the
    profile's command, ``position`` the GLOBAL_POSITION_INT value the sample came from."""
    g = out.guidance
    return {
        "time_s": sample.time_s, "lat_deg": position.lat_deg, "lon_deg": position.lon_deg, "alt_m": sample.alt_m,
        "north_m": sample.position.north_m, "east_m": sample.position.east_m,
        "course_deg": math.degrees(sample.course_rad) % 360.0, "ground_speed_m_s": sample.ground_speed_m_s,
        "yaw_rate_cmd_rad_s": sent.yaw_rate_rad_s,
        "bank_cmd_deg": None if sent.bank_rad is None else math.degrees(sent.bank_rad),
        "lateral_accel_m_s2": g.lateral_accel_m_s2, "xtrack_m": g.xtrack_m, "along_track_m": g.along_track_m,
        "leg": out.leg.index, "item_seq": out.leg.item_seq, "vtp_north_m": g.vtp.north_m,
        "vtp_east_m": g.vtp.east_m, "mode": mode, "profile": profile, **leg_columns(out.leg),
    }


def status_text(out: StepOutput, legs_completed: int, to_go_m: float, *, mode: str, profile: str) -> str:
    """The one-line progress report: the active leg, legs done, distance to its end [m],
    cross-track error [m], the vehicle's mode and the output profile."""
    return (f"leg {out.leg.index + 1} ({out.leg.kind}, item {out.leg.item_seq}) "
            f"done {legs_completed}  to go {to_go_m:6.0f} m  xtrack {out.guidance.xtrack_m:+7.1f} m  "
            f"{mode}  {profile}")


def flight_summary(record: FlightRecord, outline: PlanOutline | None, sequencer, *, profile: str,
                   log_csv: str | None, setpoints_sent: int, mission_resyncs: int,
                   link_stats: dict, wind: dict | None = None) -> dict:
    """The flight's summary; ``outline`` is the planned path from where following started
    (None when it never started), ``sequencer`` the follower's (None likewise), ``wind``
    the follower's wind keys (``Follower.wind_summary``; none known when None)."""
    rec, seq = record, sequencer
    reached, reached_count = bounded(seq.reached if seq else [])
    notes, notes_count = bounded(seq.notes if seq else [])
    return {
        "completed": bool(seq.complete) if seq else False,
        "legs_total": outline.legs_total if outline else 0,
        "legs_total_bounded": bool(outline.bounded) if outline else False,
        "legs_completed": seq.legs_completed if seq else 0,
        "flight_time_s": _span_s(rec.first_time_s, rec.last_time_s),
        **rec.tracking.summary(),
        "waypoints_reached": reached,
        "waypoints_reached_count": reached_count,
        "waypoints_missed": bounded(seq.missed)[0] if seq else [],
        **(wind if wind is not None else WindRecord().summary()),
        "jump_capped": bool(seq.capped) if seq else False,
        "profile": profile,
        "log_csv": log_csv,
        "paused_s": round(rec.paused_s, 3),
        "skipped_samples": rec.skipped_samples,
        "wall_time_s": _span_s(rec.first_wall_s, rec.last_wall_s),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
        "stop_reason": rec.stop_reason,
        "setpoints_sent": setpoints_sent,
        "mission_resyncs": mission_resyncs,
        "link": link_stats,
        "notes": notes,
        "notes_count": notes_count,
    }


def _span_s(first_s: float | None, last_s: float | None) -> float:
    """``last_s - first_s`` [s] (both are set at the first sample), 0 before any sample."""
    return last_s - first_s if first_s is not None and last_s is not None else 0.0
