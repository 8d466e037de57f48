"""What happens at a point of a mission besides flying a leg: DO commands and hand-overs.

An autopilot in its guided mode runs no mission items, so the companion runs the DO
commands itself, where the autopilot would have run them: ArduPilot starts the DO items
that follow a navigation item once that item is complete, i.e. when the leg to the next
navigation item begins (AP_Mission). The leg builder (carrot_mav.core.legs) attaches
each item's ``DoCommand`` to that leg; the sequencer hands them out as the legs are
entered. Where the autopilot must fly the mission itself (the landing: DO_LAND_START or
NAV_LAND), the leg carries a ``HandOver``.

This module owns which commands the companion executes (``EXECUTED``), which the
sequencer does itself (``SEQUENCED``), the hand-over points (``HAND_OVER``) and which
items stay unsupported (``unsupported_items``). Pure data: no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from carrot_mav.core.mission import Cmd, Mission, MissionItem, command_name

DO_SET_RELAY = 181
DO_REPEAT_RELAY = 182
DO_SET_SERVO = 183
DO_REPEAT_SERVO = 184
DO_SET_ROI_LOCATION = 195
DO_SET_ROI_NONE = 197
DO_DIGICAM_CONTROL = 203
DO_SET_CAM_TRIGG_DIST = 206
DO_GRIPPER = 211
JUMP_TAG = 600
DO_JUMP_TAG = 601
IMAGE_START_CAPTURE = 2000
IMAGE_STOP_CAPTURE = 2001

EXECUTED = frozenset({
    DO_SET_CAM_TRIGG_DIST, DO_DIGICAM_CONTROL, IMAGE_START_CAPTURE, IMAGE_STOP_CAPTURE,
    DO_SET_SERVO, DO_REPEAT_SERVO, DO_SET_RELAY, DO_REPEAT_RELAY, DO_GRIPPER,
    DO_SET_ROI_LOCATION, DO_SET_ROI_NONE, int(Cmd.DO_CHANGE_SPEED),
})
"""DO commands the companion sends to the autopilot (COMMAND_LONG / COMMAND_INT) in place."""

LOCATED = frozenset({DO_SET_ROI_LOCATION})
"""Executed commands whose params 5-7 are a location: sent as COMMAND_INT in the item's frame."""

SEQUENCED = frozenset({int(Cmd.DO_JUMP), DO_JUMP_TAG, JUMP_TAG})
"""Commands the sequencer carries out itself (jumps and their tags)."""

HAND_OVER = frozenset({int(Cmd.DO_LAND_START), int(Cmd.NAV_LAND)})
"""Items at which the companion hands the aircraft to the autopilot (its landing)."""

FLOWN = frozenset({int(Cmd.NAV_WAYPOINT), int(Cmd.NAV_SPLINE_WAYPOINT), int(Cmd.NAV_LOITER_UNLIM),
                   int(Cmd.NAV_LOITER_TURNS), int(Cmd.NAV_LOITER_TIME), int(Cmd.NAV_LOITER_TO_ALT),
                   int(Cmd.NAV_RETURN_TO_LAUNCH), int(Cmd.NAV_TAKEOFF)})
"""Navigation items the companion flies (take-off: it waits for the autopilot's own)."""

SPEED_TYPE_AIRSPEED = 0
SPEED_TYPE_GROUNDSPEED = 1


@dataclass(frozen=True, kw_only=True, slots=True)
class DoCommand:
    """A mission item to send as a command: ``params`` are the item's p1-p4 then x, y, z
    (degrees and metres for a location), with NaN ("not given") sent as 0; ``frame`` is the
    item's (used for a located command); ``located``: send as COMMAND_INT with the position."""

    seq: int
    command: int
    params: tuple[float, float, float, float, float, float, float]
    frame: int
    located: bool

    @property
    def name(self) -> str:
        """The command's MAV_CMD name (``DO_SET_SERVO``)."""
        return command_name(self.command)


@dataclass(frozen=True, kw_only=True, slots=True)
class HandOver:
    """Where the companion gives the aircraft to the autopilot: the mission item ``seq``
    (``command`` its MAV_CMD) to make current before switching to the mission mode;
    ``reason`` says why ("landing")."""

    seq: int
    command: int
    reason: str

    @property
    def name(self) -> str:
        """The command's MAV_CMD name (``DO_LAND_START``)."""
        return command_name(self.command)


def _given(value: float) -> float:
    return 0.0 if math.isnan(value) else float(value)


def do_command(item: MissionItem) -> DoCommand:
    """The command that executes ``item`` (one of ``EXECUTED``)."""
    params = (*item.params, item.lat_deg, item.lon_deg, item.alt_m)
    return DoCommand(seq=item.seq, command=int(item.command), params=tuple(_given(p) for p in params),  # type: ignore[arg-type]
                     frame=int(item.frame), located=int(item.command) in LOCATED)


def airspeed_change_m_s(item: MissionItem) -> float | None:
    """The new airspeed setpoint of a DO_CHANGE_SPEED [m/s], None when it sets none: a ground
    speed (or another type) is the autopilot's business, and -1 / 0 mean "no change"."""
    speed_type = item.param1
    if not (math.isnan(speed_type) or int(speed_type) == SPEED_TYPE_AIRSPEED):
        return None
    return item.param2 if item.param2 > 0 else None


def jump_tag_target(mission: Mission, tag: float) -> int | None:
    """The seq of the first JUMP_TAG item with ``tag``, None when there is none."""
    for item in mission.items[1:]:
        if int(item.command) == JUMP_TAG and item.param1 == tag:
            return item.seq
    return None


def is_supported(command: int) -> bool:
    """True when the companion flies, executes, sequences or hands over this command."""
    command = int(command)
    return command in FLOWN or command in EXECUTED or command in SEQUENCED or command in HAND_OVER


def unsupported_items(mission: Mission) -> list[MissionItem]:
    """The items (home excepted) that the companion neither flies, executes, sequences nor
    hands over: an autopilot in GUIDED would not run them either, so they do not happen."""
    return [item for item in mission.items[1:] if not is_supported(item.command)]
