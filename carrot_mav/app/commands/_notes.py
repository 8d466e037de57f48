"""The notes ``check`` shows, for every command that loads a mission file.

A note says what the loader read in a way the file did not spell out (a ``null``
defaulted, QGC's older format converted, rows renumbered) or what the planner did with
the items (a DO_JUMP capped, an item passed over or handed over). ``check`` lists them;
``fly``, ``demo``, ``simulate``, ``compare`` and ``upload`` print them to stderr as
warnings, so that a user sees them whatever the command, and keep them out of the
``--json`` line except as the summary's ``notes`` list (DESIGN.md: a summary carries at
least its listed keys).
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from dataclasses import replace

from carrot_mav.core.flight_metrics import SUMMARY_LIST_MAX
from carrot_mav.core.geo import PointNE
from carrot_mav.core.leg_plan import Plan, plan_legs
from carrot_mav.core.mission import Mission
from carrot_mav.files.config import Config
from carrot_mav.lab.simulate import mission_origin

log = logging.getLogger("carrot_mav.files")


def companion_plan(mission: Mission, config: Config) -> Plan:
    """The legs the companion flies from the mission's start (it hands the landing to the
    autopilot; the offline lab flies it instead)."""
    start = mission.start
    start_point = PointNE(north_m=start.north_m if start else 0.0, east_m=start.east_m if start else 0.0)
    settings = replace(config.sequencer_settings, hand_over_landing=True)
    return plan_legs(mission, mission_origin(mission), settings, start_point, 0.0)


def mission_notes(mission: Mission, more: Iterable[str] = ()) -> list[str]:
    """The loader's notes, then ``more`` (the planner's or the sequencer's), each once."""
    return list(dict.fromkeys([*mission.notes, *more]))


def warn_notes(source: str, notes: Iterable[str]) -> list[str]:
    """Log each note as a warning naming ``source`` (stderr); the notes as a list."""
    notes = list(notes)
    for note in notes:
        log.warning("%s: %s", source, note)
    return notes


def summary_with_notes(summary: dict, notes: Iterable[str]) -> dict:
    """``summary`` whose ``notes`` list starts with ``notes`` (each once; ``notes_count``,
    where the summary has one, counts the added ones too); at most ``SUMMARY_LIST_MAX`` listed."""
    before = list(summary.get("notes") or [])
    merged = list(dict.fromkeys([*notes, *before]))
    summary["notes"] = merged[:SUMMARY_LIST_MAX]
    if "notes_count" in summary:
        summary["notes_count"] = int(summary["notes_count"]) + len(merged) - len(before)
    return summary
