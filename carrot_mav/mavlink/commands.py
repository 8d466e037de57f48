"""Commands the vehicle answers with COMMAND_ACK, and flight-mode changes.

Plain functions of a port (``carrot_mav.mavlink.port``): each sends a COMMAND_LONG or a
prepared COMMAND_INT, waits for the matching ACK (an IN_PROGRESS ACK extends the wait),
resends on silence and is bounded by its ``timeout_s`` and ``retries``. Messages
consumed while waiting still update the link's latest values.
"""

from __future__ import annotations

import logging
from typing import Any

from carrot_mav.core.errors import LinkTimeout, ProtocolError
from carrot_mav.core.mission import command_name
from carrot_mav.core.modes import Px4MainMode, arduplane_mode_name, px4_custom_mode, px4_mode_name
from carrot_mav.mavlink import encode
from carrot_mav.mavlink.decoders import CommandAck, decode_command_ack
from carrot_mav.mavlink.port import MessagePort, VehiclePort, target_of, wait_for

log = logging.getLogger("carrot_mav.mavlink.link")

MAV_RESULT_ACCEPTED = 0
MAV_RESULT_UNSUPPORTED = 3
MAV_RESULT_IN_PROGRESS = 5


def command_long(
    port: MessagePort, command: int, params: tuple[float, ...] = (), *, timeout_s: float = 1.0,
    retries: int = 2,
) -> CommandAck:
    """Send COMMAND_LONG and wait for its ACK, resending (confirmation + 1) on silence.

    Raises LinkTimeout after ``retries + 1`` silent tries of ``timeout_s`` each.
    """
    for attempt in range(retries + 1):
        port.send(encode.command_long(target_of(port), command, params, confirmation=attempt))
        ack = wait_ack(port, command, timeout_s)
        if ack is not None:
            return ack
    raise LinkTimeout(f"no COMMAND_ACK for {command_name(command)} after {retries + 1} tries")


def command_int(port: MessagePort, msg: Any, *, timeout_s: float = 1.0, retries: int = 2) -> CommandAck:
    """Send a prepared COMMAND_INT (see carrot_mav.mavlink.encode) and wait for its ACK."""
    for _ in range(retries + 1):
        port.send(msg)
        ack = wait_ack(port, msg.command, timeout_s)
        if ack is not None:
            return ack
    raise LinkTimeout(f"no COMMAND_ACK for {command_name(msg.command)} after {retries + 1} tries")


def wait_ack(port: MessagePort, command: int, timeout_s: float) -> CommandAck | None:
    """The final COMMAND_ACK for ``command``, or None after ``timeout_s`` of silence."""
    deadline = port.now() + timeout_s
    while True:
        msg = wait_for(
            port, lambda m: m.get_type() == "COMMAND_ACK" and m.command == command, deadline - port.now()
        )
        if msg is None:
            return None
        ack = decode_command_ack(msg)
        if ack.result != MAV_RESULT_IN_PROGRESS:
            return ack
        deadline = max(deadline, port.now() + timeout_s)


def send_maybe_wait(port: MessagePort, msg: Any, wait_s: float | None) -> CommandAck | None:
    """Send a COMMAND_INT; with ``wait_s`` wait that long (one try) for its ACK and return it."""
    if wait_s is None:
        port.send(msg)
        return None
    return command_int(port, msg, timeout_s=wait_s, retries=0)


def set_mode(port: VehiclePort, custom_mode: int, *, timeout_s: float = 3.0) -> CommandAck:
    """MAV_CMD_DO_SET_MODE (param1 = 1, param2 = mode); ProtocolError unless ACCEPTED.

    Up to 5 tries within ``timeout_s``. On a lossy link the command may get through while
    every ACK is lost: a heartbeat in the new mode, heard after the first try, counts as
    the ACK then (LinkTimeout only when neither came)."""
    return _set_mode(port, (encode.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode), custom_mode,
                     arduplane_mode_name(custom_mode), timeout_s)


def set_px4_mode(port: VehiclePort, main: Px4MainMode, sub: int = 0, *, timeout_s: float = 3.0) -> CommandAck:
    """PX4's MAV_CMD_DO_SET_MODE: param1 = 1, param2 = main mode, param3 = sub-mode (for
    AUTO); as ``set_mode``, the heartbeat's ``custom_mode`` (main in bits 16-23, sub in
    24-31) standing in for a lost ACK."""
    custom_mode = px4_custom_mode(main, sub)
    return _set_mode(port, (encode.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, sub), custom_mode,
                     px4_mode_name(custom_mode), timeout_s)


def _set_mode(port: VehiclePort, params: tuple[float, ...], custom_mode: int, name: str,
              timeout_s: float) -> CommandAck:
    started = port.now()
    try:
        ack = command_long(port, encode.MAV_CMD_DO_SET_MODE, params, timeout_s=max(0.2, timeout_s / 5.0),
                           retries=4)
    except LinkTimeout:
        beat = port.latest.get("HEARTBEAT")
        if beat is None or beat.custom_mode != custom_mode or port.age_s("HEARTBEAT") > port.now() - started:
            raise
        log.info("mode %s: no ACK heard, but the heartbeat shows it", name)
        ack = CommandAck(command=encode.MAV_CMD_DO_SET_MODE, result=MAV_RESULT_ACCEPTED)
    if not ack.accepted:
        raise ProtocolError(f"DO_SET_MODE {name} refused: MAV_RESULT_{ack.result_name}")
    log.info("mode %s accepted", name)
    return ack


MAV_CMD_DO_SET_MISSION_CURRENT = 224


def set_mission_current(port: MessagePort, seq: int, *, timeout_s: float = 3.0) -> CommandAck:
    """MAV_CMD_DO_SET_MISSION_CURRENT (param1 = seq): the autopilot's mission continues from
    item ``seq`` when its mission mode runs. ProtocolError unless ACCEPTED."""
    ack = command_long(port, MAV_CMD_DO_SET_MISSION_CURRENT, (float(seq),), timeout_s=max(0.2, timeout_s / 3.0),
                       retries=2)
    if not ack.accepted:
        raise ProtocolError(f"DO_SET_MISSION_CURRENT {seq} refused: MAV_RESULT_{ack.result_name}")
    log.info("mission current item set to %d", seq)
    return ack
