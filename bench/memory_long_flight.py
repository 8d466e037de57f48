"""Memory over a long flight: the companion's per-step path (plausibility gate, follower,
flight record) driven offline, in simulated time, on a DO_JUMP-forever square.

Offline, not against the fake vehicle: the positions are those of an aircraft flying the
square at 22 m/s (synthetic, no UDP), fed at 20 Hz through the same objects the companion
uses each step (TrustedTelemetry, Follower, FlightRecord) and the summary at the end.
Prints RSS after 1 simulated minute and at the end (default 10 hours = 720,000 steps).

    python bench/memory_long_flight.py [--hours 10]
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import time

from carrot_mav.app.flight_record import FlightRecord, flight_summary
from carrot_mav.app.trusted import TrustedTelemetry
from carrot_mav.core.flight_metrics import RunningTracking, plan_outline
from carrot_mav.core.follower import Follower
from carrot_mav.core.geo import GeoPoint, ne_to_geodetic
from carrot_mav.files.config import law_choice, load_config
from carrot_mav.files.mission_files import loads_mission
from carrot_mav.mavlink.decoders import Position

ORIGIN = GeoPoint(lat_deg=-35.363261, lon_deg=149.165230, alt_m=584.0)
SQUARE = """origin: {lat_deg: -35.363261, lon_deg: 149.165230, alt_m: 584.0}
items:
  - {command: NAV_WAYPOINT, north_m: 400.0, east_m: 0.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 400.0, east_m: 400.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 400.0, alt_m: 100.0}
  - {command: NAV_WAYPOINT, north_m: 0.0, east_m: 0.0, alt_m: 100.0}
  - {command: DO_JUMP, target: 1, repeat: -1}
"""
CORNERS = [(0.0, 0.0), (400.0, 0.0), (400.0, 400.0), (0.0, 400.0)]


class Link:
    """What TrustedTelemetry reads: ``latest`` and ``now()`` (wall = simulated time here)."""

    def __init__(self) -> None:
        self.latest: dict = {}
        self.t = 0.0

    def now(self) -> float:
        return self.t


def rss_mb() -> float:
    with open("/proc/self/statm", encoding="ascii") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def where(t_s: float, speed_m_s: float = 22.0) -> tuple[float, float, float]:
    """(north, east, course) of an aircraft flying the square at ``speed_m_s``."""
    s = (t_s * speed_m_s) % 1600.0
    i, d = int(s // 400.0), s % 400.0
    (n0, e0), (n1, e1) = CORNERS[i], CORNERS[(i + 1) % 4]
    course = math.atan2(e1 - e0, n1 - n0)
    return n0 + (n1 - n0) * d / 400.0, e0 + (e1 - e0) * d / 400.0, course


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=10.0)
    args = parser.parse_args()
    config = load_config(None, {"sequencer": {"max_jump_repeats": None}})
    mission, choice = loads_mission(SQUARE, "square.yaml"), law_choice(config)
    link, trusted = Link(), TrustedTelemetry(config.plausibility_limits, stale_s=1.0)
    record, follower, outline = FlightRecord(), None, None
    steps, dt, report = int(args.hours * 3600 * 20), 0.05, {}
    started = time.perf_counter()
    for k in range(steps):
        link.t = k * dt
        north, east, course = where(link.t)
        lat, lon = ne_to_geodetic(north, east, ORIGIN)
        link.latest["GLOBAL_POSITION_INT"] = Position(
            lat_deg=float(lat), lon_deg=float(lon), alt_amsl_m=684.0, rel_alt_m=100.0,
            vn_m_s=22.0 * math.cos(course), ve_m_s=22.0 * math.sin(course), vd_m_s=0.0, heading_rad=course,
            time_boot_s=10.0 + link.t)
        if not trusted.update(link):
            continue
        sample = trusted.sample(ORIGIN, link.t, 1.0)
        if follower is None:
            follower = Follower(mission, ORIGIN, choice, start=sample.position, start_alt_m=sample.alt_m)
            outline = plan_outline(mission, ORIGIN, choice.settings, sample.position, sample.alt_m)
            record.tracking = RunningTracking(outline.shapes)
        out = follower.step(sample)
        record.add(sample, out.guidance.xtrack_m, link.t)
        if k == 60 * 20:
            report["rss_mb_at_1_min"] = round(rss_mb(), 1)
    summary = flight_summary(record, outline, follower.sequencer, profile="-", log_csv=None, setpoints_sent=0,
                             mission_resyncs=0, link_stats={})
    report.update(rss_mb_at_end=round(rss_mb(), 1), simulated_h=args.hours, steps=steps,
                  legs_completed=summary["legs_completed"], summary_bytes=len(json.dumps(summary)),
                  wall_s=round(time.perf_counter() - started, 1), mode="offline, in-process (no fake vehicle)")
    print(json.dumps(report))


if __name__ == "__main__":
    main()
