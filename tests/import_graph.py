"""The project's import graph, drawn from the source (every import statement, inside
functions and under ``TYPE_CHECKING`` included), and the layer rules checked on it.

The rules are stated by folder, so a new module is covered the day it is written:

- ``carrot_mav/core``: pure. Imports only the core and the standard library's pure parts.
- ``carrot_mav/mavlink`` and ``carrot_mav/files``: the adapters. The core and themselves.
- ``carrot_mav/lab``: the core, the files layer and itself.
- ``carrot_mav/app``: anything in ``carrot_mav``.
- ``sitl``: the core, the MAVLink edge and itself; never ``carrot_mav``'s files, lab or app.
- Nothing in ``carrot_mav`` imports ``sitl``; there are no cycles anywhere.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from pathlib import Path

PACKAGES = ("carrot_mav", "sitl")

# what each folder may import from the project (prefixes); the key is the folder as a module prefix
ALLOWED: dict[str, tuple[str, ...]] = {
    "carrot_mav.core": ("carrot_mav.core",),
    "carrot_mav.mavlink": ("carrot_mav.core", "carrot_mav.mavlink"),
    "carrot_mav.files": ("carrot_mav.core", "carrot_mav.files"),
    "carrot_mav.lab": ("carrot_mav.core", "carrot_mav.files", "carrot_mav.lab"),
    "carrot_mav.app": ("carrot_mav",),
    "carrot_mav": ("carrot_mav.core",),  # the package's own __init__ / __main__ re-export the core
    "sitl": ("carrot_mav.core", "carrot_mav.mavlink", "sitl"),
}
# the app's __main__ entry is allowed to reach the app
ENTRY_MODULES = {"carrot_mav.__main__": ("carrot_mav.app",)}

FORBIDDEN_IN_CORE = frozenset({
    "pymavlink", "yaml", "socket", "time", "matplotlib", "asyncio", "threading", "select",
    "subprocess", "logging", "os", "sys", "io", "pathlib", "random", "datetime",
})


def module_name(root: Path, path: Path) -> str:
    """``carrot_mav/core/geo.py`` -> ``carrot_mav.core.geo``; a package's ``__init__`` is the package."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def project_modules(root: Path) -> dict[str, Path]:
    """Every module of the project's packages under ``root``, by dotted name."""
    found: dict[str, Path] = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            found[module_name(root, path)] = path
    return found


def _resolve(current: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = current.split(".") if is_package else current.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(name: str, path: Path, known: Iterable[str]) -> set[str]:
    """Every module ``name`` imports (a ``from X import y`` of a submodule ``X.y`` counts as ``X.y``)."""
    known = set(known)
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(name, is_package, node)
            found.add(target)
            for alias in node.names:
                if f"{target}.{alias.name}" in known:
                    found.add(f"{target}.{alias.name}")
    return found


def graph(root: Path) -> dict[str, set[str]]:
    """Project module -> the project modules it imports."""
    modules = project_modules(root)
    edges: dict[str, set[str]] = {}
    for name, path in modules.items():
        targets = imports_of(name, path, modules)
        edges[name] = {t for t in targets if t in modules and t != name}
    return edges


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(node: str) -> None:
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(edges.get(node, ())):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(edges):
        if node not in index:
            visit(node)
    return found


def _folder(module: str) -> str:
    """The most specific key of ALLOWED that holds ``module``."""
    best = ""
    for key in ALLOWED:
        if (module == key or module.startswith(key + ".")) and len(key) > len(best):
            best = key
    return best


def layer_violations(root: Path) -> list[str]:
    """One line per import that breaks a layer rule (an empty list when the tree is clean)."""
    modules = project_modules(root)
    problems: list[str] = []
    for name, path in modules.items():
        folder = _folder(name)
        allowed = ALLOWED.get(folder, ()) + ENTRY_MODULES.get(name, ())
        for target in sorted(imports_of(name, path, modules)):
            top = target.split(".")[0]
            if folder == "carrot_mav.core" and top in FORBIDDEN_IN_CORE:
                problems.append(f"{name} (core) imports {target}")
            if top in PACKAGES and target not in (name,):
                if not any(target == a or target.startswith(a + ".") for a in allowed):
                    problems.append(f"{name} ({folder}) imports {target}")
    for component in cycles(graph(root)):
        problems.append("import cycle: " + " -> ".join(component))
    return problems
