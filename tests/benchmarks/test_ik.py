"""benchmarks/ik.py: every solver on the same targets, with the reference check and both costs printed."""

from __future__ import annotations

import math
import re
import sys

import numpy as np
import pytest

from benchmarks.ik import closest_possible, ours, solve_all
from rtgrasp_robot.planning.ik import IkSettings
from rtgrasp_robot.robot.model import load_robot
from tests.conftest import HOME_Q_RAD, run_child


def test_the_reference_check_tells_the_closest_solution_from_a_farther_one() -> None:
    panda = load_robot("panda")
    # a target the first joint-7 grid alone solves 0.3 rad farther than the closest (tests/planning/test_ik_closest.py)
    target = panda.fk(np.array([-1.7096, -1.5661, -1.6521, -0.3402, 1.9575, 0.4218, 0.5972]))
    best = closest_possible(panda, [target], HOME_Q_RAD, IkSettings().limit_margin_rad)
    results = solve_all(
        panda,
        [target],
        HOME_Q_RAD,
        {"ours": ours(panda, HOME_Q_RAD, IkSettings()), "coarse": ours(panda, HOME_Q_RAD, IkSettings(closest_tolerance_rad=math.inf))},
    )
    assert results["ours"][1][0] - best[0] < 0.05
    assert results["coarse"][1][0] - best[0] > 0.05
    assert all(len(times) == 1 and times[0] > 0 for times, _ in results.values())


def test_the_benchmark_prints_both_sets_the_reference_check_and_the_cost_of_the_search() -> None:
    pytest.importorskip("frankik")
    result = run_child([sys.executable, "benchmarks/ik.py", "--targets", "6", "--robot", "fr3"])
    assert result.returncode == 0, result.stderr
    out = result.stdout
    for name in ("top-down:", "random:"):
        assert name in out
    assert len(re.findall(r"ours +success 100\.000%", out)) == 2
    assert len(re.findall(r"within 0\.05 rad of the closest on a 720-angle joint-7 grid: 100\.00%", out)) >= 2
    assert out.count("the extra search (ours over coarse): median x") == 2
    assert out.count("ours / frankik: median x") == 2
