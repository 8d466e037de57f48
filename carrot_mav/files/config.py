"""Configuration: packaged defaults (defaults.yaml) overridden by user files, validated.

Unknown keys, wrong types and out-of-range values raise ``ConfigError`` naming the
key path (``guidance.lookahead_m: must be > 0, got -3``). Angles are degrees in YAML
(keys ending ``_deg``) and radians in the objects built from it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from carrot_mav.core.errors import ConfigError
from carrot_mav.core.guidance import CarrotGains
from carrot_mav.core.l1 import L1Params
from carrot_mav.core.sequencer import SequencerSettings

_POSITIVE = (lambda v: v > 0, "must be > 0")
_NON_NEGATIVE = (lambda v: v >= 0, "must be >= 0")
_FRACTION = (lambda v: 0 < v <= 1, "must be in (0, 1]")
_ANGLE_180 = (lambda v: 0 < v <= 180, "must be in (0, 180]")
_BANK = (lambda v: 0 < v <= 80, "must be in (0, 80]")

# key path -> (type, (check, message) or None, allowed values or None)
SCHEMA: dict[str, tuple[type | tuple[type, ...], Any, tuple | None]] = {
    "guidance.law": (str, None, ("carrot", "carrot-paper", "l1")),
    "guidance.lookahead_m": (float, _POSITIVE, None),
    "guidance.lookahead_time_s": (float, _NON_NEGATIVE, None),
    "guidance.k1": (float, _POSITIVE, None),
    "guidance.k2": (float, _NON_NEGATIVE, None),
    "guidance.orbit_lookahead_deg": (float, (lambda v: 0 < v <= 90, "must be in (0, 90]"), None),
    "guidance.bank_limit_deg": (float, _BANK, None),
    "guidance.intercept_limit_deg": (float, _ANGLE_180, None),
    "guidance.curvature_feedforward": (bool, None, None),
    "guidance.min_ground_speed_m_s": (float, _NON_NEGATIVE, None),
    "guidance.orbit_tangent": (bool, None, None),
    "guidance.wind_rate_correction": (bool, None, None),
    "guidance.reversal_upwind": (bool, None, None),
    "l1.period_s": (float, _POSITIVE, None),
    "l1.damping": (float, (lambda v: 0 < v <= 2, "must be in (0, 2]"), None),
    "l1.xtrack_i_gain": (float, _NON_NEGATIVE, None),
    "l1.wp_radius_m": (float, _POSITIVE, None),
    "sequencer.acceptance_radius_m": (float, _POSITIVE, None),
    "sequencer.loiter_radius_m": (float, _POSITIVE, None),
    "sequencer.turn_anticipation": (bool, None, None),
    "sequencer.max_jump_repeats": ((int, type(None)), (lambda v: v is None or v >= 0, "must be >= 0 or null"),
                                   None),
    "sequencer.alt_tolerance_m": (float, _POSITIVE, None),
    "sequencer.orbit_entry_anticipation": (bool, None, None),
    "sequencer.loiter_exit_alignment": (bool, None, None),
    "sequencer.anticipation_wind": (bool, None, None),
    "sequencer.anticipation_lead_s": (float, _NON_NEGATIVE, None),
    "sequencer.anticipation_max_turn_deg": (float, (lambda v: 0 < v <= 175, "must be in (0, 175]"), None),
    "model.cruise_airspeed_m_s": (float, _POSITIVE, None),
    "model.bank_tau_s": (float, _NON_NEGATIVE, None),
    "model.turn_efficiency": (float, _FRACTION, None),
    "model.alt_tau_s": (float, _POSITIVE, None),
    "model.climb_rate_max_m_s": (float, _POSITIVE, None),
    "model.airspeed_tau_s": (float, _POSITIVE, None),
    "simulation.dt_s": (float, (lambda v: 0 < v <= 1, "must be in (0, 1]"), None),
    "simulation.max_time_s": (float, _POSITIVE, None),
    "simulation.settle_time_s": (float, _NON_NEGATIVE, None),
    "companion.rate_hz": (float, (lambda v: 0 < v <= 100, "must be in (0, 100]"), None),
    "companion.stale_timeout_s": (float, _POSITIVE, None),
    "companion.output": (str, None, ("auto", "yaw-rate", "attitude", "heading")),
    "companion.resume_after_pilot": (bool, None, None),
    "companion.on_exit": (str, None, ("none", "loiter", "rtl")),
    "companion.component_id": (int, (lambda v: 1 <= v <= 255, "must be in [1, 255]"), None),
    "companion.heartbeat_timeout_s": (float, _POSITIVE, None),
    "companion.turn_rate_gain": (float, _NON_NEGATIVE, None),
    "companion.turn_trim_limit": (float, (lambda v: 0 <= v < 1, "must be in [0, 1)"), None),
    "companion.planning_turn_efficiency": ((float, type(None)),
                                           (lambda v: v is None or 0 < v <= 1, "must be in (0, 1] or null"), None),
}


@dataclass(frozen=True, kw_only=True, slots=True)
class Config:
    """The validated settings: a nested mapping of plain values (``values``) plus the
    objects the core takes, built from it."""

    values: Mapping[str, Mapping[str, Any]]

    def get(self, path: str) -> Any:
        section, key = path.split(".")
        return self.values[section][key]

    @property
    def gains(self) -> CarrotGains:
        g = self.values["guidance"]
        if g["law"] == "carrot-paper":
            return CarrotGains.paper(k1=g["k1"], k2=g["k2"], lookahead_m=g["lookahead_m"])
        return CarrotGains(
            lookahead_m=g["lookahead_m"],
            lookahead_time_s=g["lookahead_time_s"],
            k1=g["k1"],
            k2=g["k2"],
            orbit_lookahead_rad=math.radians(g["orbit_lookahead_deg"]),
            bank_limit_rad=math.radians(g["bank_limit_deg"]),
            intercept_limit_rad=math.radians(g["intercept_limit_deg"]),
            curvature_feedforward=g["curvature_feedforward"],
            min_ground_speed_m_s=g["min_ground_speed_m_s"],
            orbit_tangent=g["orbit_tangent"],
            wind_rate_correction=g["wind_rate_correction"],
            reversal_upwind=g["reversal_upwind"],
        )

    @property
    def l1(self) -> L1Params:
        p = self.values["l1"]
        return L1Params(period_s=p["period_s"], damping=p["damping"], xtrack_i_gain=p["xtrack_i_gain"],
                        wp_radius_m=p["wp_radius_m"],
                        bank_limit_rad=math.radians(self.values["guidance"]["bank_limit_deg"]))

    @property
    def sequencer(self) -> SequencerSettings:
        s = self.values["sequencer"]
        anticipation = s["turn_anticipation"] and self.values["guidance"]["law"] != "carrot-paper"
        return SequencerSettings(
            acceptance_radius_m=s["acceptance_radius_m"],
            loiter_radius_m=s["loiter_radius_m"],
            turn_anticipation=anticipation,
            bank_limit_rad=math.radians(self.values["guidance"]["bank_limit_deg"]),
            cruise_speed_m_s=self.values["model"]["cruise_airspeed_m_s"],
            max_jump_repeats=s["max_jump_repeats"],
            alt_tolerance_m=s["alt_tolerance_m"],
            orbit_entry_anticipation=s["orbit_entry_anticipation"] and self.values["guidance"]["law"] != "carrot-paper",
            loiter_exit_alignment=s["loiter_exit_alignment"] and self.values["guidance"]["law"] != "carrot-paper",
            anticipation_max_turn_rad=math.radians(s["anticipation_max_turn_deg"]),
            anticipation_wind=s["anticipation_wind"],
            anticipation_lead_s=s["anticipation_lead_s"],
        )


def default_values() -> dict[str, dict[str, Any]]:
    text = resources.files("carrot_mav.files").joinpath("defaults.yaml").read_text(encoding="utf-8")
    return yaml.safe_load(text)


def _merge(base: dict[str, dict[str, Any]], overrides: Any, source: str) -> None:
    if overrides is None:
        return
    if not isinstance(overrides, Mapping):
        raise ConfigError(f"{source}: the top level must be a mapping of sections")
    for section, entries in overrides.items():
        if section not in base:
            raise ConfigError(f"{section}: unknown section (known: {', '.join(base)}) in {source}")
        if not isinstance(entries, Mapping):
            raise ConfigError(f"{section}: must be a mapping of settings in {source}")
        for key, value in entries.items():
            path = f"{section}.{key}"
            if path not in SCHEMA:
                raise ConfigError(f"{path}: unknown setting in {source}")
            base[section][key] = _validated(path, value, source)


def _validated(path: str, value: Any, source: str) -> Any:
    kind, check, allowed = SCHEMA[path]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if float in kinds and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if isinstance(value, bool) and bool not in kinds:
        raise ConfigError(f"{path}: must be {_kind_name(kinds)}, got {value!r} in {source}")
    if not isinstance(value, kinds):
        raise ConfigError(f"{path}: must be {_kind_name(kinds)}, got {value!r} in {source}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{path}: must be finite, got {value!r} in {source}")
    if allowed is not None and value not in allowed:
        raise ConfigError(f"{path}: must be one of {', '.join(allowed)}, got {value!r} in {source}")
    if check is not None and not check[0](value):
        raise ConfigError(f"{path}: {check[1]}, got {value!r} in {source}")
    return value


def _kind_name(kinds: tuple[type, ...]) -> str:
    names = {bool: "true or false", float: "a number", int: "an integer", str: "a string",
             type(None): "null"}
    return " or ".join(names.get(k, k.__name__) for k in kinds)


def load_config(path: str | Path | None = None, overrides: Mapping | None = None,
                overrides_source: str = "mission config") -> Config:
    """Defaults, then the file at ``path``, then ``overrides`` (e.g. a mission's ``config:``)."""
    values = default_values()
    if path is not None:
        try:
            text = Path(path).read_text(encoding="utf-8")
            loaded = yaml.safe_load(text)
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
        except UnicodeDecodeError:
            raise ConfigError(f"{path}: not a UTF-8 text file") from None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f":{mark.line + 1}" if mark is not None else ""
            raise ConfigError(f"{path}{where}: not valid YAML") from None
        _merge(values, loaded, str(path))
    _merge(values, overrides, overrides_source)
    return Config(values=values)


def law_choice(config: Config):
    """The pilot selection (law, gains, sequencer settings, L1 parameters) of a config."""
    from carrot_mav.core.pilot import LawChoice

    return LawChoice(law=config.get("guidance.law"), gains=config.gains, settings=config.sequencer, l1=config.l1)
