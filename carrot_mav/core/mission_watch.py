"""Noticing that the vehicle's mission changed under the companion (a second ground station
uploading mid-flight), from what the vehicle says about it.

``MissionWatch`` learns the mission's item count and checksum from the first MISSION_CURRENT
that gives them after the companion's own upload or download (``expect``), and says
``changed`` when a later one gives others, or when the vehicle accepted an upload from
someone else (a MISSION_ACK addressed to another system, counted by the link). Pure: the
caller feeds it what the link decoded.
"""

from __future__ import annotations


class MissionWatch:
    """The mission the vehicle holds, as far as its messages show (see the module docstring)."""

    def __init__(self) -> None:
        self.total: int | None = None
        self.mission_id: int | None = None
        self.acks_seen = 0
        """The link's count of others' accepted uploads when last fed."""
        self.changes = 0

    def expect(self, foreign_acks: int) -> None:
        """The companion has just made (uploaded) or read the mission: learn it afresh;
        ``foreign_acks`` is the link's count of others' accepted uploads so far."""
        self.total = self.mission_id = None
        self.acks_seen = foreign_acks

    def observe(self, *, total: int | None, mission_id: int | None, foreign_acks: int) -> bool:
        """Feed one MISSION_CURRENT's count and checksum (None = not given) and the link's
        count of others' accepted uploads; True when the mission changed since ``expect``."""
        changed = foreign_acks > self.acks_seen
        self.acks_seen = foreign_acks
        if total is not None:
            changed |= self.total is not None and total != self.total
            self.total = total
        if mission_id is not None:
            changed |= self.mission_id is not None and mission_id != self.mission_id
            self.mission_id = mission_id
        if changed:
            self.changes += 1
        return changed
