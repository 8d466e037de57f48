"""Configuration: packaged defaults, overrides, and errors that name the key path."""

import math

import pytest

from carrot_mav.files.config import SCHEMA, default_values, load_config
from carrot_mav.core.errors import ConfigError


def test_every_default_has_a_schema_entry_and_validates():
    values = default_values()
    assert {f"{s}.{k}" for s in values for k in values[s]} == set(SCHEMA)
    config = load_config()
    assert config.gains.bank_limit_rad == pytest.approx(math.radians(values["guidance"]["bank_limit_deg"]))


def test_a_user_file_overrides_only_what_it_names(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("guidance:\n  k1: 1.5\n  bank_limit_deg: 30\nsequencer:\n  max_jump_repeats: null\n")
    config = load_config(path)
    assert config.gains.k1 == 1.5
    assert config.gains.bank_limit_rad == pytest.approx(math.radians(30.0))
    assert config.sequencer.max_jump_repeats is None
    assert config.get("guidance.lookahead_m") == default_values()["guidance"]["lookahead_m"]


@pytest.mark.parametrize(("text", "message"), [
    ("guidance:\n  lookahead_m: -3\n", "guidance.lookahead_m: must be > 0, got -3.0"),
    ("guidance:\n  lookahed_m: 3\n", "guidance.lookahed_m: unknown setting"),
    ("guidanse:\n  lookahead_m: 3\n", "guidanse: unknown section"),
    ("guidance:\n  k1: fast\n", "guidance.k1: must be a number, got 'fast'"),
    ("guidance:\n  curvature_feedforward: 1\n", "guidance.curvature_feedforward: must be true or false"),
    ("companion:\n  output: rudder\n", "companion.output: must be one of"),
    ("guidance:\n  k1: .nan\n", "guidance.k1: must be finite"),
    ("- just\n- a list\n", "the top level must be a mapping"),
    ("guidance: [1, 2]\n", "guidance: must be a mapping"),
    ("guidance:\n  k1: [1\n", "not valid YAML"),
])
def test_bad_values_raise_config_error_naming_the_key_path(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert message in str(info.value)
    assert "bad.yaml" in str(info.value)


def test_mission_overrides_are_validated_too():
    with pytest.raises(ConfigError, match="sequencer.max_jump_repeats: must be >= 0 or null"):
        load_config(None, {"sequencer": {"max_jump_repeats": -2}})
