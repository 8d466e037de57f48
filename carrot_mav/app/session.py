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
from carrot_mav.core.follower import Sample
from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.mission import Mission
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
_AIRSPEED_STALE_S = 5.0  # VFR_HUD streams at 1 Hz by default; airspeed changes slowly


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


def find_origin(link, mission: Mission) -> GeoPoint:
    """The local frame's origin: the vehicle's home, else the mission's home (item 0), else
    where the vehicle is now (a position must have been received)."""
    home = link.read_home(timeout_s=3.0)
    if home is None:
        item0 = mission.home
        if item0 is not None and item0.has_position:
            home = GeoPoint(lat_deg=item0.lat_deg, lon_deg=item0.lon_deg, alt_m=item0.alt_m)
            log.info("origin: the mission's home (the vehicle reported none)")
        else:
            pos = link.position
            home = GeoPoint(lat_deg=pos.lat_deg, lon_deg=pos.lon_deg, alt_m=pos.alt_amsl_m - pos.rel_alt_m)
            log.info("origin: where the vehicle is now (no home known)")
    else:
        log.info("origin: the vehicle's home")
    log.info("origin %.7f, %.7f, %.1f m AMSL", home.lat_deg, home.lon_deg, home.alt_m)
    return home


def current_mode(link) -> int | None:
    """The ``custom_mode`` of the vehicle's last heartbeat; None when none is known (since a restart)."""
    beat = link.heartbeat
    return None if beat is None else beat.custom_mode


def read_sample(link, origin: GeoPoint, *, time_offset_s: float, stale_s: float) -> Sample:
    """The follower's input from the newest telemetry: position and course from
    GLOBAL_POSITION_INT (time = its boot time + ``time_offset_s``), heading and roll from
    ATTITUDE when fresher than ``stale_s``, airspeed from a fresh VFR_HUD."""
    pos = link.position
    north, east = geodetic_to_ne(pos.lat_deg, pos.lon_deg, origin)
    att = link.attitude
    fresh_att = att is not None and link.age_s("ATTITUDE") <= stale_s
    heading = att.yaw_rad if fresh_att else (pos.heading_rad if pos.heading_rad is not None else pos.course_rad)
    hud = link.latest.get("VFR_HUD")
    fresh_hud = hud is not None and hud.airspeed_m_s > 1.0 and link.age_s("VFR_HUD") <= _AIRSPEED_STALE_S
    airspeed = hud.airspeed_m_s if fresh_hud else None
    return Sample(time_s=pos.time_boot_s + time_offset_s,
                  position=PointNE(north_m=float(north), east_m=float(east)), alt_m=pos.rel_alt_m,
                  course_rad=pos.course_rad, ground_speed_m_s=pos.ground_speed_m_s,
                  heading_rad=heading, airspeed_m_s=airspeed,
                  roll_rad=att.roll_rad if fresh_att else None)
