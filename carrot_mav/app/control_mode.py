"""The autopilot mode the companion commands in, taking it and handing it back.

``ControlMode`` is ArduPilot's GUIDED; ``Px4Offboard`` is PX4's OFFBOARD (``control_mode_for``
picks one from the heartbeat). PX4 enters OFFBOARD only with a live setpoint stream, so its
setpoints start (>= 10 Hz, ``PRE_STREAM_S`` long) before the mode is asked for and go on while
the answer is awaited (``take_control``, ``stream_while``); OFFBOARD is confirmed by the
heartbeat's main mode (bits 16-23), and any other mode is the pilot's. The modes handed back
on exit are LOITER and RTL (PX4: AUTO.LOITER and AUTO.RTL in its encoding).

This module owns the modes and the bounded take-over waits; the rest of the set-up is
carrot_mav.app.session, the take-off first and the hand-over at a mission's end
carrot_mav.app.takeover.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable

from carrot_mav.app.session import current_mode, wait_until
from carrot_mav.core.errors import CarrotMavError, LinkTimeout, ProtocolError
from carrot_mav.core.modes import (
    ArduPlaneMode,
    Px4AutoSubMode,
    Px4MainMode,
    arduplane_mode_name,
    px4_mode_name,
    px4_modes,
)
from carrot_mav.mavlink import encode, telemetry

log = logging.getLogger(__name__)

GUIDED = ArduPlaneMode.GUIDED
HAND_BACK_MODES = {"loiter": ArduPlaneMode.LOITER, "rtl": ArduPlaneMode.RTL}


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
