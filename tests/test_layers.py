"""The layer rule (DESIGN.md "Layers", STYLE.md rule 1), checked on the source by folder:
imports go down the layers only, the core does no I/O, nothing in carrot_mav imports the fake
vehicle, there are no import cycles (imports inside functions and under TYPE_CHECKING
count), and only the link module uses mavutil."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from tests.import_graph import cycles, graph, imports_of, layer_violations, project_modules

ROOT = Path(__file__).resolve().parents[1]


def test_the_tree_keeps_every_layer_rule():
    assert layer_violations(ROOT) == []


def test_no_module_of_carrot_mav_imports_the_fake_vehicle():
    edges = graph(ROOT)
    offenders = {m: sorted(t for t in ts if t.startswith("sitl"))
                 for m, ts in edges.items() if m.startswith("carrot_mav")}
    assert {m: ts for m, ts in offenders.items() if ts} == {}


def test_only_the_link_module_uses_mavutil_in_carrot_mav():
    modules = project_modules(ROOT)
    users = sorted(name for name, path in modules.items() if name.startswith("carrot_mav")
                   and ("pymavlink.mavutil" in imports_of(name, path, modules)
                        or "from pymavlink import mavutil" in path.read_text(encoding="utf-8")))
    assert users == ["carrot_mav.mavlink.link"]


def test_the_graph_sees_imports_inside_functions_and_under_type_checking(tmp_path):
    pkg = tmp_path / "carrot_mav" / "core"
    pkg.mkdir(parents=True)
    (tmp_path / "carrot_mav" / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from carrot_mav.core import b\n")
    (pkg / "b.py").write_text("def f():\n    from carrot_mav.core.a import x\n    return x\n")
    (tmp_path / "sitl").mkdir()
    assert cycles(graph(tmp_path)) == [["carrot_mav.core.a", "carrot_mav.core.b"]]


@pytest.mark.parametrize("module, line, expected", [
    ("carrot_mav/core/geo.py", "import socket", "carrot_mav.core.geo (core) imports socket"),
    ("carrot_mav/core/guidance.py", "from carrot_mav.mavlink import link",
     "carrot_mav.core.guidance (carrot_mav.core) imports carrot_mav.mavlink.link"),
    ("carrot_mav/files/config.py", "from carrot_mav.app import cli",
     "carrot_mav.files.config (carrot_mav.files) imports carrot_mav.app.cli"),
    ("carrot_mav/lab/simulate.py", "import sitl.vehicle",
     "carrot_mav.lab.simulate (carrot_mav.lab) imports sitl.vehicle"),
    ("sitl/vehicle.py", "from carrot_mav.app import companion", "sitl.vehicle (sitl) imports carrot_mav.app.companion"),
])
def test_an_added_import_that_breaks_a_rule_is_caught(tmp_path, module, line, expected):
    """Given a copy of the tree, when one forbidden import is added, then the checker names it."""
    for package in ("carrot_mav", "sitl"):
        shutil.copytree(ROOT / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__"))
    target = tmp_path / module
    target.write_text(target.read_text(encoding="utf-8") + f"\n\ndef _late():\n    {line}\n", encoding="utf-8")
    assert expected in layer_violations(tmp_path)


def test_an_added_cycle_is_caught(tmp_path):
    for package in ("carrot_mav", "sitl"):
        shutil.copytree(ROOT / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__"))
    geo = tmp_path / "carrot_mav/core/geo.py"
    geo.write_text(geo.read_text(encoding="utf-8") + "\n\ndef _late():\n    from carrot_mav.core import guidance\n")
    assert any(p.startswith("import cycle:") and "carrot_mav.core.geo" in p for p in layer_violations(tmp_path))
