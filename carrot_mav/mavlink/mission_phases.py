"""The phases of one mission-protocol transaction (``mission_client.MissionClient``) and what
the client says when a phase runs out of tries.

The client's transition table is keyed by (phase, message type); ``ACTIVE`` are the phases
in which a transaction runs (its messages are awaited and its timeouts count). Pure.
"""

from __future__ import annotations

from enum import Enum


class Phase(Enum):
    """Where the client is in its transaction (the keys of the transition table)."""

    IDLE = "idle"
    AWAIT_FIRST_REQUEST = "await_first_request"  # upload: MISSION_COUNT sent
    UPLOADING = "uploading"  # upload: the vehicle is pulling items
    AWAIT_COUNT = "await_count"  # download: MISSION_REQUEST_LIST sent
    DOWNLOADING = "downloading"  # download: we are pulling items
    CLEARING = "clearing"  # MISSION_CLEAR_ALL sent
    DONE = "done"
    FAILED = "failed"


ACTIVE = frozenset({Phase.AWAIT_FIRST_REQUEST, Phase.UPLOADING, Phase.AWAIT_COUNT, Phase.DOWNLOADING, Phase.CLEARING})
"""Phases in which a transaction is running (messages are awaited, timeouts count)."""


def stalled(phase: Phase, *, highest_requested: int, received: int) -> str:
    """What did not come in ``phase`` when its tries ran out (for the LinkTimeout's text)."""
    return {
        Phase.AWAIT_FIRST_REQUEST: "no MISSION_REQUEST for MISSION_COUNT",
        Phase.UPLOADING: f"upload stalled after item {highest_requested}",
        Phase.AWAIT_COUNT: "no MISSION_COUNT for MISSION_REQUEST_LIST",
        Phase.DOWNLOADING: f"no item {received}",
        Phase.CLEARING: "no MISSION_ACK for MISSION_CLEAR_ALL",
    }[phase]
