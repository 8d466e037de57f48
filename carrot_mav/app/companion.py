"""The companion loop: a mission in, carrot chasing over MAVLink, safe hand-over.

States: connecting -> waiting for position -> (uploading) -> waiting for guided ->
following <-> paused (the pilot took another mode, or telemetry went stale) -> complete.
On each new GLOBAL_POSITION_INT the follower steps (sequencer + law) and the output
profile sends the command. Safety rules (DESIGN.md):
- a command is only computed from a position sample that has just arrived, so nothing
  is sent from telemetry older than the stale timeout (a silent vehicle gets silence);
- nothing is sent unless the vehicle's last heartbeat says GUIDED (PX4: OFFBOARD, whose
  setpoint stream must run before the mode is asked for and never pause longer than PX4's
  loss timeout: the last point is sent again between samples, session.ControlMode); the
  companion asks for heartbeats at the control rate so that a pilot's mode change stops it
  within a period;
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

Only telemetry the plausibility gate accepts reaches the law (carrot_mav.app.trusted): a
refused sample never steps the sequencer, and a run of them is stale telemetry. A mission
changed under the companion (carrot_mav.core.mission_watch) pauses it while the mission is
read again (carrot_mav.app.mission_guard); with ``take_control`` it refuses to start when the
vehicle is already in GUIDED with another controller there.

This module owns the loop and its states; the set-up steps, the sample read from the link and
the hand-over are carrot_mav.app.session; the record, log rows and summary are
carrot_mav.app.flight_record.
"""

from __future__ import annotations

import logging
import math
import sys
from dataclasses import replace
from pathlib import Path

from carrot_mav.app.flight_record import FlightRecord, flight_summary, log_row, status_text
from carrot_mav.app.mission_guard import listen_for_controllers, other_controller, reread_mission, resync_after_restart
from carrot_mav.app.mission_modes import MissionModes, mission_modes_for
from carrot_mav.app.profiles import ProfileSender, check_altitude_references, resolve_profile
from carrot_mav.app.session import (
    RESYNC_TIMEOUT_S,
    ControlMode,
    FlyOptions,
    control_mode_for,
    current_mode,
    planning_choice,
    request_streams,
    take_control,
    wait_for_control,
    wait_until,
)
from carrot_mav.app.takeover import hand_over_step, hands_over, take_off_first
from carrot_mav.app.trusted import TrustedTelemetry, trusted_origin
from carrot_mav.core.course_setpoint import CourseSetpointParams
from carrot_mav.core.errors import CarrotMavError, ProtocolError
from carrot_mav.core.flight_metrics import PlanOutline, RunningTracking, plan_outline
from carrot_mav.core.follower import Follower
from carrot_mav.core.geo import GeoPoint, geodetic_to_ne
from carrot_mav.core.lifecycle import mission_end
from carrot_mav.core.mission import Mission
from carrot_mav.core.mission_watch import MissionWatch
from carrot_mav.files.config import Config, law_choice
from carrot_mav.files.flightlog import FlightLogWriter
from carrot_mav.mavlink import telemetry
from carrot_mav.mavlink.do_commands import CommandQueue

log = logging.getLogger(__name__)

