"""Configuration as typed data: the schema's defaults, overridden by a YAML file, then by
mappings (a mission's ``config:``, command-line flags), every value checked.

``Config`` holds one frozen section per YAML section (``config.companion.rate_hz``); the
settings, their defaults, units and ranges are in ``carrot_mav.files.config_schema``. It also
builds the core's parameter objects (``gains``, ``sequencer_settings``, ``l1_params``,
``law_choice``), which take no defaults of their own, so the schema is the only source of a
default. Unknown sections and keys, wrong types and out-of-range values raise ``ConfigError``
naming where (the file and line when YAML gives it) and the key path::

    survey.yaml:12: guidance.lookahead_m: must be > 0, got -3.0

Angles are degrees in YAML (keys ending ``_deg``) and radians in the core objects.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from carrot_mav.core.airframe_plan import AdaptiveSettings
from carrot_mav.core.errors import ConfigError
from carrot_mav.core.guidance import CarrotGains
from carrot_mav.core.l1 import L1Params
from carrot_mav.core.npfg import NpfgParams
from carrot_mav.core.pilot import LawChoice
from carrot_mav.core.plausibility import PlausibilityLimits
from carrot_mav.core.sequencer_settings import SequencerSettings
from carrot_mav.core.vehicle_clock import ClockLimits
from carrot_mav.files.config_schema import (
    SCHEMA,
    SECTIONS,
    AdaptiveSection,
    CompanionSection,
    GuidanceSection,
    L1Section,
    ModelSection,
    PlausibilitySection,
    SequencerSection,
    SimulationSection,
)

__all__ = ["SCHEMA", "Config", "apply_overrides", "law_choice", "load_config"]

Lines = Mapping[tuple[str, ...], int]
"""Line numbers (1-based) in a YAML file by key path: () the document, (section,), (section, key)."""


@dataclass(frozen=True, kw_only=True, slots=True)
class Config:
    """The validated settings, one section per YAML section (``Config()`` = the defaults),
    and the core objects built from them."""

    guidance: GuidanceSection = field(default_factory=GuidanceSection)
    l1: L1Section = field(default_factory=L1Section)
    sequencer: SequencerSection = field(default_factory=SequencerSection)
    adaptive: AdaptiveSection = field(default_factory=AdaptiveSection)
    model: ModelSection = field(default_factory=ModelSection)
    simulation: SimulationSection = field(default_factory=SimulationSection)
    companion: CompanionSection = field(default_factory=CompanionSection)
    plausibility: PlausibilitySection = field(default_factory=PlausibilitySection)

    @property
    def paper_law(self) -> bool:
        """``guidance.law`` is ``carrot-paper``: the paper's law, without this program's refinements."""
        return self.guidance.law == "carrot-paper"

    @property
    def bank_limit_rad(self) -> float:
        """``guidance.bank_limit_deg`` in radians (the law, the sequencer and the model share it)."""
        return math.radians(self.guidance.bank_limit_deg)

    @property
    def gains(self) -> CarrotGains:
        """The carrot chaser's gains; for ``carrot-paper`` the paper's set with this k1, k2 and lookahead."""
        g = self.guidance
        if self.paper_law:
            return CarrotGains.paper(k1=g.k1, k2=g.k2, lookahead_m=g.lookahead_m)
        return CarrotGains(
            lookahead_m=g.lookahead_m,
            lookahead_time_s=g.lookahead_time_s,
            k1=g.k1,
            k2=g.k2,
            orbit_lookahead_rad=math.radians(g.orbit_lookahead_deg),
            bank_limit_rad=self.bank_limit_rad,
            intercept_limit_rad=math.radians(g.intercept_limit_deg),
            curvature_feedforward=g.curvature_feedforward,
            min_ground_speed_m_s=g.min_ground_speed_m_s,
            orbit_tangent=g.orbit_tangent,
            wind_rate_correction=g.wind_rate_correction,
            reversal_upwind=g.reversal_upwind,
            slow_wind_heading=False,  # the adaptive law's (adaptive.slow_wind_heading)
        )

    @property
    def l1_params(self) -> L1Params:
        """ArduPilot's L1 controller's parameters (section ``l1``, the guidance bank limit)."""
        p = self.l1
        return L1Params(period_s=p.period_s, damping=p.damping, xtrack_i_gain=p.xtrack_i_gain,
                        wp_radius_m=p.wp_radius_m, bank_limit_rad=self.bank_limit_rad)

    @property
    def sequencer_settings(self) -> SequencerSettings:
        """The sequencer's settings; the anticipation refinements are off for ``carrot-paper``."""
        s, refined = self.sequencer, not self.paper_law
        return SequencerSettings(
            acceptance_radius_m=s.acceptance_radius_m,
            loiter_radius_m=s.loiter_radius_m,
            turn_anticipation=s.turn_anticipation and refined,
            bank_limit_rad=self.bank_limit_rad,
            cruise_speed_m_s=self.model.cruise_airspeed_m_s,
            max_jump_repeats=s.max_jump_repeats,
            alt_tolerance_m=s.alt_tolerance_m,
            orbit_entry_anticipation=s.orbit_entry_anticipation and refined,
            loiter_exit_alignment=s.loiter_exit_alignment and refined,
            anticipation_max_turn_rad=math.radians(s.anticipation_max_turn_deg),
            anticipation_wind=s.anticipation_wind,
            anticipation_lead_s=s.anticipation_lead_s,
            hand_over_landing=False,  # the companion asks for the hand-over itself
        )

    @property
    def adaptive_settings(self) -> AdaptiveSettings | None:
        """How the ``carrot`` law learns the airframe (section ``adaptive``), None when it does not."""
        a = self.adaptive
        if not a.enabled or self.guidance.law != "carrot":
            return None
        return AdaptiveSettings(enabled=True, roll_tau_s=a.roll_tau_s, turn_efficiency=a.turn_efficiency,
                                efficiency_learn_s=a.efficiency_learn_s, roll_window_s=a.roll_window_s,
                                lead_per_tau=a.lead_per_tau, lookahead_per_tau=a.lookahead_per_tau,
                                capture_m=a.capture_m, orbit_margin=a.orbit_margin,
                                reversal_upwind=a.reversal_upwind, fly_back=a.fly_back,
                                slow_wind_heading=a.slow_wind_heading)

    @property
    def plausibility_limits(self) -> PlausibilityLimits:
        """What telemetry the companion believes; the speed limit defaults to three times the
        cruise airspeed plus the wind limit."""
        p = self.plausibility
        speed = p.max_ground_speed_m_s
        if speed is None:
            speed = 3.0 * self.model.cruise_airspeed_m_s + p.wind_limit_m_s
        return PlausibilityLimits(max_speed_m_s=speed, max_climb_m_s=p.max_climb_m_s,
                                  position_slack_m=p.position_slack_m,
                                  clock=ClockLimits(max_rate=p.max_clock_rate))


