"""The packages form layers, and an import only goes down them.

A *unit* is a package of ``rtgrasp_robot/`` (``sim``, ``workcell``), one of its top-level
modules (``errors``, ``rgbd``; ``__init__`` and ``__main__`` for the package's own two files),
or the bridge, ``franka_bridge``. :data:`LAYERS` lists them lowest first. A unit may import its
own modules and those of any lower layer; importing a unit of its own layer or of a higher one
fails this test, whether the import runs at module level, inside a function (a lazy import) or
only for the type checker (under ``if TYPE_CHECKING:``). The exceptions are :data:`ALLOWED`, each
with its reason, and one that no import needs any more fails too. README's package map writes the
same order, and is checked against it.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from tests.conftest import REPO
from tests.test_dependencies import _imported_names, module_files

LAYERS: tuple[tuple[str, ...], ...] = (
    ("franka_bridge",),
    ("__init__", "errors"),
    ("config", "stops", "threads"),
    ("geometry", "robot", "device", "net"),
    ("answer", "rgbd", "planning"),
    ("objects", "llava"),
    ("backend_context",),
    ("sim", "predictors"),
    ("cameras", "drivers"),
    ("record", "workcell"),
    ("reports", "dataset"),
    ("trials", "evaluation", "figures"),
    ("calibration", "training"),
    ("cli",),
    ("__main__",),
)
"""The units, lowest layer first; the units of one layer do not import each other."""

ALLOWED: dict[tuple[str, str], str] = {
    ("rtgrasp_robot.backend_context", "rtgrasp_robot.sim.world"): (
        "type-only: a BuildContext carries the simulated world to the cameras and drivers built after it, "
        "while the worlds themselves are built from a BuildContext"
    ),
}
"""Upward imports that are allowed, as (importing module, imported module): the reason."""


@dataclass(frozen=True)
class Import:
    """One imported project module, where it is imported."""

    module: str
    target: str
    path: Path
    line: int

    def where(self) -> str:
        return f"{self.path.relative_to(REPO)}:{self.line}"


def unit_of(module: str) -> str:
    """The unit a dotted module name belongs to."""
    parts = module.split(".")
    if parts[0] == "franka_bridge":
        return "franka_bridge"
    return parts[1] if len(parts) > 1 else "__init__"


def layer_index() -> dict[str, int]:
    """Each unit's layer, 0 for the lowest."""
    return {unit: rank for rank, layer in enumerate(LAYERS) for unit in layer}


