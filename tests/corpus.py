"""Where the tests' mission files live, and what every mission file must survive.

Two sets of files:

- ``tests/data/conformance-like/``: missions written for this project with the quirks
  real ground stations and autopilot test suites put in their files (see its README).
  Always there, so a fresh clone tests them.
- the public corpus: mission files from other projects, kept byte for byte, in the
  folder named by the environment variable ``CARROT_MAV_CONFORMANCE_DIR``. Optional:
  with the variable unset its tests skip (tests/conftest.py); with it set to a folder
  that does not exist they error.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

from carrot_mav.core.mission import Mission, MissionItem
from carrot_mav.files.mission_files import (
    dumps_plan,
    dumps_wpl,
    dumps_yaml,
    load_mission,
    loads_plan,
    loads_wpl,
    loads_yaml,
    save_mission,
)

CORPUS_ENV = "CARROT_MAV_CONFORMANCE_DIR"
UNSET_REASON = (f"the public corpus lives outside this repository (../shared/missions-public), so a "
                f"fresh clone has none; the same quirks are covered by tests/data/conformance-like, "
                f"which always runs; set {CORPUS_ENV} to that folder to run the corpus too")
CONFORMANCE_LIKE = Path(__file__).resolve().parent / "data" / "conformance-like"


def mission_files(root: Path) -> list[Path]:
    """Every file under ``root`` but READMEs and dot files (.gitattributes), sorted."""
    return sorted(path for path in root.rglob("*")
                  if path.is_file() and path.name != "README.md" and not path.name.startswith("."))


def own_files() -> list[Path]:
    """The conformance-like missions in tests/data."""
    return mission_files(CONFORMANCE_LIKE)


def own_name(path: Path) -> str:
    """A conformance-like file's name relative to its folder (a test id)."""
    return path.relative_to(CONFORMANCE_LIKE).as_posix()


def corpus_dir() -> Path | None:
    """The folder ``CARROT_MAV_CONFORMANCE_DIR`` names, or None when it is unset or empty."""
    value = os.environ.get(CORPUS_ENV, "").strip()
    return Path(value).expanduser() if value else None


def corpus_names() -> list[str]:
    """The public corpus' files relative to its folder; [] when there is no folder to read."""
    root = corpus_dir()
    if root is None or not root.is_dir():
        return []
    return [path.relative_to(root).as_posix() for path in mission_files(root)]


def without_current(mission: Mission) -> list[MissionItem]:
    """The items with the WPL ``current`` flag cleared (a .plan cannot hold it)."""
    return [replace(item, current=False) for item in mission.items]


def assert_numbered_from_zero(mission: Mission) -> None:
    """Item ``i`` has seq ``i``."""
    assert [item.seq for item in mission.items] == list(range(len(mission)))


def assert_round_trips_through_every_writer(mission: Mission) -> None:
    """Written as WPL / YAML / .plan and read back, the items are equal (.plan: but ``current``)."""
    assert loads_wpl(dumps_wpl(mission)).items == mission.items
    assert loads_yaml(dumps_yaml(mission)).items == mission.items
    assert without_current(loads_plan(dumps_plan(mission))) == without_current(mission)


def assert_saved_by_extension_reads_back(mission: Mission, folder: Path) -> None:
    """Saved under each extension and loaded again, the items are equal (.plan: but ``current``)."""
    for suffix in (".waypoints", ".txt", ".yaml", ".plan"):
        path = folder / f"copy{suffix}"
        save_mission(mission, path)
        again = load_mission(path)
        if suffix == ".plan":
            assert without_current(again) == without_current(mission)
        else:
            assert again.items == mission.items
