"""bench/tuning_table.py: its settings are real config options, and one flight of it gives the
ratio to L1 that `carrot-mav compare` gives for the same mission and wind."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from carrot_mav.files.mission_files import load_mission
from carrot_mav.lab.compare import law_config

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
import tuning_table  # noqa: E402

CORNER = ROOT / "missions" / "bench" / "corner_090.yaml"


def test_every_setting_is_a_valid_config_that_differs_from_the_defaults():
    mission = load_mission(CORNER)
    defaults = law_config(mission, "carrot")
    for name, (law, overrides) in tuning_table.SETTINGS.items():
        config = law_config(mission, law, extra=overrides)  # ConfigError on a misspelt option
        if name != "defaults":
            assert config != defaults, name


def test_one_flight_gives_the_ratio_compare_gives():
    index = 3  # 5 m/s from 90 degrees
    assert tuning_table._wind_name(index) == "5 from 90"
    wind = tuning_table.winds()[index]
    _, _, _, l1, _ = tuning_table.fly(("l1", str(CORNER), index, "l1", {}))
    _, _, _, carrot, _ = tuning_table.fly(("defaults", str(CORNER), index, "carrot", {}))
    done = subprocess.run([sys.executable, "-m", "carrot_mav.app.cli", "compare", str(CORNER), "--laws", "carrot,l1",
                           "--wind-speed-m-s", str(wind.speed_m_s), "--wind-from-deg", "90", "--json"],
                          capture_output=True, text=True, timeout=120, check=False)
    rows = {r["law"]: r["path_rms_m"] for r in json.loads(done.stdout)["results"]}
    assert carrot / l1 == pytest.approx(rows["carrot"] / rows["l1"], rel=1e-9)
    _, _, _, fixed, _ = tuning_table.fly(("fixed plan", str(CORNER), index, *tuning_table.SETTINGS["fixed plan"]))
    assert fixed != carrot


def test_an_unknown_setting_is_refused_with_exit_2():
    done = subprocess.run([sys.executable, str(ROOT / "bench" / "tuning_table.py"), "--settings", "defaults,nope"],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 2 and "nope" in done.stderr and "Traceback" not in done.stderr
