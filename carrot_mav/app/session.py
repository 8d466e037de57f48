"""The companion's dealings with the vehicle around the control loop: the flight options, the
set-up (streams, the origin, the law planned for the airframe, bounded waits), the follower's
sample read from the link, and the hand-over at the end.

``ControlMode`` is the autopilot's mode in which the companion commands: ArduPilot's GUIDED,
or PX4's OFFBOARD (``Px4Offboard``, chosen by ``control_mode_for``): PX4 enters OFFBOARD only
with a live setpoint stream, so its setpoints start (>= 10 Hz, ``PRE_STREAM_S`` long) before
the mode is asked for and go on while the answer is awaited; OFFBOARD is confirmed by the
heartbeat's main mode (bits 16-23), and any other mode is the pilot's. The modes handed back
on exit are AUTO.LOITER and AUTO.RTL in PX4's encoding.

The loop that decides when to step, pause or stop is carrot_mav.app.companion; what a flight
measured, its log rows and its summary are carrot_mav.app.flight_record.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from carrot_mav.core.errors import CarrotMavError, LinkTimeout, ProtocolError
from carrot_mav.core.follower import Sample
from carrot_mav.core.geo import GeoPoint, PointNE, geodetic_to_ne
from carrot_mav.core.mission import Mission
from carrot_mav.core.modes import (
    ArduPlaneMode,
    Px4AutoSubMode,
    Px4MainMode,
    arduplane_mode_name,
    px4_mode_name,
    px4_modes,
)
from carrot_mav.core.pilot import LawChoice
from carrot_mav.files.config import Config, law_choice
from carrot_mav.mavlink import encode, telemetry

log = logging.getLogger(__name__)

GUIDED = ArduPlaneMode.GUIDED
HAND_BACK_MODES = {"loiter": ArduPlaneMode.LOITER, "rtl": ArduPlaneMode.RTL}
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


class ControlMode:
    """ArduPilot's GUIDED: the mode the companion commands in, and the modes it hands back."""

    name = "GUIDED"
    needs_stream = False
    """The autopilot enters the mode only while setpoints stream (PX4's OFFBOARD)."""

    def in_control(self, custom_mode: int | None) -> bool:
        """The heartbeat's ``custom_mode`` is this mode (None: unknown, not in control)."""
        return custom_mode == GUIDED

    def mode_name(self, custom_mode: int | None) -> str:
        """The autopilot's name for ``custom_mode``."""
        return arduplane_mode_name(custom_mode or 0)

    def request(self, link) -> None:
        """Ask for the mode (ProtocolError if refused, LinkTimeout if unanswered)."""
        link.set_mode(GUIDED)

    def hand_back(self, link, on_exit: str) -> None:
        """Switch to the ``on_exit`` mode (none: leave it as it is); a refusal is logged."""
        mode = HAND_BACK_MODES.get(on_exit)
        if mode is None:
            return
        try:
            link.set_mode(mode)
        except CarrotMavError as exc:
            log.warning("could not hand back %s: %s", on_exit, exc)


class Px4Offboard(ControlMode):
    """PX4's OFFBOARD (main mode 6); hand-back to AUTO.LOITER or AUTO.RTL."""

    name = "OFFBOARD"
    needs_stream = True
    HAND_BACK = {"loiter": (Px4MainMode.AUTO, Px4AutoSubMode.LOITER), "rtl": (Px4MainMode.AUTO, Px4AutoSubMode.RTL)}

    def in_control(self, custom_mode: int | None) -> bool:
        """The heartbeat's main mode is OFFBOARD."""
        return custom_mode is not None and px4_modes(custom_mode)[0] == Px4MainMode.OFFBOARD

    def mode_name(self, custom_mode: int | None) -> str:
        """PX4's name, e.g. AUTO.LOITER."""
        return px4_mode_name(custom_mode or 0)

    def request(self, link) -> None:
        """Ask for OFFBOARD (the caller keeps the setpoints streaming: see ``take_control``)."""
        link.set_px4_mode(Px4MainMode.OFFBOARD)

    def hand_back(self, link, on_exit: str) -> None:
        """Switch to AUTO.LOITER / AUTO.RTL (none: leave it; PX4 goes AUTO.RTL by itself once
        the setpoints stop); a refusal is logged."""
        mode = self.HAND_BACK.get(on_exit)
        if mode is None:
            return
        try:
            link.set_px4_mode(*mode)
        except CarrotMavError as exc:
            log.warning("could not hand back %s: %s", on_exit, exc)


