"""The companion's per-pass setpoint gate: whether this pass of the loop may act on a sample,
must wait (paused), or ends the flight (DESIGN.md safety rules).

Nothing goes out from telemetry older than the stale timeout or from a lost link (a pause that
always resumes), nor while the vehicle's last heartbeat is not the control mode (GUIDED; PX4:
OFFBOARD). A pilot's mode change pauses the flight when ``resume_after_pilot`` (or before
following started) and otherwise ends it, but only after ``MODE_LOSS_GRACE_S`` with no vehicle
restart to explain it: a restarted vehicle's first heartbeat, in its boot mode, may come before
the telemetry that shows the restart. GUIDED back without a restart seen ends it too.

This module owns the pause (since when, why, its seconds in the flight record) and the
lost-mode clock; the loop that asks is carrot_mav.app.companion.
"""

from __future__ import annotations

import logging

from carrot_mav.app.control_mode import ControlMode
from carrot_mav.app.flight_record import FlightRecord
from carrot_mav.app.session import current_mode
from carrot_mav.app.trusted import TrustedTelemetry

log = logging.getLogger(__name__)

MODE_LOSS_GRACE_S = 2.0
"""Wall seconds a lost GUIDED waits for a vehicle restart to explain it before the flight ends."""
WAIT = "wait"
"""``SetpointGate.verdict``: nothing may be sent this pass (paused)."""


class SetpointGate:
    """The gate for one flight over ``link``; pauses count in ``record``."""

    def __init__(self, link, record: FlightRecord, *, stale_s: float, resume_after_pilot: bool) -> None:
        self.link = link
        self.record = record
        self.stale_s = stale_s
        self.resume_after_pilot = resume_after_pilot
        self.paused_why: str | None = None  # why the current pause began (None: not paused)
        self._paused_since: float | None = None
        self._mode_lost_since: float | None = None

    def verdict(self, trusted: TrustedTelemetry, control: ControlMode, *, following: bool) -> str | None:
        """None: the pass may act on a new sample; ``WAIT``: paused, nothing to send; any other
        string: the flight ends, for that stop reason. ``control``: the mode the companion flies
        in; ``following``: the law has started."""
        if trusted.position_age_s(self.link.now()) > self.stale_s or self.link.vehicle_lost:
            self.pause("telemetry stale", following=following)
            return WAIT
        mode = current_mode(self.link)  # None: not known since a restart
        if not control.in_control(mode):
            resumable = self.pause("pilot took another mode", following=following)
            if mode is not None and not resumable and self._mode_lost_for() >= MODE_LOSS_GRACE_S:
                return "pilot took control"
            return WAIT
        if self._mode_lost_since is not None:  # GUIDED is back, but no restart explained its loss
            return "pilot took control"
        return None

    def pause(self, why: str, *, following: bool) -> bool:
        """Enter or stay paused; False when the pause ends the flight (no resume allowed)."""
        if self._paused_since is None:
            self._paused_since = self.link.now()
            self.paused_why = why
            log.warning("paused: %s", why)
        return why == "telemetry stale" or self.resume_after_pilot or not following

    def resume(self) -> None:
        """End a pause (if any), adding its length to the record."""
        if self._paused_since is not None:
            self.record.paused_s += self.link.now() - self._paused_since
            self._paused_since = None
            self.paused_why = None

    def restarted(self) -> None:
        """The vehicle restarted: the restart, not a pilot, changed the mode."""
        self._mode_lost_since = None

    def _mode_lost_for(self) -> float:
        now = self.link.now()
        if self._mode_lost_since is None:
            self._mode_lost_since = now
        return now - self._mode_lost_since
