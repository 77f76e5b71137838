"""IK's default search finds the closest valid solution: against a 720-angle joint-7 reference,
on seeded targets and on those the sampled search before it missed (issue 30)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.geometry.transforms import make_transform, rotation_angle_rad, top_down_rotation
from rtgrasp_robot.planning.analytic_ik import franka_ik, within_limits
from rtgrasp_robot.planning.ik import IkSettings, solve_ik
from rtgrasp_robot.robot.model import load_robot
from tests.conftest import HOME_Q_RAD

MARGIN_RAD = IkSettings().limit_margin_rad
CLOSEST_RAD = 0.05
"""A solution within this of the reference's closest counts as the closest [rad]."""

# Targets on which the sampled search (closed_form="auto", the default before) chose a solution
# 0.05-1.3 rad farther from home than the closest: configurations whose FK is the target, and
# top-down grasps (x, y, z [m], yaw [rad]).
PREVIOUS_MISSES = {
    "panda": {
        "configurations": [
            [-1.7096, -1.5661, -1.6521, -0.3402, 1.9575, 0.4218, 0.5972],
            [1.4544, 0.2756, -1.1527, -2.8221, 1.5145, 0.4914, -2.1107],
            [2.0744, -0.0549, -1.8202, -1.0677, -1.3474, 1.968, -1.249],
            [-1.7388, -0.1593, 1.4403, -0.9567, 0.3076, 3.0128, -0.1967],
            [-0.4435, 0.9475, 1.206, -2.4725, -2.0893, 1.2014, 1.5437],
            [-2.6822, -0.5887, 1.4685, -2.294, -0.5493, 2.8186, -0.537],
        ],
        "grasps": [
            [0.4114, -0.1471, 0.1446, 0.0286],
            [0.5015, -0.0972, 0.2515, -0.7479],
            [0.4261, -0.2805, 0.2527, 2.6081],
            [0.5053, -0.025, 0.2197, 1.5842],
            [0.5268, -0.1151, 0.2774, -0.992],
        ],
    },
    "fr3": {
        "configurations": [
            [0.4902, 0.3706, 0.7951, -1.094, -1.9462, 2.296, -1.5605],
            [-1.6184, -1.5848, -1.6541, -0.4128, 1.8958, 1.0065, 0.6218],
            [1.9637, -0.0556, -1.8223, -1.1128, -1.3048, 2.6366, -1.3005],
            [1.125, 0.9542, -2.554, -0.9333, 1.769, 2.3152, -2.6217],
            [-1.6751, -0.1075, 2.429, -2.8221, -1.832, 2.4797, 0.144],
            [-2.539, -0.5957, 1.4702, -2.2929, -0.532, 3.5334, -0.5591],
        ],
        "grasps": [
            [0.4114, -0.1471, 0.1446, 0.0286],
            [0.3601, 0.1898, 0.1262, 3.0081],
            [0.4261, -0.2805, 0.2527, 2.6081],
            [0.4189, 0.2084, 0.1906, 0.0563],
            [0.5053, -0.025, 0.2197, 1.5842],
        ],
    },
}


@pytest.fixture(scope="module", params=["panda", "fr3"])
def robot(request):
    return load_robot(request.param)


SEED_RAD = HOME_Q_RAD.copy()
"""Home, writable: the kernel is called with the array types :func:`~rtgrasp_robot.planning.ik.solve_ik`
passes it, so numba compiles (and caches) one specialisation, not two (``HOME_Q_RAD`` is read-only) [rad]."""


def in_margin(robot) -> tuple[np.ndarray, np.ndarray]:
    return robot.limits.q_min_rad + MARGIN_RAD, robot.limits.q_max_rad - MARGIN_RAD


def closest_on_the_grid(robot, target: np.ndarray) -> float:
    """The joint distance from home of the closest in-margin solution on a 720-angle joint-7 grid [rad]."""
    low, high = in_margin(robot)
    every = within_limits(franka_ik(target @ robot.tcp_T_flange, np.linspace(low[6], high[6], 720)), low, high)
    return float(np.linalg.norm(every - HOME_Q_RAD, axis=1).min())


def grasp(x_m: float, y_m: float, z_m: float, yaw_rad: float) -> np.ndarray:
    return make_transform(top_down_rotation(yaw_rad), [x_m, y_m, z_m])


def targets_of(robot, rng: np.random.Generator, count: int) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """The robot's previous misses, then ``count`` seeded targets, alternately random configurations'
    FK and top-down grasps; each with the configuration it came from (None for a grasp)."""
    misses = PREVIOUS_MISSES[robot.name]
    targets = [(robot.fk(np.array(q)), np.array(q)) for q in misses["configurations"]]
    targets += [(grasp(*g), None) for g in misses["grasps"]]
    low, high = in_margin(robot)
    for i in range(count):
        if i % 2:
            q = rng.uniform(low, high)
            targets.append((robot.fk(q), q))
        else:
            targets.append(
                (grasp(rng.uniform(0.3, 0.7), rng.uniform(-0.3, 0.3), rng.uniform(0.02, 0.3), rng.uniform(-math.pi, math.pi)), None)
            )
    return targets