def control_mode_for(vehicle: telemetry.VehicleInfo) -> ControlMode:
    """OFFBOARD for PX4, GUIDED otherwise."""
    return Px4Offboard() if vehicle.autopilot is telemetry.AutopilotKind.PX4 else ControlMode()


PRE_STREAM_S = 1.5
"""Setpoints stream this long [wall s] before OFFBOARD is asked for (as in the PX4 measurement)."""
STREAM_PERIOD_S = 0.05
"""Setpoint period while waiting for OFFBOARD [wall s] (20 Hz; PX4 wants more than 2 Hz)."""
ASK_AGAIN_S = 0.5
"""DO_SET_MODE OFFBOARD is sent again this often [wall s] until the heartbeat shows it."""


def stream_while(link, feed: Callable[[], None], until: Callable[[], bool], timeout_s: float) -> bool:
    """Call ``feed()`` on every new GLOBAL_POSITION_INT, and at least every STREAM_PERIOD_S of
    wall time, while reading the link, until ``until()`` (True) or ``timeout_s`` (False).
    (Position-driven, as the control loop: at a fake vehicle's speed-up the stream keeps its
    rate in the vehicle's time.)"""
    deadline = link.now() + timeout_s
    next_feed = link.now()
    while not until():
        now = link.now()
        if now >= deadline:
            return False
        if now >= next_feed:
            feed()
            next_feed = now + STREAM_PERIOD_S
        msg = link.recv(max(0.0, min(next_feed, deadline) - link.now()))
        if msg is not None and msg.get_type() == "GLOBAL_POSITION_INT":
            next_feed = link.now()
    return True


def take_control(link, control: ControlMode, feed: Callable[[], None] | None, *, timeout_s: float = 3.0) -> None:
    """Ask for the control mode; with ``feed`` (PX4), stream PRE_STREAM_S first and keep
    streaming until the heartbeat shows the mode, asking again every ASK_AGAIN_S. The ACK is
    not waited for on its own (that would stop the stream): a refusing ACK raises
    ProtocolError, no OFFBOARD heartbeat within ``timeout_s`` LinkTimeout."""
    if feed is None or not control.needs_stream:
        control.request(link)
        return
    stream_while(link, feed, lambda: False, PRE_STREAM_S)
    command = encode.command_long(link.target, encode.MAV_CMD_DO_SET_MODE,
                                  (encode.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Px4MainMode.OFFBOARD, 0))
    started = link.now()
    asked = [-math.inf]

    def feed_and_ask() -> None:
        feed()
        if link.now() - asked[0] >= ASK_AGAIN_S:
            link.send(command)
            asked[0] = link.now()

    def answered() -> bool:
        if control.in_control(current_mode(link)):
            return True
        ack = link.latest.get("COMMAND_ACK")
        fresh = ack is not None and link.age_s("COMMAND_ACK") <= link.now() - started
        if fresh and ack.command == encode.MAV_CMD_DO_SET_MODE and not ack.accepted:
            raise ProtocolError(f"DO_SET_MODE {control.name} refused: MAV_RESULT_{ack.result_name}")
        return False

    log.info("asking for %s after %.1f s of setpoints", control.name, PRE_STREAM_S)
    if not stream_while(link, feed_and_ask, answered, timeout_s):
        raise LinkTimeout(f"the vehicle did not report {control.name} within {timeout_s:g} s")


def wait_for_control(link, control: ControlMode, *, take: bool, feed: Callable[[], None], timeout_s: float) -> None:
    """Ask for the control mode when ``take`` (see ``take_control``), then wait until the
    heartbeat shows it (LinkTimeout after ``timeout_s``); a mode that needs the stream (PX4)
    is fed with ``feed()`` all the while, so that a pilot can switch to it too."""
    if take and not control.in_control(current_mode(link)):
        take_control(link, control, feed)
    log.info("waiting for %s (now %s)", control.name, control.mode_name(current_mode(link)))

    def ready() -> bool:
        return control.in_control(current_mode(link))

    if not control.needs_stream:
        wait_until(link, ready, timeout_s, f"the vehicle did not enter {control.name}")
    elif not stream_while(link, feed, ready, timeout_s):
        raise LinkTimeout(f"the vehicle did not enter {control.name} within {timeout_s:g} s")