def law_choice(config: Config) -> LawChoice:
    """The pilot selection (law, gains, sequencer settings, L1 parameters) of a config."""
    return LawChoice(law=config.guidance.law, gains=config.gains, settings=config.sequencer_settings,
                     l1=config.l1_params, npfg=NpfgParams(bank_limit_rad=config.bank_limit_rad),
                     adaptive=config.adaptive_settings)


def load_config(path: str | Path | None = None, overrides: Mapping | None = None,
                overrides_source: str = "mission config") -> Config:
    """The defaults, then the YAML file at ``path``, then ``overrides`` (a nested mapping such as
    a mission's ``config:``, named ``overrides_source`` in errors)."""
    config = Config()
    if path is not None:
        document, lines = _read_yaml(Path(path))
        config = apply_overrides(config, document, str(path), lines)
    return apply_overrides(config, overrides, overrides_source)


def apply_overrides(config: Config, overrides: Any, source: str, lines: Lines | None = None) -> Config:
    """``config`` with ``overrides`` laid over it: a nested mapping of YAML values
    (``{"guidance": {"k1": 1.5}}``, degrees for ``_deg`` keys); None changes nothing. Every
    value is checked; ``ConfigError`` names ``source``, the line (from ``lines``) and the key path."""
    if overrides is None:
        return config

    def fail(where: tuple[str, ...], message: str) -> ConfigError:
        line = (lines or {}).get(tuple(str(part) for part in where))
        return ConfigError(f"{source}{'' if line is None else f':{line}'}: {message}")

    if not isinstance(overrides, Mapping):
        raise fail((), "the top level must be a mapping of sections")
    sections = {}
    for section, entries in overrides.items():
        if section not in SECTIONS:
            raise fail((section,), f"{section}: unknown section (known: {', '.join(SECTIONS)})")
        if not isinstance(entries, Mapping):
            raise fail((section,), f"{section}: must be a mapping of settings")
        values = {}
        for key, value in entries.items():
            path = f"{section}.{key}"
            if path not in SCHEMA:
                raise fail((section, key), f"{path}: unknown setting")
            try:
                values[key] = SCHEMA[path].checked(value)
            except ValueError as exc:
                raise fail((section, key), f"{path}: {exc}") from None
        sections[section] = replace(getattr(config, section), **values)
    return replace(config, **sections)


def _read_yaml(path: Path) -> tuple[Any, Lines]:
    """The document in the YAML file at ``path`` and the line of each of its keys."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not a UTF-8 text file") from None
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()  # composed, so that each key keeps its line
        document = None if node is None else loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{path}{where}: not valid YAML") from None
    finally:
        loader.dispose()
    return document, ({} if node is None else _key_lines(node))


def _key_lines(root: yaml.Node) -> dict[tuple[str, ...], int]:
    """Line (1-based) of the document, of each section key and of each setting key."""
    lines: dict[tuple[str, ...], int] = {(): root.start_mark.line + 1}
    if isinstance(root, yaml.MappingNode):
        for section_node, entries in root.value:
            section = str(section_node.value)
            lines[(section,)] = section_node.start_mark.line + 1
            if isinstance(entries, yaml.MappingNode):
                for key_node, _ in entries.value:
                    lines[(section, str(key_node.value))] = key_node.start_mark.line + 1
    return lines