def assert_valid(robot, q: np.ndarray, target: np.ndarray) -> None:
    low, high = in_margin(robot)
    assert np.all(q >= low - 1e-9) and np.all(q <= high + 1e-9), f"outside the limits less the margin: {q}"
    reached = robot.fk(q)
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-4
    assert rotation_angle_rad(reached[:3, :3], target[:3, :3]) < 1e-3


def test_the_default_search_chooses_the_closest_solution_there_is(robot) -> None:
    far = []
    for target, source in targets_of(robot, np.random.default_rng(30), 40):
        solution = solve_ik(robot, target, HOME_Q_RAD)
        assert_valid(robot, solution.q_rad, target)
        distance = float(np.linalg.norm(solution.q_rad - HOME_Q_RAD))
        if distance > closest_on_the_grid(robot, target) + CLOSEST_RAD:
            far.append(target[:3, 3])
        if source is not None:
            # the configuration the target came from is itself a valid solution
            assert distance <= float(np.linalg.norm(source - HOME_Q_RAD)) + IkSettings().closest_tolerance_rad
    assert not far, f"{len(far)} solutions farther than the closest by more than {CLOSEST_RAD} rad"


def test_without_refinement_the_first_grid_misses_some_of_them(robot) -> None:
    """The refinement is what finds them: its first joint-7 grid alone does not."""
    coarse = IkSettings(closest_tolerance_rad=math.inf)
    excess = [
        float(np.linalg.norm(solve_ik(robot, target, HOME_Q_RAD, settings=coarse).q_rad - HOME_Q_RAD)) - closest_on_the_grid(robot, target)
        for target, _ in targets_of(robot, np.random.default_rng(30), 0)
    ]
    assert max(excess) > CLOSEST_RAD


def test_a_target_at_the_edge_of_reach_is_solved_inside_its_narrow_joint7_window(robot) -> None:
    """Nearly stretched (q4 near -0.47 rad), the wrist is in reach only for a few hundredths of a
    radian of joint 7, between the first grid's angles."""
    from rtgrasp_robot.planning.ik_closest import closest_solutions

    low, high = in_margin(robot)
    q_true = np.clip(np.array([0.725, -0.25, -2.101, -0.473, -0.154, 2.298, 1.29]), low, high)
    target = robot.fk(q_true)
    flange = np.ascontiguousarray(target @ robot.tcp_T_flange)
    grid = np.linspace(low[6], high[6], 16)
    in_reach = [len(within_limits(franka_ik(flange, np.array([q7])), low, high)) for q7 in grid]
    assert not any(in_reach), "the target should be out of reach at every angle of the first grid"
    q, valid, _, _, best_sample, _ = closest_solutions(flange, SEED_RAD, low, high, grid, 0.03, 1e-4, 150, 1.1, 2.0)
    assert best_sample >= 0
    for solution in q[valid]:
        assert_valid(robot, solution, target)
    solution = solve_ik(robot, target, HOME_Q_RAD)
    assert np.linalg.norm(solution.q_rad - HOME_Q_RAD) <= np.linalg.norm(q_true - HOME_Q_RAD) + 0.03


def test_every_solution_the_search_offers_reaches_the_target_inside_the_limits(robot, rng) -> None:
    from rtgrasp_robot.planning.ik_closest import closest_solutions

    low, high = in_margin(robot)
    grid = np.linspace(low[6], high[6], 16)
    for _ in range(5):
        target = robot.fk(rng.uniform(low, high))
        flange = np.ascontiguousarray(target @ robot.tcp_T_flange)
        q, valid, dist, samples, best_sample, best_branch = closest_solutions(flange, SEED_RAD, low, high, grid, 0.03, 1e-4, 150, 1.1, 2.0)
        offered = q[valid]
        assert len(offered) > 0 and samples <= 150
        for solution in offered:
            assert_valid(robot, solution, target)
        np.testing.assert_allclose(dist[valid], np.linalg.norm(offered - HOME_Q_RAD, axis=1))
        assert dist[best_sample, best_branch] == pytest.approx(dist[valid].min())


def test_the_seed_itself_is_found_when_the_target_is_its_pose(robot) -> None:
    solution = solve_ik(robot, robot.fk(HOME_Q_RAD), HOME_Q_RAD)
    np.testing.assert_allclose(solution.q_rad, HOME_Q_RAD, atol=1e-9)
