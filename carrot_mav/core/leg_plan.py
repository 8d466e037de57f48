"""A dry run of the leg builder (carrot_mav.core.legs): every leg a mission gives, jumps
unrolled, with the builder's notes, for checks and reports before a flight (``plan_legs``).
A jump repeating forever with no cap is cut at ``_MAX_DRY_RUN_LEGS`` legs and reported as not
finite. Pure: no clock, no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass

from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.leg import Leg, LegDefaults
from carrot_mav.core.legs import LegBuilder
from carrot_mav.core.mission import Mission

_MAX_DRY_RUN_LEGS = 100_000


@dataclass(frozen=True, kw_only=True, slots=True)
class Plan:
    """A dry run of the leg builder: every leg (jumps unrolled), whether the list is
    complete (False only for a jump repeating forever with no cap), the notes."""

    legs: tuple[Leg, ...]
    finite: bool
    notes: tuple[str, ...]
    capped: bool


def plan_legs(mission: Mission, origin: GeoPoint, settings: LegDefaults, start: PointNE,
              start_alt_m: float, first_seq: int = 1) -> Plan:
    """Dry-run the mission from ``start`` (flying from item ``first_seq``) and collect its legs."""
    builder = LegBuilder(mission, origin, settings)
    legs: list[Leg] = []
    finite = True
    for leg in builder.legs(start, start_alt_m, first_seq):
        legs.append(leg)
        if len(legs) >= _MAX_DRY_RUN_LEGS:
            finite = False
            break
    return Plan(legs=tuple(legs), finite=finite, notes=tuple(builder.notes), capped=builder.capped)
