"""Configuration: schema defaults, overrides, typed sections, and errors that name the file,
the line and the key path."""

import dataclasses
import math

import pytest

from carrot_mav.core.errors import ConfigError
from carrot_mav.core.guidance import CarrotGains
from carrot_mav.core.l1 import L1Params
from carrot_mav.core.model import ModelParams
from carrot_mav.core.sequencer_settings import SequencerSettings
from carrot_mav.files.config import Config, apply_overrides, load_config
from carrot_mav.files.config_schema import SCHEMA, SECTIONS
from carrot_mav.lab.simulate import model_params

_SUFFIX_UNITS = {"_m": "m", "_s": "s", "_m_s": "m/s", "_deg": "deg", "_hz": "Hz"}


def test_every_default_has_a_schema_entry_and_validates():
    config = load_config()
    keys = {f"{s}.{f.name}" for s in SECTIONS for f in dataclasses.fields(getattr(config, s))}
    assert keys == set(SCHEMA)
    for path, spec in SCHEMA.items():
        section, key = path.split(".")
        assert getattr(getattr(config, section), key) == spec.default
        assert spec.checked(spec.default) == spec.default
    assert config.gains.bank_limit_rad == pytest.approx(math.radians(SCHEMA["guidance.bank_limit_deg"].default))


def test_every_setting_has_a_type_a_unit_a_range_and_a_one_line_doc():
    for path, spec in SCHEMA.items():
        assert spec.kind in (bool, int, float, str), path
        assert spec.unit and spec.allowed and spec.doc and "\n" not in spec.doc, path
        assert (spec.bounds is not None) == (spec.kind in (int, float)), path
        assert (spec.choices is not None) == (spec.kind is str), path
        suffix = next((s for s in sorted(_SUFFIX_UNITS, key=len, reverse=True) if path.endswith(s)), None)
        if suffix is not None:
            assert spec.unit == _SUFFIX_UNITS[suffix], path


def test_given_the_defaults_then_no_core_class_has_a_default_of_its_own_to_disagree_with():
    for cls in (CarrotGains, SequencerSettings, L1Params):
        with_default = [f.name for f in dataclasses.fields(cls)
                        if f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING]
        assert with_default == [], cls.__name__
    # the model keeps defaults (the fake vehicle flies them): they are the config's
    assert ModelParams() == model_params(Config())
    assert Config() == load_config()
    assert load_config().gains.k1 == SCHEMA["guidance.k1"].default == 1.0


def test_a_user_file_overrides_only_what_it_names(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("guidance:\n  k1: 1.5\n  bank_limit_deg: 30\nsequencer:\n  max_jump_repeats: null\n")
    config = load_config(path)
    assert config.gains.k1 == 1.5
    assert config.gains.bank_limit_rad == pytest.approx(math.radians(30.0))
    assert config.sequencer.max_jump_repeats is None
    assert config.sequencer_settings.max_jump_repeats is None
    assert config.guidance.lookahead_m == SCHEMA["guidance.lookahead_m"].default
    assert config.guidance.bank_limit_deg == 30.0 and isinstance(config.guidance.bank_limit_deg, float)


def test_sections_are_typed_frozen_values_and_overrides_lay_over_them():
    config = apply_overrides(Config(), {"companion": {"rate_hz": 10}}, "flags")
    assert config.companion.rate_hz == 10.0 and config.companion.output == "auto"
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.companion.rate_hz = 5.0  # type: ignore[misc]
    faster = dataclasses.replace(config, companion=dataclasses.replace(config.companion, rate_hz=50.0))
    assert faster.companion.rate_hz == 50.0
    with pytest.raises(ConfigError, match=r"^companion.rate_hz: must be in \(0, 100\], got 500.0$"):
        dataclasses.replace(config.companion, rate_hz=500.0)


@pytest.mark.parametrize(("text", "message", "line"), [
    ("guidance:\n  lookahead_m: -3\n", "guidance.lookahead_m: must be > 0, got -3.0", 2),
    ("guidance:\n  lookahed_m: 3\n", "guidance.lookahed_m: unknown setting", 2),
    ("guidanse:\n  lookahead_m: 3\n", "guidanse: unknown section", 1),
    ("guidance:\n  k1: fast\n", "guidance.k1: must be a number, got 'fast'", 2),
    ("guidance:\n  curvature_feedforward: 1\n", "guidance.curvature_feedforward: must be true or false", 2),
    ("companion:\n  output: rudder\n", "companion.output: must be one of", 2),
    ("guidance:\n  k1: .nan\n", "guidance.k1: must be finite", 2),
    ("- just\n- a list\n", "the top level must be a mapping", 1),
    ("guidance: [1, 2]\n", "guidance: must be a mapping", 1),
    ("guidance:\n  k1: [1\n", "not valid YAML", 3),
])
def test_bad_values_raise_config_error_naming_the_key_path(tmp_path, text, message, line):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert message in str(info.value)
    assert "bad.yaml" in str(info.value)
    assert str(info.value).startswith(f"{path}:{line}: ")


def test_an_error_deep_in_a_file_names_its_line_before_the_key_path(tmp_path):
    path = tmp_path / "long.yaml"
    path.write_text("# tuning\nguidance:\n  k1: 1.2\n  k2: 0.1\n\nsequencer:\n  loiter_radius_m: 60\n"
                    "companion:\n  rate_hz: 10\n  stale_timeout_s: 0.5\n  component_id: 300\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value) == f"{path}:11: companion.component_id: must be in [1, 255], got 300"


def test_mission_overrides_are_validated_too():
    with pytest.raises(ConfigError, match="sequencer.max_jump_repeats: must be >= 0 or null"):
        load_config(None, {"sequencer": {"max_jump_repeats": -2}})
    with pytest.raises(ConfigError, match=r"^m.yaml config: guidance.lookahead_m: must be > 0, got -1.0$"):
        load_config(None, {"guidance": {"lookahead_m": -1}}, overrides_source="m.yaml config")
