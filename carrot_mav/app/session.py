"""The companion's dealings with the vehicle around the control loop: the flight options, the
set-up (streams, the origin, the law planned for the airframe, bounded waits) and the
follower's sample read from the link.

This module owns those set-up steps; the mode the companion commands in (GUIDED, PX4's
OFFBOARD), taking it and handing it back are carrot_mav.app.control_mode; the loop that
decides when to step, pause or stop is carrot_mav.app.companion; what a flight measured, its
log rows and its summary are carrot_mav.app.flight_record.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from carrot_mav.core.errors import LinkTimeout
from carrot_mav.core.pilot import LawChoice
from carrot_mav.files.config import Config, law_choice
from carrot_mav.mavlink import telemetry

log = logging.getLogger(__name__)

RESYNC_TIMEOUT_S = 30.0
"""Wall seconds a mission re-sync after a vehicle restart may take."""
RESYNC_MODES = ("none", "upload", "check")  # see carrot_mav.mavlink.mission_transfer.resync_mission
ARDUPILOT_TURN_EFFICIENCY = 0.74
"""Achieved / ideal turn rate of a real ArduPlane at a held bank (AUTOPILOTS.md)."""
MISSION_CURRENT_HZ = 1.0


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


def planning_choice(config: Config, vehicle: telemetry.VehicleInfo) -> LawChoice:
    """The law as configured, planning its turns with the acceleration the airframe can
    really give: g tan(bank limit) x the turn efficiency (the bank command itself still
    goes up to the bank limit; the turn-rate loop trims it to the rate asked for). The
    adaptive carrot law instead starts its efficiency estimate from that figure."""
    choice = law_choice(config)
    efficiency = config.companion.planning_turn_efficiency
    if efficiency is None:
        efficiency = ARDUPILOT_TURN_EFFICIENCY if vehicle.autopilot is telemetry.AutopilotKind.ARDUPILOT else 1.0
    if choice.adaptive is not None:
        # the adaptive law starts its efficiency estimate here and plans with what it learns
        log.info("the adaptive law starts from %.0f %% turn efficiency", efficiency * 100)
        return replace(choice, adaptive=replace(choice.adaptive, turn_efficiency=efficiency))
    if efficiency >= 1.0:
        return choice
    bank = math.atan(efficiency * math.tan(choice.gains.bank_limit_rad))
    log.info("planning turns at %.0f %% turn efficiency: %.1f deg of ideal bank", efficiency * 100,
             math.degrees(bank))
    return replace(choice, gains=replace(choice.gains, bank_limit_rad=bank),
                   settings=replace(choice.settings, bank_limit_rad=bank),
                   l1=replace(choice.l1, bank_limit_rad=bank))


def wait_until(link, ready: Callable[[], bool], timeout_s: float, what: str) -> None:
    """Read the link until ``ready()``; LinkTimeout("``what`` within ...") after ``timeout_s``."""
    deadline = link.now() + timeout_s
    while not ready():
        if link.now() >= deadline:
            raise LinkTimeout(f"{what} within {timeout_s:g} s")
        link.recv(min(0.2, max(0.0, deadline - link.now())))


def request_streams(link, rate_hz: float) -> None:
    """Ask for the telemetry, and the heartbeat too, at the control rate [Hz] (so that a
    pilot's mode change is seen within a period); MISSION_CURRENT at ``MISSION_CURRENT_HZ``
    (its item count shows a mission changed under the companion)."""
    report = link.request_streams(rate_hz)
    log.info("streams: %s", report.as_dict() if hasattr(report, "as_dict") else report)
    link.request_streams(rate_hz, ("HEARTBEAT",), measure_s=0.0)
    link.request_streams(MISSION_CURRENT_HZ, ("MISSION_CURRENT",), measure_s=0.0)


def current_mode(link) -> int | None:
    """The ``custom_mode`` of the vehicle's last heartbeat; None when none is known (since a restart)."""
    beat = link.heartbeat
    return None if beat is None else beat.custom_mode
