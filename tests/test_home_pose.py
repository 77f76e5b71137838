"""The test home pose has one home: :data:`tests.conftest.HOME_Q_RAD`, the workcell's default."""

from __future__ import annotations

import ast
import math
import operator

import numpy as np
import pytest

from rtgrasp_robot.workcell.schema import RobotConfig
from tests.conftest import HOME_Q_RAD, REPO

_OPERATORS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}


def _number(node: ast.expr) -> float | None:
    """The value of a literal number, ``-x``, ``pi`` (``math.pi``, ``np.pi``) or arithmetic on them; else ``None``."""
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        return float(node.value)
    if isinstance(node, ast.Attribute) and node.attr == "pi":
        return math.pi
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        value = _number(node.operand)
        return None if value is None else -value
    if isinstance(node, ast.BinOp) and type(node.op) in _OPERATORS:
        left, right = _number(node.left), _number(node.right)
        if left is None or right is None or (isinstance(node.op, ast.Div) and right == 0):
            return None
        return _OPERATORS[type(node.op)](left, right)
    return None


def spelled_homes(source: str) -> list[int]:
    """Lines where ``source`` writes out seven numbers within 2 mrad of the home pose."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.List, ast.Tuple)) and len(node.elts) == 7:
            values = [_number(e) for e in node.elts]
            if None not in values and np.allclose(values, HOME_Q_RAD, atol=2e-3):
                lines.append(node.lineno)
    return lines


def test_the_test_home_is_the_workcells_and_cannot_be_moved() -> None:
    np.testing.assert_array_equal(HOME_Q_RAD, RobotConfig().home_q_rad)
    with pytest.raises(ValueError, match="read-only"):
        HOME_Q_RAD[0] += 0.1


def test_the_finder_sees_each_way_of_writing_the_home() -> None:
    for written in ("[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]", "(0, -math.pi / 4, 0, -3 * math.pi / 4, 0, np.pi / 2, math.pi / 4)"):
        assert spelled_homes(f"HOME = np.array({written})\n") == [1], written
    assert spelled_homes("q = [0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785]\n") == []


def test_no_test_writes_the_home_out_again() -> None:
    found = {}
    for path in sorted((REPO / "tests").rglob("*.py")):
        if path.name == "conftest.py" and path.parent == REPO / "tests":
            continue
        lines = spelled_homes(path.read_text(encoding="utf-8"))
        if lines:
            found[str(path.relative_to(REPO))] = lines
    assert not found, f"use tests.conftest.HOME_Q_RAD instead: {found}"
