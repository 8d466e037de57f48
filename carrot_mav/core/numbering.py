"""Mission numbering with and without a home item.

The files and ArduPilot number a mission with home as item 0 and the mission as items
1..N (DESIGN.md). PX4 has no home item: its item 0 is the first mission item. The two
conversions here are the only place that knows it: the items are renumbered and each
DO_JUMP's target (param1, an item seq) moves with them. Pure: no I/O.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from carrot_mav.core.mission import Cmd, MissionItem


def _shifted(item: MissionItem, seq: int, offset: int) -> MissionItem:
    moved = item.with_seq(seq)
    if item.command == Cmd.DO_JUMP:
        moved = replace(moved, param1=item.param1 + offset)
    return moved


def without_home(items: Sequence[MissionItem]) -> tuple[MissionItem, ...]:
    """Home-first items (item 0 = home) as PX4 numbers them: home dropped, item k -> k - 1,
    DO_JUMP targets likewise (a jump to home itself would go to -1: ValueError)."""
    out = []
    for seq, item in enumerate(items[1:]):
        if item.command == Cmd.DO_JUMP and item.param1 < 1:
            raise ValueError(f"item {item.seq}: DO_JUMP to item {item.param1:g} has no place without a home item")
        out.append(_shifted(item, seq, -1))
    return tuple(out)


def with_home(items: Sequence[MissionItem], home: MissionItem) -> tuple[MissionItem, ...]:
    """PX4-numbered items (item 0 = the first mission item) with ``home`` put in as item 0:
    item k -> k + 1, DO_JUMP targets likewise."""
    return (home.with_seq(0), *(_shifted(item, seq + 1, 1) for seq, item in enumerate(items)))
