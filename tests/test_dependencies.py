"""The import graph runs one way: no module imports, even lazily or for types, one that imports it back.

A backend's folder (the package that holds its ``config_*`` module) counts as one node: its config
builds its implementation, which reads that config; the pair is one unit, and what it imports
from outside must still run one way.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections import deque
from collections.abc import Iterator
from pathlib import Path

from tests.conftest import REPO, subprocess_env

ROOTS = (REPO, REPO / "drivers" / "franka_bridge")
PACKAGES = ("rtgrasp_robot", "franka_bridge")
WORKCELL_MODULES_MAX = 25
"""``import rtgrasp_robot.workcell.schema`` loads 22 project modules; before the registry moved to the top it
loaded 55 (45 when the issue was filed), every backend and the MJCF builder among them."""


def module_files() -> dict[str, Path]:
    """Every module of the application and the bridge, by dotted name (a package by its own name)."""
    files: dict[str, Path] = {}
    for root, package in zip(ROOTS, PACKAGES):
        for path in sorted((root / package).rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            files[name] = path
    return files


def _imported_names(tree: ast.Module, module: str, is_package: bool) -> Iterator[str]:
    """Dotted names of everything ``tree`` imports anywhere: at the top, under ``TYPE_CHECKING``, in functions."""
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            yield base
            yield from (f"{base}.{alias.name}" for alias in node.names)


def _ancestors(name: str) -> list[str]:
    parts = name.split(".")
    return [".".join(parts[:k]) for k in range(1, len(parts))]


def import_graph() -> dict[str, set[str]]:
    """Module to the project modules its import statements run: the target and the packages above it
    that are not its own (Python runs an importer's own packages before it)."""
    files = module_files()
    graph: dict[str, set[str]] = {}
    for module, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        own = set(_ancestors(module)) | {module}
        edges: set[str] = set()
        for name in _imported_names(tree, module, path.name == "__init__.py"):
            if name in files:
                edges.update(n for n in (*_ancestors(name), name) if n in files and n not in own)
        graph[module] = edges
    return graph


def backend_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """``graph`` with each backend folder's modules merged into the folder's package."""
    folders = {m.rpartition(".")[0] for m in graph if m.rpartition(".")[2].startswith("config_")}

    def node(module: str) -> str:
        return next((f for f in folders if module == f or module.startswith(f + ".")), module)

    merged: dict[str, set[str]] = {}
    for module, edges in graph.items():
        merged.setdefault(node(module), set()).update(node(e) for e in edges)
    for name, edges in merged.items():
        edges.discard(name)
    return merged


def _strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's components of more than one module, iteratively."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = len(index)
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph[child]))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return found


def _shortest_cycle(graph: dict[str, set[str]], component: list[str]) -> list[str]:
    """A shortest cycle through the component's first module, as ``[a, b, ..., a]``."""
    members = set(component)
    start = component[0]
    came_from: dict[str, str] = {}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        for child in sorted(graph[node] & members):
            if child == start:
                path = [node]
                while path[-1] != start:
                    path.append(came_from[path[-1]])
                return [start, *reversed(path[:-1]), start] if len(path) > 1 else [start, node, start]
            if child not in came_from:
                came_from[child] = node
                queue.append(child)
    raise AssertionError(f"{start} is on no cycle")


def test_the_import_graph_has_no_cycle() -> None:
    graph = backend_graph(import_graph())
    cycles = [f"{len(c)} modules import each other, e.g. " + " -> ".join(_shortest_cycle(graph, c)) for c in _strongly_connected(graph)]
    assert not cycles, "import cycles (type-only and lazy imports count):\n" + "\n".join(cycles)


def test_the_cycle_check_finds_a_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    (component,) = _strongly_connected(graph)
    assert component == ["a", "b", "c"]
    assert _shortest_cycle(graph, component) == ["a", "b", "c", "a"]


def test_a_backend_folder_is_one_node() -> None:
    graph = {"k.b.config_b": {"k.b.impl", "k.base"}, "k.b.impl": {"k.b.config_b"}, "k.base": set()}
    assert backend_graph(graph) == {"k.b": {"k.base"}, "k.base": set()}


def test_lazy_and_type_only_imports_are_edges() -> None:
    tree = ast.parse(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from rtgrasp_robot.trials import loop\n"
        "def f():\n    import rtgrasp_robot.cli.main\n    from . import sibling\n"
    )
    names = set(_imported_names(tree, "rtgrasp_robot.workcell.schema", False))
    assert {"rtgrasp_robot.trials.loop", "rtgrasp_robot.cli.main", "rtgrasp_robot.workcell.sibling"} <= names


def backend_modules() -> set[str]:
    """The modules :mod:`rtgrasp_robot.workcell.backends` imports to register the backends, and the rest of their folders."""
    files = module_files()
    path = files["rtgrasp_robot.workcell.backends"]
    registering = {
        n for n in _imported_names(ast.parse(path.read_text(encoding="utf-8")), "rtgrasp_robot.workcell.backends", False) if n in files
    }
    registering = {m for m in registering if not any(other.startswith(m + ".") for other in registering)}
    folders = {m.rpartition(".")[0] for m in registering if m.rpartition(".")[2].startswith("config_")}
    return {m for m in files if m in registering or any(m.startswith(f + ".") for f in folders)}


def test_the_workcell_config_loads_no_backend() -> None:
    probe = (
        "import json, sys; import rtgrasp_robot.workcell.schema; "
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('rtgrasp_robot', 'franka_bridge'))))"
    )
    done = subprocess.run([sys.executable, "-c", probe], env=subprocess_env(), capture_output=True, text=True, check=True)
    loaded = json.loads(done.stdout)
    backends = sorted(backend_modules() & set(loaded))
    assert not backends, f"importing the workcell config loads backends: {backends}"
    assert len(loaded) <= WORKCELL_MODULES_MAX, loaded