def _target_module(name: str, modules: set[str]) -> str | None:
    """The project module an imported name is, or is in (``pkg.mod.Class`` is in ``pkg.mod``)."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def project_imports(module: str, path: Path, tree: ast.Module, modules: set[str]) -> Iterator[Import]:
    """Every project module that ``tree`` imports, anywhere in it, with the line of the import."""
    for node in ast.walk(tree):
        if not isinstance(node, ast.Import | ast.ImportFrom):
            continue
        single = ast.Module(body=[node], type_ignores=[])
        for name in _imported_names(single, module, path.name == "__init__.py"):
            target = _target_module(name, modules)
            if target is not None and target != module:
                yield Import(module, target, path, node.lineno)


def all_imports() -> list[Import]:
    """The project imports of every module of the application and the bridge."""
    files = module_files()
    modules = set(files)
    found: list[Import] = []
    for module, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        found.extend(project_imports(module, path, tree, modules))
    return found


def violations(imports: list[Import], layers: dict[str, int], allowed: dict[tuple[str, str], str]) -> list[str]:
    """A line for each import that does not go down a layer and is not allowed."""
    bad = []
    for imp in imports:
        source, target = unit_of(imp.module), unit_of(imp.target)
        if source == target or (imp.module, imp.target) in allowed:
            continue
        if layers[target] >= layers[source]:
            relation = "its own layer" if layers[target] == layers[source] else "a higher layer"
            bad.append(
                f"{imp.where()}: {imp.module} imports {imp.target}: {source} (layer {layers[source]}) "
                f"may not import {target}, on {relation} (layer {layers[target]})"
            )
    return sorted(set(bad))


def test_every_unit_has_a_layer() -> None:
    units = {unit_of(module) for module in module_files()}
    listed = [unit for layer in LAYERS for unit in layer]
    assert len(listed) == len(set(listed)), "a unit is listed twice in LAYERS"
    assert units == set(listed), (
        f"not in LAYERS (give each new package its layer): {sorted(units - set(listed))}; in LAYERS but gone: {sorted(set(listed) - units)}"
    )


def test_imports_only_go_down_the_layers() -> None:
    bad = violations(all_imports(), layer_index(), ALLOWED)
    assert not bad, "imports that do not go down the layers (lazy and type-only imports count):\n" + "\n".join(bad)


def test_every_allowed_exception_is_still_needed() -> None:
    used = {(imp.module, imp.target) for imp in all_imports()}
    stale = sorted(set(ALLOWED) - used)
    assert not stale, f"ALLOWED lists imports that no module makes any more, remove them: {stale}"
    layers = layer_index()
    downward = sorted(pair for pair in ALLOWED if layers[unit_of(pair[1])] < layers[unit_of(pair[0])])
    assert not downward, f"ALLOWED lists imports that go down anyway, remove them: {downward}"


def _imports_of(source: str, module: str = "rtgrasp_robot.geometry.transforms", filename: str = "transforms.py") -> list[Import]:
    modules = {
        "rtgrasp_robot.geometry.transforms",
        "rtgrasp_robot.geometry.board",
        "rtgrasp_robot.errors",
        "rtgrasp_robot.sim",
        "rtgrasp_robot.sim.world",
        "rtgrasp_robot.trials.loop",
        "rtgrasp_robot.cli.main",
    }
    return list(project_imports(module, REPO / filename, ast.parse(source), modules))


def test_an_upward_import_is_found_at_module_level_in_a_function_and_for_types() -> None:
    source = (
        "from typing import TYPE_CHECKING\n"
        "from rtgrasp_robot.errors import ConfigError\n"
        "from rtgrasp_robot.geometry import board\n"
        "if TYPE_CHECKING:\n    from rtgrasp_robot.sim.world import World\n"
        "def f():\n    import rtgrasp_robot.cli.main\n"
        "class C:\n    def g(self):\n        from rtgrasp_robot.trials.loop import go_home\n"
        "from rtgrasp_robot.sim import HandWorld\n"
    )
    bad = violations(_imports_of(source), layer_index(), {})
    found = {(line.split(": ", 1)[0], line.split(" imports ", 1)[1].split(":", 1)[0]) for line in bad}
    assert found == {
        ("transforms.py:5", "rtgrasp_robot.sim.world"),
        ("transforms.py:7", "rtgrasp_robot.cli.main"),
        ("transforms.py:10", "rtgrasp_robot.trials.loop"),
        ("transforms.py:11", "rtgrasp_robot.sim"),
    }
    assert len(bad) == 4


def test_an_import_within_a_layer_is_refused_and_an_allowed_one_passes() -> None:
    layers = {"a": 0, "b": 1, "c": 1}
    imports = [
        Import("rtgrasp_robot.b.x", "rtgrasp_robot.c.y", REPO / "x.py", 3),
        Import("rtgrasp_robot.b.x", "rtgrasp_robot.a", REPO / "x.py", 4),
    ]
    (bad,) = violations(imports, layers, {})
    assert "on its own layer" in bad and bad.startswith("x.py:3")
    assert violations(imports, layers, {("rtgrasp_robot.b.x", "rtgrasp_robot.c.y"): "a reason"}) == []


def readme_layers() -> list[tuple[str, ...]]:
    """The layer order README's package map writes: the line after the one that says "lowest first"."""
    lines = (REPO / "README.md").read_text(encoding="utf-8").splitlines()
    (at,) = [i for i, line in enumerate(lines) if "lowest first" in line]
    return [tuple(re.findall(r"`([\w_]+)`", layer)) for layer in lines[at + 1].split("<")]


def test_readme_writes_the_same_layers() -> None:
    assert readme_layers() == list(LAYERS)
