"""The fake vehicle's package keeps the house rules: no import cycles (imports inside
functions and under TYPE_CHECKING counted), modules under ~300 lines, a docstring on every
module and on every public definition."""

import ast
from pathlib import Path

from tests.import_graph import cycles, graph

ROOT = Path(__file__).resolve().parents[1]
SITL = sorted((ROOT / "sitl").glob("*.py"))
MAX_LINES = 300


def test_given_the_sitl_package_then_no_module_is_part_of_an_import_cycle():
    in_sitl = [c for c in cycles(graph(ROOT)) if any(m == "sitl" or m.startswith("sitl.") for m in c)]
    assert in_sitl == []


def test_given_each_sitl_module_then_it_is_under_300_lines_and_documented():
    for path in SITL:
        text = path.read_text(encoding="utf-8")
        assert len(text.splitlines()) <= MAX_LINES, f"{path.name}: {len(text.splitlines())} lines"
        tree = ast.parse(text)
        assert ast.get_docstring(tree), f"{path.name}: no module docstring"
        undocumented = [f"{path.name}:{name}" for name, node in _public(tree.body, "") if not ast.get_docstring(node)]
        assert undocumented == []


def _public(nodes, prefix):
    for node in nodes:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
            yield prefix + node.name, node
            if isinstance(node, ast.ClassDef):
                yield from _public(node.body, f"{prefix}{node.name}.")
