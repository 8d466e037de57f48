"""The companion loop: a mission in, carrot chasing over MAVLink, safe hand-over.

States: connecting -> waiting for position -> (uploading) -> waiting for guided ->
following <-> paused (the pilot took another mode, or telemetry went stale) -> complete.
On each new GLOBAL_POSITION_INT the follower steps (sequencer + law) and the output
profile sends the command. Safety rules (DESIGN.md):
- a command is only computed from a position sample that has just arrived, so nothing
  is sent from telemetry older than the stale timeout (a silent vehicle gets silence);
- nothing is sent unless the vehicle's last heartbeat says GUIDED (PX4: OFFBOARD, whose
  setpoint stream must run before the mode is asked for and never pause longer than PX4's
  loss timeout: the last point is sent again between samples, control_mode.ControlMode); the
  companion asks for heartbeats at the control rate so that a pilot's mode change stops it
  within a period (the pass-by-pass rule: carrot_mav.app.setpoint_gate);
- every wait is bounded; SIGINT/SIGTERM stop the sending and optionally hand back a mode.
Time for the law comes from the vehicle's time_boot_ms; staleness is judged on the wall clock.

A vehicle restart (``link.reboot_count``) is not a pilot's decision: the companion keeps its
own time going, asks for its streams again, re-syncs the mission (``FlyOptions.resync``,
carrot_mav.app.mission_sync), takes GUIDED again if ``take_control``, and follows on.
Only telemetry the plausibility gate accepts reaches the law (carrot_mav.app.trusted); a
mission changed under the companion pauses it while the mission is read again; with
``take_control`` it refuses to start when the vehicle is already in GUIDED with another
controller there (carrot_mav.app.mission_guard).

This module owns the loop, its states and the per-step send; the set-up steps are
carrot_mav.app.session, taking and handing back the mode carrot_mav.app.control_mode, the catch-up with queued telemetry
carrot_mav.app.catch_up, the record, log rows and summary carrot_mav.app.flight_record.
"""

from __future__ import annotations

import logging
import math
from dataclasses import replace
from pathlib import Path

from carrot_mav.app.catch_up import newest_message
from carrot_mav.app.control_mode import ControlMode, control_mode_for, take_control, wait_for_control
from carrot_mav.app.flight_record import FlightRecord, flight_summary, log_row, status_text
from carrot_mav.app.mission_guard import listen_for_controllers, other_controller
from carrot_mav.app.mission_modes import MissionModes, mission_modes_for
from carrot_mav.app.mission_sync import MissionSync
from carrot_mav.app.profiles import ProfileSender, check_altitude_references, resolve_profile, sender_for
from carrot_mav.app.session import FlyOptions, current_mode, planning_choice, request_streams, wait_until
from carrot_mav.app.setpoint_gate import WAIT, SetpointGate
from carrot_mav.app.status_line import StatusLine
from carrot_mav.app.takeover import hand_over_step, hands_over, take_off_first
from carrot_mav.app.trusted import TrustedTelemetry, trusted_origin
from carrot_mav.core.errors import CarrotMavError, ProtocolError
from carrot_mav.core.flight_metrics import PlanOutline, RunningTracking, plan_outline
from carrot_mav.core.follower import Follower
from carrot_mav.core.geo import GeoPoint, geodetic_to_ne
from carrot_mav.core.lifecycle import mission_end
from carrot_mav.core.mission import Mission
from carrot_mav.files.config import Config, law_choice
from carrot_mav.files.flightlog import FlightLogWriter
from carrot_mav.mavlink import telemetry
from carrot_mav.mavlink.do_commands import CommandQueue

log = logging.getLogger(__name__)

