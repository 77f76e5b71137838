"""The fake panda_py has the real one's names, parameter names and defaults (needs panda-python)."""

from __future__ import annotations

import enum
import inspect

import pytest

from tests.franka_bridge import fake_panda_py

# (class name, method) in panda_py.libfranka; Duration's overloaded __init__ is left out.
METHODS = [
    ("Robot", "__init__"),
    ("Robot", "read_once"),
    ("Robot", "server_version"),
    ("Robot", "automatic_error_recovery"),
    ("Robot", "control_joint_position"),
    ("Gripper", "__init__"),
    ("Gripper", "read_once"),
    ("Gripper", "server_version"),
    ("Gripper", "homing"),
    ("Gripper", "move"),
    ("Gripper", "grasp"),
    ("JointPositions", "__init__"),
    ("Duration", "to_sec"),
]


def _split_top_level(text: str) -> list[str]:
    parts, depth, start = [], 0, 0
    for i, char in enumerate(text):
        depth += char in "[(<"
        depth -= char in "])>"
        if char == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    parts.append(text[start:].strip())
    return [part for part in parts if part]


def _pybind_parameters(doc: str) -> list[tuple[str, str | None]]:
    """(name, default text or None) of each parameter but ``self``, from a pybind11 docstring."""
    line = doc.strip().splitlines()[0]
    inner = line[line.index("(") + 1 : line.rindex(") ->")]
    parameters = []
    for part in _split_top_level(inner)[1:]:
        name = part.split(":", 1)[0].strip()
        default = part.rsplit(" = ", 1)[1] if " = " in part else None
        parameters.append((name, default))
    return parameters


def _same_default(real: str, fake: object) -> bool:
    if isinstance(fake, enum.Enum):
        return fake.name in real
    if isinstance(fake, bool):
        return real == str(fake)
    return float(real) == float(fake)


@pytest.mark.parametrize("class_name, method", METHODS)
def test_the_fake_has_the_real_signature(class_name, method):
    libfranka = pytest.importorskip("panda_py.libfranka", reason="compares with panda-python")
    _, fake = fake_panda_py.modules(fake_panda_py.FakeFranka())
    real = _pybind_parameters(getattr(getattr(libfranka, class_name), method).__doc__)
    signature = inspect.signature(getattr(getattr(fake, class_name), method))
    fake_parameters = list(signature.parameters.values())[1:]
    assert [name for name, _ in real] == [p.name for p in fake_parameters]
    for (name, default), parameter in zip(real, fake_parameters, strict=True):
        assert (default is None) == (parameter.default is inspect.Parameter.empty), name
        if default is not None:
            assert _same_default(default, parameter.default), (name, default)


def test_the_fake_incompatible_version_error_is_the_real_ones_shape():
    panda_py = pytest.importorskip("panda_py", reason="compares with panda-python")
    fake, _ = fake_panda_py.modules(fake_panda_py.FakeFranka())
    real = panda_py.IncompatibleVersionError(10, 5)
    error = fake.IncompatibleVersionError(10, 5)
    assert isinstance(real, RuntimeError) and isinstance(error, RuntimeError)
    assert (real.server_version, real.library_version) == (
        error.server_version,
        error.library_version,
    )
