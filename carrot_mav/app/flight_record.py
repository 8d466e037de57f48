"""What a companion flight measured and how it is reported: the per-step record, the flight
log's row for a step, the status line, and the summary (DESIGN.md keys plus the companion's
own: profile, pauses, skipped samples, link counters).

Pure bookkeeping: the caller (carrot_mav.app.companion) passes in the clock readings and
the link's state; nothing here reads the link.
"""

from __future__ import annotations

import math
import resource
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from carrot_mav.app.profiles import SentCommand
from carrot_mav.core.follower import Sample, StepOutput
from carrot_mav.core.legs import Leg
from carrot_mav.core.metrics import distance_to_path, planned_shapes, tracking_summary
from carrot_mav.files.flightlog import leg_columns

_NO_METRICS = {"final_xtrack_m": None, "xtrack_rms_m": None, "xtrack_max_m": None, "path_rms_m": None,
               "path_max_m": None}


@dataclass
class FlightRecord:
    """What the loop measured, for the summary (times in vehicle seconds, walls in link seconds)."""

    xtrack_m: list[float] = field(default_factory=list)
    north_m: list[float] = field(default_factory=list)
    east_m: list[float] = field(default_factory=list)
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
        self.xtrack_m.append(xtrack_m)
        self.north_m.append(sample.position.north_m)
        self.east_m.append(sample.position.east_m)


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


def flight_summary(record: FlightRecord, legs: Sequence[Leg], sequencer, *, profile: str,
                   log_csv: str | None, setpoints_sent: int, mission_resyncs: int,
                   link_stats: dict) -> dict:
    """The flight's summary; ``legs`` are the planned legs from where following started
    (empty when it never started), ``sequencer`` the follower's (None likewise)."""
    rec, seq = record, sequencer
    xtrack = np.asarray(rec.xtrack_m, dtype=float)
    path = distance_to_path(np.asarray(rec.north_m), np.asarray(rec.east_m), planned_shapes(list(legs)))
    metrics = tracking_summary(xtrack, path) if xtrack.size else dict(_NO_METRICS)
    metrics.pop("capture_step", None)
    return {
        "completed": bool(seq.complete) if seq else False,
        "legs_total": len(legs),
        "legs_completed": seq.legs_completed if seq else 0,
        "flight_time_s": (rec.last_time_s - rec.first_time_s) if rec.first_time_s is not None else 0.0,
        **metrics,
        "waypoints_reached": list(seq.reached) if seq else [],
        "jump_capped": bool(seq.capped) if seq else False,
        "profile": profile,
        "log_csv": log_csv,
        "paused_s": round(rec.paused_s, 3),
        "skipped_samples": rec.skipped_samples,
        "wall_time_s": (rec.last_wall_s - rec.first_wall_s) if rec.first_wall_s is not None else 0.0,
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
        "stop_reason": rec.stop_reason,
        "setpoints_sent": setpoints_sent,
        "mission_resyncs": mission_resyncs,
        "link": link_stats,
        "notes": list(seq.notes) if seq else [],
    }
