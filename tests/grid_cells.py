"""Flying one evaluation-grid cell in a test, with the checks every such test makes first."""

from __future__ import annotations

from typing import Any

from carrot_mav.lab.grid import Cell, fly_cell


def fly_clean(cell: Cell) -> dict[str, Any]:
    """The grid record of ``cell`` (carrot and the faithful L1 on the simulator), after checking
    that it flew without error and that carrot completed the mission, skipped no waypoint and did
    not diverge."""
    record = fly_cell(cell)
    assert "error" not in record, record
    assert record["law_missed"] == 0 and record["law_completed"] and not record["law_diverged"], record
    return record
