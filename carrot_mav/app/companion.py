"""The companion loop: a mission in, carrot chasing over MAVLink, safe hand-over.

States: connecting -> waiting for position -> (uploading) -> waiting for guided ->
following <-> paused (the pilot took another mode, or telemetry went stale) -> complete.
On each new GLOBAL_POSITION_INT the follower steps (sequencer + law) and the output
profile sends the command. Safety rules (DESIGN.md):
- a command is only computed from a position sample that has just arrived, so nothing
  is sent from telemetry older than the stale timeout (a silent vehicle gets silence);
- nothing is sent unless the vehicle's last heartbeat says GUIDED; the companion asks for
  heartbeats at the control rate so that a pilot's mode change stops it within a period;
- every wait is bounded; SIGINT/SIGTERM stop the sending and optionally hand back a mode.
Time for the law comes from the vehicle's time_boot_ms; staleness is judged on the wall clock.

A vehicle restart (its time_boot_ms starts again, ``link.reboot_count``) is not a pilot's
decision: the companion keeps its own time going, asks for its streams again, re-syncs the
mission (``FlyOptions.resync``: "upload" = it uploaded the mission, so it uploads it again if
the vehicle came back without it; "check" = it flies the vehicle's own mission, so it only
warns if that changed; "none"), takes GUIDED again if ``take_control``, and follows on. A
restarted vehicle's first heartbeat, in its boot mode, may come before the telemetry that
shows the restart, so a lost GUIDED ends the flight only after ``MODE_LOSS_GRACE_S`` with no
restart seen (setpoints stop at once either way).
"""

from __future__ import annotations

import logging
import math
import resource
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from carrot_mav.mavlink import telemetry
from carrot_mav.files.config import Config, law_choice
from carrot_mav.core.errors import CarrotMavError, LinkTimeout
from carrot_mav.files.flightlog import FlightLogWriter, leg_columns
from carrot_mav.core.follower import Follower, Sample
from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.metrics import distance_to_path, planned_shapes, tracking_summary
from carrot_mav.core.mission import Mission
from carrot_mav.core.modes import arduplane_mode_name
from carrot_mav.mavlink.mission_transfer import resync_mission
from carrot_mav.app.profiles import ProfileSender, resolve_profile
from carrot_mav.core.legs import plan_legs

log = logging.getLogger(__name__)

GUIDED = 15
HAND_BACK_MODES = {"loiter": 12, "rtl": 11}
_DRAIN_MAX = 500  # messages read in one go before the loop checks its clock again
_AIRSPEED_STALE_S = 5.0  # VFR_HUD streams at 1 Hz by default; airspeed changes slowly
BEHIND_WARN_S = 0.5
"""Vehicle seconds of queued position samples that one catch-up may pass over before it is
logged as a fault (WARNING). The rule: the companion acts on the newest sample and skips the
older ones; when the skipped samples span at most this long (a sample or two at a --speedup,
a scheduling hiccup) that is normal and logged at DEBUG; longer means the companion is
really behind the vehicle (a starved CPU, a radio that buffered its telemetry)."""
MODE_LOSS_GRACE_S = 2.0
"""Wall seconds a lost GUIDED waits for a vehicle restart to explain it before the flight ends."""
RESYNC_TIMEOUT_S = 30.0
RESYNC_MODES = ("none", "upload", "check")  # see carrot_mav.mavlink.mission_transfer.resync_mission


@dataclass(frozen=True, kw_only=True)
class FlyOptions:
    """How to fly: see ``carrot-mav fly --help`` for each."""

    output: str = "auto"
    take_control: bool = False
    exit_on_complete: bool = False
    on_exit: str = "none"
    resume_after_pilot: bool = False
    max_flight_s: float | None = None
    wait_guided_s: float = 600.0
    out_dir: Path | None = None
    status_line: bool = False
    resync: str = "none"

    def __post_init__(self) -> None:
        if self.resync not in RESYNC_MODES:
            raise ValueError(f"resync must be one of {RESYNC_MODES}, got {self.resync!r}")


@dataclass
class FlightRecord:
    """What the loop measured, for the summary."""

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


ARDUPILOT_TURN_EFFICIENCY = 0.74
"""Achieved / ideal turn rate of a real ArduPlane at a held bank (AUTOPILOTS.md)."""


