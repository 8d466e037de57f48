"""A pilot = a sequencer plus the law that flies its legs, chosen by name.

``LAWS`` is the one list of law names (the config, the command line and compare use it).
``carrot`` and ``carrot-paper`` use the plain sequencer and the carrot chaser (``carrot``
with the strong-wind hold of carrot_mav.core.strong_wind; ``carrot-paper`` is the paper's
law as it stands); ``l1`` uses ArduPlane's waypoint switching (``L1Sequencer``) and its L1
controller; ``npfg`` the NPFG-like follower that stands in for PX4's mission mode
(carrot_mav.core.npfg), with PX4's waypoint switching.
Shared by the offline simulator, the companion's follower and the fake vehicle's AUTO,
so that a law behaves the same in all three. Pure: no clock, no I/O.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

from carrot_mav.core.geo import GeoPoint, PointNE
from carrot_mav.core.guidance import CarrotGains, Guidance, NavState, follow_line, follow_orbit
from carrot_mav.core.l1 import L1Params
from carrot_mav.core.l1_pilot import L1Pilot, L1Sequencer
from carrot_mav.core.legs import Leg
from carrot_mav.core.mission import Mission
from carrot_mav.core.npfg import NpfgParams, NpfgSwitching, follow_leg
from carrot_mav.core.sequencer import Sequencer, SequencerSettings
from carrot_mav.core.strong_wind import WindHold

LAWS = ("carrot", "carrot-paper", "l1", "npfg")
"""The guidance laws, by name: the carrot chaser with our defaults, with the paper's, ArduPilot's L1,
and the NPFG-like stand-in for PX4's own mission mode."""

Steer = Callable[[NavState, Leg, float], Guidance]
"""(nav, active leg, time_s) -> the law's output."""


@dataclass(frozen=True, kw_only=True, slots=True)
class LawChoice:
    """Everything that selects and tunes a law (``npfg``: the NPFG tuning, PX4's defaults
    unless given)."""

    law: str
    gains: CarrotGains
    settings: SequencerSettings
    l1: L1Params
    npfg: NpfgParams = NpfgParams()

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ValueError(f"law must be one of {', '.join(LAWS)}, got {self.law!r}")


def make_pilot(mission: Mission, origin: GeoPoint, choice: LawChoice, *, start: PointNE,
               start_alt_m: float, start_seq: int = 1) -> tuple[Sequencer, Steer]:
    """The sequencer (flying from item ``start_seq``) and the steering function for ``choice.law``."""
    if choice.law == "l1":
        # the carrot-only switching options do not apply to it (ArduPlane's own loiter exit,
        # lined up with the next waypoint, is the L1 sequencer's)
        settings = replace(choice.settings, turn_anticipation=False, orbit_entry_anticipation=False,
                           loiter_exit_alignment=False, anticipation_wind=False)
        l1_sequencer = L1Sequencer(mission, origin, settings, start=start, start_alt_m=start_alt_m,
                                   start_seq=start_seq, l1=choice.l1)
        pilot = L1Pilot(choice.l1)
        return l1_sequencer, lambda nav, leg, t: pilot.guide(nav, leg, l1_sequencer.peek_next(), t)
    if choice.law == "npfg":
        return _npfg_pilot(mission, origin, choice, start=start, start_alt_m=start_alt_m, start_seq=start_seq)
    sequencer = Sequencer(mission, origin, choice.settings, start=start, start_alt_m=start_alt_m,
                          start_seq=start_seq)
    return sequencer, CarrotPilot(choice.gains, strong_wind=choice.law == "carrot")


class CarrotPilot:
    """The carrot chaser as a ``Steer``, with the strong-wind hold when ``strong_wind``
    (``hold``: the ``WindHold``, or None)."""

    def __init__(self, gains: CarrotGains, *, strong_wind: bool) -> None:
        self.gains = gains
        self.hold = WindHold(k1=gains.k1, accel_limit_m_s2=gains.accel_limit_m_s2) if strong_wind else None

    def __call__(self, nav: NavState, leg: Leg, time_s: float) -> Guidance:
        """The law's output for ``leg`` at ``time_s`` [s] (held when the wind says so)."""
        guidance = carrot_steer(nav, leg, self.gains)
        if self.hold is None:
            return guidance
        return self.hold.apply(nav, guidance, time_s, leg.line.end if leg.line is not None else None)


def wind_hold_of(steer: Steer) -> WindHold | None:
    """The strong-wind hold inside a steering function from ``make_pilot``, if it has one."""
    return steer.hold if isinstance(steer, CarrotPilot) else None


def carrot_steer(nav: NavState, leg: Leg, gains: CarrotGains) -> Guidance:
    """The carrot chaser for the leg's shape."""
    if leg.line is not None:
        return follow_line(nav, leg.line, gains)
    assert leg.orbit is not None
    return follow_orbit(nav, leg.orbit, gains)


def _npfg_pilot(mission: Mission, origin: GeoPoint, choice: LawChoice, *, start: PointNE, start_alt_m: float,
                start_seq: int) -> tuple[Sequencer, Steer]:
    """PX4's way: no turn anticipation, NPFG's switch distance, NPFG on every leg."""
    settings = replace(choice.settings, turn_anticipation=False, orbit_entry_anticipation=False,
                       loiter_exit_alignment=False, anticipation_wind=False)
    params = choice.npfg
    sequencer = Sequencer(mission, origin, settings, start=start, start_alt_m=start_alt_m, start_seq=start_seq,
                          switching=NpfgSwitching(params))
    return sequencer, lambda nav, leg, t: follow_leg(nav, leg, params)