class Companion:
    """One flight over an open ``Link`` (see carrot_mav.mavlink.link)."""

    def __init__(self, link, mission: Mission, config: Config, options: FlyOptions) -> None:
        self.link = link
        self.mission = mission
        self.config = config
        self.options = options
        self._phase = "connecting"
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
        self.sync = MissionSync(link, mission, options.resync)  # restarts and mission changes
        self.control_taken = False  # GUIDED was asked for or found: from here on a failure hands back (fly)
        self.gate = SetpointGate(link, self.record, stale_s=config.companion.stale_timeout_s,
                                 resume_after_pilot=options.resume_after_pilot)
        self._last_sample_boot_s = -math.inf
        self.status = StatusLine(on_stderr=options.status_line)
        self.commands = CommandQueue(link)  # DO commands executed in place
        self.handed_over: dict | None = None  # where the aircraft went back to the autopilot
        self._start_seq = 1  # after an autopilot take-off: the item it was heading for

    @property
    def state(self) -> str:
        """Where the flight is: connecting, waiting for position / guided, following, paused (why)."""
        return f"paused ({self.gate.paused_why})" if self.gate.paused_why is not None else self._phase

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
        self._phase = "waiting for position"
        wait_until(self.link, lambda: self.trusted.update(self.link) or self.trusted.position is not None,
                   self.config.companion.heartbeat_timeout_s, "no plausible GLOBAL_POSITION_INT from the vehicle")
        self.origin = trusted_origin(self.link, self.mission, self.trusted)
        self.sender = sender_for(self.profile, self.link, self.config, self.origin)

    def wait_guided(self) -> None:
        """Ask for GUIDED (PX4: OFFBOARD) when ``take_control``, then wait (bounded) until the
        vehicle reports it; on PX4 the hold-course setpoints stream all the while. Already in
        that mode with another controller heard (after listening a while:
        ``mission_guard.listen_for_controllers``): refused, ProtocolError (exit 1)."""
        name = self.control.name
        self._phase = f"waiting for {name.lower()}"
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

    def _prepared(self) -> tuple[ProfileSender, GeoPoint]:
        """The sender and the origin ``prepare`` set (RuntimeError before it)."""
        if self.sender is None or self.origin is None:
            raise RuntimeError("Companion.prepare() must come first")
        return self.sender, self.origin

    def _hold(self) -> None:
        """One hold-course setpoint (before the law runs; PX4 needs the stream to enter OFFBOARD)."""
        self.trusted.update(self.link)
        if self.trusted.position is not None and self.origin is not None:
            sender, origin = self._prepared()
            sender.hold(self.trusted.sample(origin, self.link.now(), self.config.companion.stale_timeout_s))

    # -- the loop -----------------------------------------------------------------------

    def follow(self, csv_path: Path | None) -> None:
        """The control loop: one step per new position sample while GUIDED and the telemetry is
        fresh, until the mission completes (with ``exit_on_complete``), the time limit, or the
        pilot takes over; rows go to ``csv_path`` when given."""
        self._phase = "following"
        writer = FlightLogWriter(csv_path) if csv_path is not None else None
        self.log_csv = csv_path
        deadline = None if self.options.max_flight_s is None else self.link.now() + self.options.max_flight_s
        try:
            while True:
                if deadline is not None and self.link.now() >= deadline:
                    self.record.stop_reason = "time limit"
                    return
                msg = newest_message(self.link, self.link.recv(0.05), self.trusted, self.record)
                self.commands.service()
                self._watch_reboot()
                self.trusted.update(self.link)
                fresh = self.trusted.newest_fresh
                if self.sync.mission_changed() and not self._reread_mission():
                    self.record.stop_reason = "mission changed"
                    return
                verdict = self.gate.verdict(self.trusted, self.control, following=self.follower is not None)
                if verdict == WAIT:
                    continue
                if verdict is not None:
                    self.record.stop_reason = verdict
                    return
                if msg is None or msg.get_type() != "GLOBAL_POSITION_INT" or not fresh:
                    if self.control.needs_stream:
                        self._prepared()[0].keep_alive()
                    continue
                if self._step(writer) and (self.options.exit_on_complete or self.handed_over is not None):
                    self.record.stop_reason = self.record.stop_reason or "complete"
                    return
        finally:
            self.gate.resume()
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
                self._prepared()[0].keep_alive()

    def _watch_reboot(self) -> None:
        if not self.sync.restarted():
            return
        self.gate.restarted()
        log.warning("the vehicle restarted: asking for the streams again")
        if self.sender is not None:
            self.sender.forget()
        request_streams(self.link, self.config.companion.rate_hz)
        self.sync.after_restart()
        if self.options.take_control and not self._in_control():
            try:
                take_control(self.link, self.control, self._hold if self.control.needs_stream else None)
                wait_until(self.link, self._in_control, 3.0, f"the vehicle did not report {self.control.name}")
            except CarrotMavError as exc:
                log.warning("could not take control again after the restart: %s", exc)

    def _reread_mission(self) -> bool:
        """The mission changed under the companion: no setpoints while it is read again."""
        self.gate.pause("mission changed", following=self.follower is not None)
        return self.sync.reread()

    def _step(self, writer: FlightLogWriter | None) -> bool:
        sender, origin = self._prepared()
        sample = self.trusted.sample(origin, self.link.now(), self.config.companion.stale_timeout_s)
        if sample.time_s <= self._last_sample_boot_s:
            return False  # a duplicate or reordered packet: nothing new to act on
        self._last_sample_boot_s = sample.time_s
        self.gate.resume()
        if self.follower is None:
            self.follower = Follower(self.mission, origin, self.choice, start=sample.position,
                                     start_alt_m=sample.alt_m, start_seq=self._start_seq)
            self.outline = plan_outline(self.mission, origin, self.choice.settings, sample.position,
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
        sent = sender.send(sample, out)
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
        if not self.status.due(self.link.now()) or self.follower is None:  # _step made the follower
            return
        end, pos = out.leg.end_point, self.trusted.position
        north, east = geodetic_to_ne(pos.lat_deg, pos.lon_deg, self._prepared()[1])
        self.status.show(status_text(out, self.follower.sequencer.legs_completed,
                                     math.hypot(end.north_m - north, end.east_m - east),
                                     mode=self._mode_name(), profile=self.profile))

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
                                 mission_resyncs=self.sync.resyncs, link_stats=self.link.stats.as_dict(),
                                 wind=self.follower.wind_summary() if self.follower is not None else None)
        state = self.link.state
        summary.update(rejected_samples=self.trusted.rejected, mission_changes=self.sync.watch.changes,
                       other_autopilots=[f"{s}/{c}" for s, c in sorted(state.other_autopilots)])
        summary["commands"] = [result.as_dict() for result in self.commands.results]
        summary["handed_over"] = self.handed_over
        summary["airframe"] = self.follower.airframe_summary() if self.follower is not None else None
        summary["completed"] = summary["completed"] and not (self.handed_over or {}).get("error")
        return summary