def planning_choice(config: Config, vehicle: telemetry.VehicleInfo):
    """The law as configured, planning its turns with the acceleration the airframe can
    really give: g tan(bank limit) x the turn efficiency (the bank command itself still
    goes up to the bank limit; the turn-rate loop trims it to the rate asked for)."""
    choice = law_choice(config)
    efficiency = config.companion.planning_turn_efficiency
    if efficiency is None:
        efficiency = ARDUPILOT_TURN_EFFICIENCY if vehicle.autopilot is telemetry.AutopilotKind.ARDUPILOT else 1.0
    if efficiency >= 1.0:
        return choice
    bank = math.atan(efficiency * math.tan(choice.gains.bank_limit_rad))
    log.info("planning turns at %.0f %% turn efficiency: %.1f deg of ideal bank", efficiency * 100,
             math.degrees(bank))
    return replace(choice, gains=replace(choice.gains, bank_limit_rad=bank),
                   settings=replace(choice.settings, bank_limit_rad=bank),
                   l1=replace(choice.l1, bank_limit_rad=bank))


class Companion:
    """One flight over an open ``Link`` (see carrot_mav.mavlink.link)."""

    def __init__(self, link, mission: Mission, config: Config, options: FlyOptions) -> None:
        self.link = link
        self.mission = mission
        self.config = config
        self.options = options
        self.state = "connecting"
        self.record = FlightRecord()
        self.follower: Follower | None = None
        self.choice = law_choice(config)  # replaced in prepare() once the autopilot is known
        self.origin: GeoPoint | None = None
        self.profile = ""
        self.sender: ProfileSender | None = None
        self.log_csv: Path | None = None
        self._start: PointNE | None = None
        self._start_alt = 0.0
        self._paused_since: float | None = None
        self._last_sample_boot_s = -math.inf
        self._time_offset_s = 0.0  # added to the vehicle's boot time: grows at each restart
        self._reboots_seen = 0
        self._mode_lost_since: float | None = None
        self.resyncs = 0
        self._last_status = -math.inf

    # -- set-up -------------------------------------------------------------------------

    def prepare(self, vehicle: telemetry.VehicleInfo) -> None:
        """Pick the profile, ask for the streams, find the origin."""
        self.profile, why = resolve_profile(self.options.output, vehicle)
        log.info("output profile %s: %s", self.profile, why)
        self.choice = planning_choice(self.config, vehicle)
        gains = self.config.gains
        self.sender = ProfileSender(self.profile, self.link, bank_limit_rad=gains.bank_limit_rad,
                                    accel_limit_m_s2=gains.accel_limit_m_s2,
                                    turn_rate_gain=self.config.companion.turn_rate_gain,
                                    trim_limit=self.config.companion.turn_trim_limit)
        self._request_streams()
        self.state = "waiting for position"
        self._wait(lambda: self.link.position is not None, self.config.companion.heartbeat_timeout_s,
                   "no GLOBAL_POSITION_INT from the vehicle")
        home = self.link.read_home(timeout_s=3.0)
        if home is None:
            item0 = self.mission.home
            if item0 is not None and item0.has_position:
                home = GeoPoint(lat_deg=item0.lat_deg, lon_deg=item0.lon_deg, alt_m=item0.alt_m)
                log.info("origin: the mission's home (the vehicle reported none)")
            else:
                pos = self.link.position
                home = GeoPoint(lat_deg=pos.lat_deg, lon_deg=pos.lon_deg, alt_m=pos.alt_amsl_m - pos.rel_alt_m)
                log.info("origin: where the vehicle is now (no home known)")
        else:
            log.info("origin: the vehicle's home")
        self.origin = home
        log.info("origin %.7f, %.7f, %.1f m AMSL", home.lat_deg, home.lon_deg, home.alt_m)

    def _request_streams(self) -> None:
        rate = self.config.companion.rate_hz
        report = self.link.request_streams(rate)
        log.info("streams: %s", report.as_dict() if hasattr(report, "as_dict") else report)
        self.link.request_streams(rate, ("HEARTBEAT",), measure_s=0.0)

    def _wait(self, ready, timeout_s: float, what: str) -> None:
        deadline = self.link.now() + timeout_s
        while not ready():
            if self.link.now() >= deadline:
                raise LinkTimeout(f"{what} within {timeout_s:g} s")
            self.link.recv(min(0.2, max(0.0, deadline - self.link.now())))

    def _mode(self) -> int | None:
        beat = self.link.heartbeat
        return None if beat is None else beat.custom_mode

    def wait_guided(self) -> None:
        """Ask for GUIDED when ``take_control``, then wait (bounded) until the vehicle reports it."""
        self.state = "waiting for guided"
        if self.options.take_control and self._mode() != GUIDED:
            self.link.set_mode(GUIDED)
        log.info("waiting for GUIDED (now %s)", arduplane_mode_name(self._mode() or 0))
        self._wait(lambda: self._mode() == GUIDED, self.options.wait_guided_s, "the vehicle did not enter GUIDED")

    # -- the loop -----------------------------------------------------------------------

    def follow(self, csv_path: Path | None) -> None:
        """The control loop: one step per new position sample while GUIDED and the telemetry is
        fresh, until the mission completes (with ``exit_on_complete``), the time limit, or the
        pilot takes over; rows go to ``csv_path`` when given."""
        self.state = "following"
        writer = FlightLogWriter(csv_path) if csv_path is not None else None
        self.log_csv = csv_path
        deadline = None if self.options.max_flight_s is None else self.link.now() + self.options.max_flight_s
        stale_s = self.config.companion.stale_timeout_s
        try:
            while True:
                if deadline is not None and self.link.now() >= deadline:
                    self.record.stop_reason = "time limit"
                    return
                msg = self._newest(self.link.recv(0.05))
                self._watch_reboot()
                if self.link.age_s("GLOBAL_POSITION_INT") > stale_s or self.link.vehicle_lost:
                    self._pause("telemetry stale")
                    continue
                mode = self._mode()  # None: not known since a restart
                if mode != GUIDED:
                    resumable = self._pause("pilot took another mode")
                    if mode is not None and not resumable and self._mode_lost_for() >= MODE_LOSS_GRACE_S:
                        self.record.stop_reason = "pilot took control"
                        return
                    continue
                if self._mode_lost_since is not None:  # GUIDED is back, but no restart explained its loss
                    self.record.stop_reason = "pilot took control"
                    return
                if msg is None or msg.get_type() != "GLOBAL_POSITION_INT":
                    continue
                if self._step(writer) and self.options.exit_on_complete:
                    self.record.stop_reason = "complete"
                    return
        finally:
            self._resume_bookkeeping()
            if writer is not None:
                writer.close()

    def _newest(self, msg):
        """Read whatever else is already queued: if the companion has fallen behind (a
        starved CPU, a burst after a radio gap), act once on the newest position instead of
        on every old one, and see any mode change in the queue before acting."""
        if msg is None:
            return None
        skipped, oldest_ms = 0, None
        for _ in range(_DRAIN_MAX):
            queued = self.link.recv(0.0)
            if queued is None:
                break
            if queued.get_type() == "GLOBAL_POSITION_INT":
                if msg.get_type() == "GLOBAL_POSITION_INT":
                    skipped += 1
                    oldest_ms = msg.time_boot_ms if oldest_ms is None else oldest_ms
                msg = queued
            elif msg.get_type() != "GLOBAL_POSITION_INT":
                msg = queued
        if skipped:
            self._note_skipped(skipped, (msg.time_boot_ms - oldest_ms) / 1000.0)
        return msg

    def _note_skipped(self, skipped: int, behind_s: float) -> None:
        """Count the samples one catch-up passed over; a WARNING only when they spanned more
        than ``BEHIND_WARN_S`` of vehicle time (see there), DEBUG otherwise."""
        self.record.skipped_samples += skipped
        level = logging.WARNING if behind_s > BEHIND_WARN_S else logging.DEBUG
        log.log(level, "behind the telemetry by %.2f s of vehicle time: %d old position sample(s) skipped "
                "(%d so far)", behind_s, skipped, self.record.skipped_samples)

    def _pause(self, why: str) -> bool:
        """Enter or stay paused; False when the pause ends the flight (no resume allowed)."""
        if self._paused_since is None:
            self._paused_since = self.link.now()
            self.state = f"paused ({why})"
            log.warning("paused: %s", why)
        return why == "telemetry stale" or self.options.resume_after_pilot or self.follower is None

    def _resume_bookkeeping(self) -> None:
        if self._paused_since is not None:
            self.record.paused_s += self.link.now() - self._paused_since
            self._paused_since = None
            self.state = "following"

    def _mode_lost_for(self) -> float:
        now = self.link.now()
        if self._mode_lost_since is None:
            self._mode_lost_since = now
        return now - self._mode_lost_since

    def _watch_reboot(self) -> None:
        if self.link.reboot_count == self._reboots_seen:
            return
        self._reboots_seen = self.link.reboot_count
        self._mode_lost_since = None  # the restart, not a pilot, changed the mode
        if math.isfinite(self._last_sample_boot_s):
            self._time_offset_s = self._last_sample_boot_s  # the vehicle's clock starts again; ours goes on
        log.warning("the vehicle restarted: asking for the streams again")
        if self.sender is not None:
            self.sender.forget()
        self._request_streams()
        self._resync_mission()
        if self.options.take_control and self._mode() != GUIDED:
            try:
                self.link.set_mode(GUIDED)
                self._wait(lambda: self._mode() == GUIDED, 3.0, "the vehicle did not report GUIDED")
            except CarrotMavError as exc:
                log.warning("could not take control again after the restart: %s", exc)

    def _resync_mission(self) -> None:
        vehicle = self.link.vehicle
        keeps_home = vehicle is not None and vehicle.keeps_own_home
        if resync_mission(self.link, self.mission.items, self.options.resync, keeps_home=keeps_home,
                          timeout_s=RESYNC_TIMEOUT_S):
            self.resyncs += 1

    def _sample(self) -> Sample:
        pos = self.link.position
        north, east = geodetic_to_ne(pos.lat_deg, pos.lon_deg, self.origin)
        att = self.link.attitude
        fresh_att = att is not None and self.link.age_s("ATTITUDE") <= self.config.companion.stale_timeout_s
        heading = att.yaw_rad if fresh_att else (pos.heading_rad if pos.heading_rad is not None else pos.course_rad)
        hud = self.link.latest.get("VFR_HUD")
        fresh_hud = hud is not None and hud.airspeed_m_s > 1.0 and self.link.age_s("VFR_HUD") <= _AIRSPEED_STALE_S
        airspeed = hud.airspeed_m_s if fresh_hud else None
        return Sample(time_s=pos.time_boot_s + self._time_offset_s,
                      position=PointNE(north_m=float(north), east_m=float(east)), alt_m=pos.rel_alt_m, course_rad=pos.course_rad, ground_speed_m_s=pos.ground_speed_m_s,
                      heading_rad=heading, airspeed_m_s=airspeed,
                      roll_rad=att.roll_rad if fresh_att else None)

    def _step(self, writer: FlightLogWriter | None) -> bool:
        sample = self._sample()
        if sample.time_s <= self._last_sample_boot_s:
            return False  # a duplicate or reordered packet: nothing new to act on
        self._last_sample_boot_s = sample.time_s
        self._resume_bookkeeping()
        if self.follower is None:
            self._start, self._start_alt = sample.position, sample.alt_m
            self.follower = Follower(self.mission, self.origin, self.choice,
                                     start=sample.position, start_alt_m=sample.alt_m)
            log.info("following from (%.1f, %.1f) m", sample.position.north_m, sample.position.east_m)
        out = self.follower.step(sample)
        sent = self.sender.send(sample, out)
        self._record(sample, out, sent, writer)
        return out.complete

    def _record(self, sample: Sample, out, sent, writer: FlightLogWriter | None) -> None:
        rec = self.record
        if rec.first_time_s is None:
            rec.first_time_s = sample.time_s
            rec.first_wall_s = self.link.now()
        rec.last_time_s = sample.time_s
        rec.last_wall_s = self.link.now()
        rec.xtrack_m.append(out.guidance.xtrack_m)
        rec.north_m.append(sample.position.north_m)
        rec.east_m.append(sample.position.east_m)
        if writer is not None:
            pos = self.link.position
            g = out.guidance
            writer.write({
                "time_s": sample.time_s, "lat_deg": pos.lat_deg, "lon_deg": pos.lon_deg, "alt_m": sample.alt_m,
                "north_m": sample.position.north_m, "east_m": sample.position.east_m,
                "course_deg": math.degrees(sample.course_rad) % 360.0, "ground_speed_m_s": sample.ground_speed_m_s,
                "yaw_rate_cmd_rad_s": sent.yaw_rate_rad_s,
                "bank_cmd_deg": None if sent.bank_rad is None else math.degrees(sent.bank_rad),
                "lateral_accel_m_s2": g.lateral_accel_m_s2, "xtrack_m": g.xtrack_m, "along_track_m": g.along_track_m,
                "leg": out.leg.index, "item_seq": out.leg.item_seq, "vtp_north_m": g.vtp.north_m,
                "vtp_east_m": g.vtp.east_m, "mode": arduplane_mode_name(self._mode() or 0),
                "profile": self.profile, **leg_columns(out.leg),
            })
        self._status(out)

    def _status(self, out) -> None:
        now = self.link.now()
        if now - self._last_status < (0.5 if self.options.status_line else 10.0):
            return
        self._last_status = now
        seq = self.follower.sequencer
        end = out.leg.end_point
        pos = self.link.position
        north, east = geodetic_to_ne(pos.lat_deg, pos.lon_deg, self.origin)
        to_go = math.hypot(end.north_m - north, end.east_m - east)
        text = (f"leg {out.leg.index + 1} ({out.leg.kind}, item {out.leg.item_seq}) "
                f"done {seq.legs_completed}  to go {to_go:6.0f} m  xtrack {out.guidance.xtrack_m:+7.1f} m  "
                f"{arduplane_mode_name(self._mode() or 0)}  {self.profile}")
        if self.options.status_line:
            sys.stderr.write("\r" + text[:110].ljust(110))
            sys.stderr.flush()
        else:
            log.info("%s", text)

    # -- the end ------------------------------------------------------------------------

    def hand_back(self) -> None:
        """Switch the vehicle to the ``on_exit`` mode (none: leave it as it is); a refusal is logged."""
        mode = HAND_BACK_MODES.get(self.options.on_exit)
        if mode is None:
            return
        try:
            self.link.set_mode(mode)
        except CarrotMavError as exc:
            log.warning("could not hand back %s: %s", self.options.on_exit, exc)

    def summary(self) -> dict:
        """The flight's summary (DESIGN.md keys, plus profile, pauses, skipped samples, link counters)."""
        seq = self.follower.sequencer if self.follower is not None else None
        rec = self.record
        legs = []
        if self.origin is not None and self._start is not None:
            legs = list(plan_legs(self.mission, self.origin, self.choice.settings, self._start,
                                  self._start_alt).legs)
        xtrack = np.asarray(rec.xtrack_m, dtype=float)
        path = distance_to_path(np.asarray(rec.north_m), np.asarray(rec.east_m), planned_shapes(legs))
        metrics = tracking_summary(xtrack, path) if xtrack.size else {
            "final_xtrack_m": None, "xtrack_rms_m": None, "xtrack_max_m": None, "path_rms_m": None,
            "path_max_m": None}
        metrics.pop("capture_step", None)
        return {
            "completed": bool(seq.complete) if seq else False,
            "legs_total": len(legs),
            "legs_completed": seq.legs_completed if seq else 0,
            "flight_time_s": (rec.last_time_s - rec.first_time_s) if rec.first_time_s is not None else 0.0,
            **metrics,
            "waypoints_reached": list(seq.reached) if seq else [],
            "jump_capped": bool(seq.capped) if seq else False,
            "profile": self.profile,
            "log_csv": str(self.log_csv) if self.log_csv else None,
            "paused_s": round(rec.paused_s, 3),
            "skipped_samples": rec.skipped_samples,
            "wall_time_s": (rec.last_wall_s - rec.first_wall_s) if rec.first_wall_s is not None else 0.0,
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, 1),
            "stop_reason": rec.stop_reason,
            "setpoints_sent": self.sender.sent if self.sender else 0,
            "mission_resyncs": self.resyncs,
            "link": self.link.stats.as_dict(),
            "notes": list(seq.notes) if seq else [],
        }
