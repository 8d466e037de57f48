"""A leg of a mission, and what leg generation reads and keeps while it makes legs.

``Leg`` is what the sequencer hands out and the laws fly; ``LegDefaults`` is the part of
the sequencer's settings the leg builder reads; ``LegCursor`` is the builder's position
in the mission. The builder itself is carrot_mav.core.legs. Pure data: no I/O.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Protocol

from carrot_mav.core.actions import DoCommand, HandOver
from carrot_mav.core.geo import PointNE
from carrot_mav.core.shapes import Line, Orbit


class LegDefaults(Protocol):
    """The settings leg generation reads (``SequencerSettings`` provides them)."""

    @property
    def acceptance_radius_m(self) -> float:
        """Waypoint acceptance radius when the item gives none [m], > 0."""
        ...

    @property
    def loiter_radius_m(self) -> float:
        """Radius of loiters given radius 0, and of the final orbit [m], > 0."""
        ...

    @property
    def max_jump_repeats(self) -> int | None:
        """Cap on DO_JUMP "repeat forever" (None = no cap)."""
        ...

    @property
    def hand_over_landing(self) -> bool:
        """True: the landing is handed to the autopilot (the companion); False: it is flown."""
        ...


@dataclass(frozen=True, kw_only=True, slots=True)
class AltitudeTarget:
    """A leg's altitude as the mission item gives it: ``value_m`` [m] above ``reference``:
    "home", "amsl" (mean sea level) or "terrain" (the ground below the aircraft)."""

    reference: str
    value_m: float

    def __post_init__(self) -> None:
        if self.reference not in ("home", "amsl", "terrain"):
            raise ValueError(f"reference must be home, amsl or terrain, got {self.reference!r}")


@dataclass(frozen=True, kw_only=True, slots=True)
class Leg:
    """One leg to fly.

    kind: "line" or "orbit"; exactly one of ``line`` / ``orbit`` is set.
    item_seq: the mission item this leg flies to (or around).
    alt_m: altitude above the origin (home) [m]; speed_m_s: speed setpoint or None (cruise).
    exit: "end" (line end), "turns", "time", "alt", "never".
    exit_value: turns [-], seconds [s] or altitude [m] for the orbit exits.
    acceptance_radius_m: line legs end inside this distance of their end.
    reaches_item: finishing this leg reaches ``item_seq`` (False for the line into a loiter).
    actions: DO commands to execute when the leg is entered, in mission order.
    hand_over: on entering this (endless) leg the aircraft is handed to the autopilot.
    landing: the line to a NAV_LAND point, flown by an autopilot as its approach (endless).
    end: the leg flies the end of the mission after the last item (``Mission.end_of_mission``
        "rtl": the autopilot's RTL, a line home and the orbit round it)
    altitude: the altitude as its item gives it, in its own reference, for the autopilot
        (None: ``alt_m`` above home, the start's); ``alt_m`` takes terrain as flat at home.
    """

    index: int
    kind: str
    item_seq: int
    alt_m: float
    line: Line | None = None
    orbit: Orbit | None = None
    speed_m_s: float | None = None
    exit: str = "end"
    exit_value: float = 0.0
    acceptance_radius_m: float = 30.0
    reaches_item: bool = True
    end: bool = False
    actions: tuple[DoCommand, ...] = ()
    hand_over: HandOver | None = None
    landing: bool = False
    altitude: AltitudeTarget | None = None

    @property
    def endless(self) -> bool:
        """The leg never ends (exit "never"): the mission's last leg."""
        return self.exit == "never"

    @property
    def end_point(self) -> PointNE:
        """Where the leg leads: a line's end, an orbit's centre (local metres)."""
        if self.line is not None:
            return self.line.end
        assert self.orbit is not None
        return self.orbit.centre


@dataclass(slots=True)
class LegCursor:
    """Where leg generation stands: previous point, speed, jump counters, the DO commands met
    since the last leg (carrot_mav.core.legs moves it along)."""

    point: PointNE
    alt_m: float
    altitude: AltitudeTarget | None = None
    speed_m_s: float | None = None
    jumps_done: dict[int, int] = field(default_factory=dict)
    capped: bool = False
    actions: list[DoCommand] = field(default_factory=list)

    def attach(self, leg: Leg) -> Leg:
        """``leg`` carrying the DO commands met since the last leg, and the altitude target."""
        if leg.altitude is None and self.altitude is not None:
            leg = replace(leg, altitude=self.altitude)
        if not self.actions:
            return leg
        leg = replace(leg, actions=tuple(self.actions))
        self.actions.clear()
        return leg