_DRAIN_MAX = 500  # messages read in one go before the loop checks its clock again
BEHIND_WARN_S = 0.5
"""Vehicle seconds of queued position samples that one catch-up may pass over before it is
logged as a fault (WARNING). The rule: the companion acts on the newest sample and skips the
older ones; when the skipped samples span at most this long (a sample or two at a --speedup,
a scheduling hiccup) that is normal and logged at DEBUG; longer means the companion is
really behind the vehicle (a starved CPU, a radio that buffered its telemetry)."""
MODE_LOSS_GRACE_S = 2.0
"""Wall seconds a lost GUIDED waits for a vehicle restart to explain it before the flight ends."""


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
        self.control, self.modes, self._end = ControlMode(), MissionModes(px4=False, own_end="orbit"), "orbit"
        self.log_csv: Path | None = None
        self.outline: PlanOutline | None = None
        self.trusted = TrustedTelemetry(config.plausibility_limits, stale_s=config.companion.stale_timeout_s)
        self.watch = MissionWatch()
        self.watch.expect(link.state.foreign_mission_acks)
        self.control_taken = False  # GUIDED was asked for or found: from here on a failure hands back (fly)
        self._mission_current = None
        self._paused_since: float | None = None
        self._last_sample_boot_s = -math.inf
        self._reboots_seen = 0
        self._mode_lost_since: float | None = None
        self.resyncs = 0
        self._last_status = -math.inf
        self.commands = CommandQueue(link)  # DO commands executed in place
        self.handed_over: dict | None = None  # where the aircraft went back to the autopilot
        self._start_seq = 1  # after an autopilot take-off: the item it was heading for

    # -- set-up -------------------------------------------------------------------------

    def prepare(self, vehicle: telemetry.VehicleInfo) -> None:
        """Pick the profile, ask for the streams, find the origin."""
        self.profile, why = resolve_profile(self.options.output, vehicle)
        log.info("output profile %s: %s", self.profile, why)
        self.control, self.modes = control_mode_for(vehicle), mission_modes_for(vehicle)
        check_altitude_references(self.profile, self.mission)
        self.choice = planning_choice(self.config, vehicle)
        self.choice = replace(self.choice, settings=replace(self.choice.settings, hand_over_landing=True))
        self._end = mission_end(self.config.companion.mission_end, autopilot_end=self.modes.own_end)  # last item
        request_streams(self.link, self.config.companion.rate_hz)
        self.state = "waiting for position"
        wait_until(self.link, lambda: self.trusted.update(self.link) or self.trusted.position is not None,
                   self.config.companion.heartbeat_timeout_s, "no plausible GLOBAL_POSITION_INT from the vehicle")
        self.origin = trusted_origin(self.link, self.mission, self.trusted)
        gains, companion = self.config.gains, self.config.companion
        course = CourseSetpointParams(time_constant_s=companion.course_time_constant_s,
                                      trim_gain_per_s=companion.turn_rate_gain, trim_limit=companion.turn_trim_limit)
        self.sender = ProfileSender(self.profile, self.link, bank_limit_rad=gains.bank_limit_rad,
                                    accel_limit_m_s2=gains.accel_limit_m_s2, turn_rate_gain=companion.turn_rate_gain,
                                    trim_limit=companion.turn_trim_limit, origin=self.origin, course=course)

    def wait_guided(self) -> None:
        """Ask for GUIDED (PX4: OFFBOARD) when ``take_control``, then wait (bounded) until the
        vehicle reports it; on PX4 the hold-course setpoints stream all the while. Already in
        that mode with another controller heard (after listening a while:
        ``mission_guard.listen_for_controllers``): refused, ProtocolError (exit 1)."""
        name = self.control.name
        self.state = f"waiting for {name.lower()}"
        if self.options.take_control and self._in_control():
            listen_for_controllers(self.link)
        other = other_controller(self.link, self.link.now())
        if self.options.take_control and self._in_control() and other is not None:
            raise ProtocolError(f"refusing to take control: the vehicle is already in {name} and another "
                                 f"controller is there ({other})")
        if self.options.take_control:  # a take-off first is the autopilot's (app/takeover.py)
            self._start_seq = take_off_first(self.link, self.mission, self.control, self.modes, feed=self._hold,
                                             safe_alt_m=self.config.companion.takeoff_safe_alt_m,
                                             timeout_s=self.options.wait_guided_s) or 1
        self.control_taken = self.options.take_control and not self._in_control()
        wait_for_control(self.link, self.control, take=self.options.take_control, feed=self._hold,
                         timeout_s=self.options.wait_guided_s)
        self.control_taken = True

    def _in_control(self) -> bool:
        return self.control.in_control(current_mode(self.link))

    def _hold(self) -> None:
        """One hold-course setpoint (before the law runs; PX4 needs the stream to enter OFFBOARD)."""
        self.trusted.update(self.link)
        if self.trusted.position is not None and self.origin is not None:
            self.sender.hold(self.trusted.sample(self.origin, self.link.now(), self.config.companion.stale_timeout_s))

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
                self.commands.service()
                self._watch_reboot()
                self.trusted.update(self.link)
                fresh = self.trusted.newest_fresh
                if self._mission_changed() and not self._reread_mission():
                    self.record.stop_reason = "mission changed"
                    return
                if self.trusted.position_age_s(self.link.now()) > stale_s or self.link.vehicle_lost:
                    self._pause("telemetry stale")
                    continue
                mode = current_mode(self.link)  # None: not known since a restart
                if not self.control.in_control(mode):
                    resumable = self._pause("pilot took another mode")
                    if mode is not None and not resumable and self._mode_lost_for() >= MODE_LOSS_GRACE_S:
                        self.record.stop_reason = "pilot took control"
                        return
                    continue
                if self._mode_lost_since is not None:  # GUIDED is back, but no restart explained its loss
                    self.record.stop_reason = "pilot took control"
                    return
                if msg is None or msg.get_type() != "GLOBAL_POSITION_INT" or not fresh:
                    if self.control.needs_stream:
                        self.sender.keep_alive()
                    continue
                if self._step(writer) and (self.options.exit_on_complete or self.handed_over is not None):
                    self.record.stop_reason = self.record.stop_reason or "complete"
                    return
        finally:
            self._resume_bookkeeping()
            self._finish_commands()
            if writer is not None:
                writer.close()

    def _finish_commands(self, timeout_s: float = 5.0, *, stream: bool = False) -> None:
        """Let the DO commands already due go out and be ACKed (bounded), before the flight ends;
        with ``stream`` (before a hand-over) PX4's setpoints keep going meanwhile."""
        deadline = self.link.now() + timeout_s
        while self.commands.busy and self.link.now() < deadline:
            self.link.recv(0.05)
            self.commands.service()
            if stream and self.control.needs_stream:
                self.sender.keep_alive()

    def _newest(self, msg):
        """Read whatever else is already queued: if the companion has fallen behind (a
        starved CPU, a burst after a radio gap), act once on the newest position instead of
        on every old one, and see any mode change in the queue before acting."""
        if msg is None:
            return None
        self.trusted.update(self.link)
        skipped, oldest_ms = 0, None
        for _ in range(_DRAIN_MAX):
            queued = self.link.recv(0.0)
            if queued is None:
                break
            self.trusted.update(self.link)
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
        log.warning("the vehicle restarted: asking for the streams again")
        if self.sender is not None:
            self.sender.forget()
        request_streams(self.link, self.config.companion.rate_hz)
        self._resync_mission()
        if self.options.take_control and not self._in_control():
            try:
                take_control(self.link, self.control, self._hold if self.control.needs_stream else None)
                wait_until(self.link, self._in_control, 3.0, f"the vehicle did not report {self.control.name}")
            except CarrotMavError as exc:
                log.warning("could not take control again after the restart: %s", exc)

    def _resync_mission(self) -> None:
        vehicle = self.link.vehicle
        keeps_home = vehicle is not None and vehicle.keeps_own_home
        has_home_item = vehicle is None or vehicle.has_home_item
        if resync_after_restart(self.link, self.mission, self.options.resync, keeps_home=keeps_home,
                                timeout_s=RESYNC_TIMEOUT_S, has_home_item=has_home_item):
            self.resyncs += 1
        self.watch.expect(self.link.state.foreign_mission_acks)

    def _mission_changed(self) -> bool:
        current = self.link.latest.get("MISSION_CURRENT")
        acks = self.link.state.foreign_mission_acks
        if current is self._mission_current and acks == self.watch.acks_seen:
            return False
        self._mission_current = current
        return self.watch.observe(total=getattr(current, "total", None),
                                  mission_id=getattr(current, "mission_id", None), foreign_acks=acks)

    def _reread_mission(self) -> bool:
        """The mission changed under the companion: no setpoints while it is read again."""
        self._pause("mission changed")
        log.warning("the vehicle's mission changed (not by this companion): reading it again")
        vehicle = self.link.vehicle
        outcome = reread_mission(self.link, self.mission, self.options.resync,
                                 keeps_home=vehicle is not None and vehicle.keeps_own_home,
                                 timeout_s=RESYNC_TIMEOUT_S, has_home_item=vehicle is None or vehicle.has_home_item)
        self.watch.expect(self.link.state.foreign_mission_acks)
        self._mission_current = self.link.latest.get("MISSION_CURRENT")
        self.resyncs += outcome == "uploaded"
        return outcome != "lost"

    def _step(self, writer: FlightLogWriter | None) -> bool:
        sample = self.trusted.sample(self.origin, self.link.now(), self.config.companion.stale_timeout_s)
        if sample.time_s <= self._last_sample_boot_s:
            return False  # a duplicate or reordered packet: nothing new to act on
        self._last_sample_boot_s = sample.time_s
        self._resume_bookkeeping()
        if self.follower is None:
            self.follower = Follower(self.mission, self.origin, self.choice, start=sample.position,
                                     start_alt_m=sample.alt_m, start_seq=self._start_seq)
            self.outline = plan_outline(self.mission, self.origin, self.choice.settings, sample.position,
                                        sample.alt_m, first_seq=self._start_seq)
            self.record.tracking = RunningTracking(self.outline.shapes)
            log.info("following from (%.1f, %.1f) m", sample.position.north_m, sample.position.east_m)
        out = self.follower.step(sample)
        for action in out.actions:
            self.commands.submit(action)
        if hands_over(out, self._end):  # the landing, RTL or loiter is the autopilot's from here
            self._finish_commands(stream=True)
            self.handed_over = hand_over_step(self.link, out, self.mission, self.modes, self._end)
            self.record.stop_reason = "hand-over failed" if "error" in self.handed_over else "handed-over"
            return True
        sent = self.sender.send(sample, out)
        if sent.bank_rad is not None:
            self.follower.note_bank_command(sent.bank_rad)
        self._record(sample, out, sent, writer)
        return out.complete

    def _record(self, sample, out, sent, writer: FlightLogWriter | None) -> None:
        self.record.add(sample, out.guidance.xtrack_m, self.link.now())
        if writer is not None:
            writer.write(log_row(sample, out, sent, self.trusted.position, mode=self._mode_name(),
                                 profile=self.profile))
        self._status(out)

    def _mode_name(self) -> str:
        return self.control.mode_name(current_mode(self.link))

    def _status(self, out) -> None:
        now = self.link.now()
        if now - self._last_status < (0.5 if self.options.status_line else 10.0):
            return
        self._last_status = now
        end = out.leg.end_point
        pos = self.trusted.position
        north, east = geodetic_to_ne(pos.lat_deg, pos.lon_deg, self.origin)
        text = status_text(out, self.follower.sequencer.legs_completed,
                           math.hypot(end.north_m - north, end.east_m - east),
                           mode=self._mode_name(), profile=self.profile)
        if self.options.status_line:
            sys.stderr.write("\r" + text[:110].ljust(110))
            sys.stderr.flush()
        else:
            log.info("%s", text)

    # -- the end ------------------------------------------------------------------------

    def hand_back(self) -> None:
        """Switch the vehicle to the ``on_exit`` mode (none: leave it as it is); a refusal is logged.
        Not after a hand-over: the autopilot flies its mission then."""
        if self.handed_over is None:
            self.control.hand_back(self.link, self.options.on_exit)

    def summary(self) -> dict:
        """The flight's summary (DESIGN.md keys, plus profile, pauses, skipped samples, link counters,
        and the adaptive law's estimates of the airframe in ``airframe``, None without it)."""
        summary = flight_summary(self.record, self.outline,
                                 self.follower.sequencer if self.follower is not None else None,
                                 profile=self.profile, log_csv=str(self.log_csv) if self.log_csv else None,
                                 setpoints_sent=self.sender.sent if self.sender else 0,
                                 mission_resyncs=self.resyncs, link_stats=self.link.stats.as_dict(),
                                 wind=self.follower.wind_summary() if self.follower is not None else None)
        state = self.link.state
        summary.update(rejected_samples=self.trusted.rejected, mission_changes=self.watch.changes,
                       other_autopilots=[f"{s}/{c}" for s, c in sorted(state.other_autopilots)])
        summary["commands"] = [result.as_dict() for result in self.commands.results]
        summary["handed_over"] = self.handed_over
        summary["airframe"] = self.follower.airframe_summary() if self.follower is not None else None
        summary["completed"] = summary["completed"] and not (self.handed_over or {}).get("error")
        return summary
