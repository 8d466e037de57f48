"""The layer rule (STYLE.md rule 1, DESIGN.md "Layers"), checked on the source."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ["carrot_mav/core/geo.py", "carrot_mav/core/pilot.py", "carrot_mav/core/guidance.py", "carrot_mav/core/sequencer.py", "carrot_mav/core/mission.py",
        "carrot_mav/core/mav_cmd.py", "carrot_mav/core/metrics.py", "carrot_mav/core/errors.py", "carrot_mav/core/model.py",
        "carrot_mav/core/l1.py", "carrot_mav/core/angles.py", "carrot_mav/core/modes.py",
        "carrot_mav/core/legs.py", "carrot_mav/core/leg_geometry.py", "carrot_mav/core/l1_pilot.py", "carrot_mav/core/shapes.py"]
FORBIDDEN_IN_CORE = {"pymavlink", "yaml", "socket", "time", "matplotlib", "asyncio", "threading", "select"}
CORE_MODULES = {p.removesuffix(".py").replace("/", ".") for p in CORE}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_the_pure_core_imports_no_io_clock_or_plotting_and_only_core_modules():
    for rel in CORE:
        for name in _imports(ROOT / rel):
            top = name.split(".")[0]
            assert top not in FORBIDDEN_IN_CORE, f"{rel} imports {name}"
            if top in ("carrot_mav", "sitl"):
                assert name in CORE_MODULES, f"{rel} imports {name}, which is not core"


def test_only_the_link_module_uses_mavutil_in_carrot_mav():
    users = [str(p.relative_to(ROOT)) for p in (ROOT / "carrot_mav").rglob("*.py")
             if any(name.startswith("pymavlink.mavutil") or name == "pymavlink.mavutil" for name in _imports(p))
             or "from pymavlink import mavutil" in p.read_text(encoding="utf-8")]
    assert users in ([], ["carrot_mav/mavlink/link.py"])


def test_only_simulating_apps_import_the_fake_vehicle_package():
    allowed = {"simulate.py", "compare.py", "sweep.py", "demo.py", "sweep_engine.py", "l1.py"}
    for path in (ROOT / "carrot_mav").rglob("*.py"):
        if any(name == "sitl" or name.startswith("sitl.") for name in _imports(path)):
            assert path.name in allowed, f"{path.relative_to(ROOT)} imports sitl"
