"""The config schema: every setting's type, unit, range, default and meaning, in one place.

One frozen dataclass per YAML section (``guidance``, ``l1``, ``sequencer``, ``adaptive``, ``model``,
``simulation``, ``companion``, ``plausibility``); each field is one setting, ``section.key`` in YAML. The field's
annotation is its type (``X | None`` where null is allowed), its default is the program's only
default for it (the core's parameter classes take none; ``carrot_mav.files.config`` builds
them from these sections), and its metadata holds the unit, the range in interval notation
(as error messages print it) or the allowed words, and a one-line doc, the way
``sitl/params.py`` describes the fake vehicle's parameters. Angles are degrees here (keys
ending ``_deg``); the core objects built from them take radians. ``SCHEMA`` lists every
setting by key path; constructing a section checks every value (``ConfigError``).
"""

from __future__ import annotations

import math
import typing
from dataclasses import MISSING, dataclass, field, fields
from typing import Any

from carrot_mav.core.errors import ConfigError
from carrot_mav.core.pilot import LAWS

_KIND_NAMES = {bool: "true or false", float: "a number", int: "an integer", str: "a string"}


@dataclass(frozen=True, kw_only=True, slots=True)
class Setting:
    """One setting as the schema describes it.

    path: ``section.key``; kind: bool, int, float or str; nullable: null is allowed;
    unit: the value's unit ("-" = none); bounds: the allowed numbers in interval notation
    (``> 0``, ``>= 0``, ``(0, 1]``, ``[1, 255]``), None for flags and words; choices: the
    allowed words, None for numbers and flags; default: the default value; doc: its meaning.
    """

    path: str
    kind: type
    nullable: bool
    unit: str
    bounds: str | None
    choices: tuple[str, ...] | None
    default: Any
    doc: str

    @property
    def allowed(self) -> str:
        """What the setting accepts, as the error messages say it (``in (0, 1]``, ``true or false``)."""
        if self.choices is not None:
            text = "one of " + ", ".join(self.choices)
        elif self.bounds is not None:
            text = self.bounds if self.bounds.startswith(">") else f"in {self.bounds}"
        else:
            text = _KIND_NAMES[self.kind]
        return f"{text} or null" if self.nullable else text

    def checked(self, value: Any) -> Any:
        """``value`` as the setting holds it (an integer becomes a float for a number);
        ValueError with the reason (``must be > 0, got -3.0``) if it is not allowed."""
        if value is None and self.nullable:
            return None
        if self.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, self.kind) or (isinstance(value, bool) and self.kind is not bool):
            kinds = _KIND_NAMES[self.kind] + (" or null" if self.nullable else "")
            raise ValueError(f"must be {kinds}, got {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"must be finite, got {value!r}")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"must be {self.allowed}, got {value!r}")
        if self.bounds is not None and not _within(value, self.bounds):
            raise ValueError(f"must be {self.allowed}, got {value!r}")
        return value


def _within(value: Any, bounds: str) -> bool:
    """``value`` in ``bounds`` (``> a``, ``>= a``, or an interval ``(a, b]`` with [ ] or ( ))."""
    if bounds.startswith(">="):
        return value >= float(bounds[2:])
    if bounds.startswith(">"):
        return value > float(bounds[1:])
    low, high = (float(part) for part in bounds[1:-1].split(","))
    above = value >= low if bounds[0] == "[" else value > low
    below = value <= high if bounds[-1] == "]" else value < high
    return above and below


def _num(default: float | None, unit: str, bounds: str, doc: str) -> Any:
    return field(default=default, metadata={"unit": unit, "bounds": bounds, "doc": doc})


def _flag(default: bool, doc: str) -> Any:
    return field(default=default, metadata={"unit": "-", "doc": doc})


def _word(default: str, choices: tuple[str, ...], doc: str) -> Any:
    return field(default=default, metadata={"unit": "-", "choices": choices, "doc": doc})


class _Section:
    """What every section shares: its values are checked when it is built."""

    __slots__ = ()

    def __post_init__(self) -> None:
        for spec in settings_of(type(self)):
            name = spec.path.partition(".")[2]
            try:
                value = spec.checked(getattr(self, name))
            except ValueError as exc:
                raise ConfigError(f"{spec.path}: {exc}") from None
            object.__setattr__(self, name, value)


@dataclass(frozen=True, kw_only=True, slots=True)
class GuidanceSection(_Section):
    """``guidance``: which law flies the legs, and the carrot chaser's gains and limits."""

    law: str = _word("carrot", LAWS, "the law: carrot, carrot-paper, l1 (ArduPilot's L1, section l1) or npfg (PX4's)")
    lookahead_m: float = _num(20.0, "m", "> 0", "delta: VTP distance ahead of the projection (the minimum)")
    lookahead_time_s: float = _num(1.8, "s", ">= 0", "delta >= this many seconds of ground speed; 0 = fixed")
    k1: float = _num(1.0, "1/s", "> 0", "heading-error gain")
    k2: float = _num(0.0, "1/s^2", ">= 0", "cross-track gain; 0 = the paper's basic law")
    orbit_lookahead_deg: float = _num(30.0, "deg", "(0, 90]", "lambda: VTP angle ahead on a loiter circle")
    bank_limit_deg: float = _num(45.0, "deg", "(0, 80]", "bank limit: |u| <= g tan(bank)")
    intercept_limit_deg: float = _num(60.0, "deg", "(0, 180]", "largest desired angle to the track; 180 = none")
    curvature_feedforward: bool = _flag(True, "add V^2/r on orbits")
    min_ground_speed_m_s: float = _num(1.5, "m/s", ">= 0", "below this, steer the heading instead of the course")
    orbit_tangent: bool = _flag(True, "orbits: tangent course + atan(e_r/delta) within the intercept limit")
    wind_rate_correction: bool = _flag(True, "turn rate u/(V_air cos crab) instead of u/V_ground")
    reversal_upwind: bool = _flag(False, "beyond 150 deg of course error, turn toward the wind's side")


@dataclass(frozen=True, kw_only=True, slots=True)
class L1Section(_Section):
    """``l1``: the L1 baseline (``guidance.law: l1``), with ArduPlane's defaults."""

    period_s: float = _num(17.0, "s", "> 0", "NAVL1_PERIOD")
    damping: float = _num(0.75, "-", "(0, 2]", "NAVL1_DAMPING")
    xtrack_i_gain: float = _num(0.02, "1/s", ">= 0", "NAVL1_XTRACK_I")
    wp_radius_m: float = _num(90.0, "m", "> 0", "WP_RADIUS: the largest turn distance")


@dataclass(frozen=True, kw_only=True, slots=True)
class SequencerSection(_Section):
    """``sequencer``: how mission items become legs and when a leg ends."""

    acceptance_radius_m: float = _num(30.0, "m", "> 0", "waypoint acceptance radius when the item gives none")
    loiter_radius_m: float = _num(80.0, "m", "> 0", "loiter radius when an item gives 0, and the final orbit")
    turn_anticipation: bool = _flag(True, "start turns r*tan(dchi/2) before the corner")
    max_jump_repeats: int | None = _num(1, "-", ">= 0",
                                        "cap on DO_JUMP 'repeat forever' (-1) in simulation; null = no cap")
    alt_tolerance_m: float = _num(5.0, "m", "> 0", "LOITER_TO_ALT is done within this of its altitude")
    orbit_entry_anticipation: bool = _flag(True, "end a line into a loiter / RTL orbit within r + turn radius")
    loiter_exit_alignment: bool = _flag(True, "leave a loiter where the next line leaves the circle")
    anticipation_max_turn_deg: float = _num(150.0, "deg", "(0, 175]", "turn anticipation r*tan(min(turn, this)/2)")
    anticipation_wind: bool = _flag(True, "anticipation for the turn through the estimated wind")
    anticipation_lead_s: float = _num(0.5, "s", ">= 0", "start anticipated turns this much earlier (roll-in)")


@dataclass(frozen=True, kw_only=True, slots=True)
class AdaptiveSection(_Section):
    """``adaptive``: the carrot law learning the airframe it flies (carrot_mav.core.airframe_plan)."""

    enabled: bool = _flag(True, "carrot: learn roll lag and turn efficiency in flight and plan turns from them")
    roll_tau_s: float = _num(0.5, "s", "(0, 3]", "nominal roll time constant: the estimate starts here")
    turn_efficiency: float = _num(1.0, "-", "(0, 1.5]", "nominal achieved / ideal turn rate: the estimate starts "
                                                       "here (the companion: companion.planning_turn_efficiency)")
    efficiency_learn_s: float = _num(5.0, "s", "> 0", "filter time of the turn efficiency estimate")
    roll_window_s: float = _num(30.0, "s", "> 0", "memory of the roll fit, in seconds of turning")
    lead_per_tau: float = _num(1.0, "-", ">= 0", "turn lead = this x roll tau x ground speed")
    lookahead_per_tau: float = _num(3.6, "-", ">= 0", "lookahead time at least this x roll tau")
    capture_m: float = _num(10.0, "m", "> 0", "a line's end is anticipated only once within max(this, 0.1 R) of it")
    orbit_margin: float = _num(1.0, "-", "[1, 5]", "orbits flown no tighter than this x the minimum turn radius")
    reversal_upwind: bool = _flag(True, "in a reversal (course error > 150 deg) turn toward the wind's side")
    slow_wind_heading: bool = _flag(True, "below guidance.min_ground_speed_m_s steer the heading that flies the "
                                          "desired course in the estimated wind")
    fly_back: bool = _flag(False, "a line ending with its waypoint not reached but reachable by a turn: "
                                          "fly back to it (off: on the grid it costs more path error than it saves)")


@dataclass(frozen=True, kw_only=True, slots=True)
class ModelSection(_Section):
    """``model``: the point-mass airframe the offline lab flies."""

    cruise_airspeed_m_s: float = _num(22.0, "m/s", "> 0", "airspeed at start and without DO_CHANGE_SPEED")
    bank_tau_s: float = _num(0.5, "s", ">= 0", "bank response time constant; 0 = instant (the paper)")
    turn_efficiency: float = _num(1.0, "-", "(0, 1]", "achieved / ideal coordinated turn rate")
    alt_tau_s: float = _num(3.0, "s", "> 0", "altitude response time constant")
    climb_rate_max_m_s: float = _num(5.0, "m/s", "> 0", "climb and sink limit")
    airspeed_tau_s: float = _num(2.0, "s", "> 0", "airspeed response time constant")


@dataclass(frozen=True, kw_only=True, slots=True)
class SimulationSection(_Section):
    """``simulation``: the offline lab's clock."""

    dt_s: float = _num(0.05, "s", "(0, 1]", "control and integration step")
    max_time_s: float = _num(3600.0, "s", "> 0", "a simulation stops here if not complete")
    settle_time_s: float = _num(30.0, "s", ">= 0", "time flown on the final endless leg before stopping")
    end_of_mission: str = _word("rtl", ("rtl", "orbit"),
                                "after the last item: rtl (ArduPlane's AUTO: a line home and its loiter) "
                                "or orbit (an orbit round the last point)")
    law_inputs: str = _word("estimated", ("estimated", "truth"),
                            "what the law is fed: estimated (noisy sensors and the estimated wind, "
                            "carrot_mav.lab.sensors) or truth (the model's exact state and wind)")
    sensor_seed: int = _num(0, "-", ">= 0", "seed of the simulated sensor noise (law_inputs: estimated)")


@dataclass(frozen=True, kw_only=True, slots=True)
class CompanionSection(_Section):
    """``companion``: the live loop over MAVLink."""

    rate_hz: float = _num(20.0, "Hz", "(0, 100]", "control rate: telemetry requested and setpoints sent")
    stale_timeout_s: float = _num(1.0, "s", "> 0", "never command from telemetry older than this")
    output: str = _word("auto", ("auto", "yaw-rate", "attitude", "heading", "course"),
                        "output profile: auto, yaw-rate, attitude, heading or course")
    resume_after_pilot: bool = _flag(False, "resume following when GUIDED comes back after a pilot's mode change")
    on_exit: str = _word("none", ("none", "loiter", "rtl"), "mode handed back on exit: none, loiter or rtl")
    component_id: int = _num(191, "-", "[1, 255]", "our MAVLink component id")
    heartbeat_timeout_s: float = _num(10.0, "s", "> 0", "give up waiting for the autopilot after this")
    turn_rate_gain: float = _num(0.5, "1/s", ">= 0", "attitude, course profiles: integral gain on the turn-rate error")
    turn_trim_limit: float = _num(0.6, "-", "[0, 1)", "attitude, course profiles: largest correction of bank or lead")
    course_time_constant_s: float = _num(
        2.0, "s", "> 0", "course profile: the autopilot's bearing loop, course rate = bearing error / this (PX4)")
    planning_turn_efficiency: float | None = _num(
        None, "-", "(0, 1]", "turn rate the law plans with / ideal; null = by autopilot (ArduPilot 0.74, else 1)")
    takeoff_safe_alt_m: float = _num(30.0, "m", "> 0",
                                     "after an autopilot take-off, take GUIDED (PX4: OFFBOARD) only this high "
                                     "above home or higher")
    mission_end: str = _word("auto", ("auto", "orbit", "rtl"),
                             "after the last item (no landing): auto = as the autopilot's AUTO does "
                             "(ArduPilot: RTL; PX4: AUTO.LOITER; else orbit), orbit the last point, or rtl")


@dataclass(frozen=True, kw_only=True, slots=True)
class PlausibilitySection(_Section):
    """``plausibility``: what telemetry the companion believes (carrot_mav.core.plausibility)."""

    max_ground_speed_m_s: float | None = _num(
        None, "m/s", "> 0", "largest believable ground speed and airspeed; null = 3 x cruise + wind limit")
    wind_limit_m_s: float = _num(30.0, "m/s", ">= 0", "the strongest wind the airframe is flown in")
    max_climb_m_s: float = _num(60.0, "m/s", "> 0", "largest believable vertical speed")
    position_slack_m: float = _num(30.0, "m", ">= 0", "position noise allowed on top of max speed x time")
    max_clock_rate: float = _num(200.0, "-", ">= 1", "vehicle seconds per wall second at most (sitl --speedup)")


SECTIONS: dict[str, type[_Section]] = {
    "guidance": GuidanceSection, "l1": L1Section, "sequencer": SequencerSection, "adaptive": AdaptiveSection,
    "model": ModelSection,
    "simulation": SimulationSection, "companion": CompanionSection, "plausibility": PlausibilitySection,
}
"""Section name -> its class, in file order."""

_BY_CLASS: dict[type, tuple[Setting, ...]] = {}


def settings_of(section: type) -> tuple[Setting, ...]:
    """The settings of a section class, in field order."""
    found = _BY_CLASS.get(section)
    if found is None:
        name = next(n for n, cls in SECTIONS.items() if cls is section)
        hints = typing.get_type_hints(section)
        found = tuple(_setting(name, f.name, hints[f.name], f.default, f.metadata) for f in fields(section))
        _BY_CLASS[section] = found
    return found


def _setting(section: str, key: str, hint: Any, default: Any, meta: Any) -> Setting:
    kinds = [k for k in typing.get_args(hint) if k is not type(None)] or [hint]
    assert len(kinds) == 1 and default is not MISSING, f"{section}.{key}: one type and a default"
    return Setting(path=f"{section}.{key}", kind=kinds[0], nullable=type(None) in typing.get_args(hint),
                   unit=meta["unit"], bounds=meta.get("bounds"), choices=meta.get("choices"), default=default,
                   doc=meta["doc"])


SCHEMA: dict[str, Setting] = {spec.path: spec for cls in SECTIONS.values() for spec in settings_of(cls)}
"""Every setting by key path (``guidance.lookahead_m``), in file order."""
