"""Damped least-squares inverse kinematics on the TCP frame, with several seeds."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import UnreachableError
from rtgrasp_robot.robot.model import RobotModel, _pinocchio

PANDA_REACH_M = 0.855
SHOULDER_Z_M = 0.333


@dataclass(frozen=True)
class IkSolution:
    """The result of an IK solve.

    Attributes:
        q_rad: Joint configuration (7,) [rad].
        position_error_m: Residual TCP position error [m].
        rotation_error_rad: Residual TCP rotation error [rad].
        iterations: Iterations used by the winning seed.
        seed_index: Which seed converged (0 = the caller's seed).
    """

    q_rad: NDArray[np.float64]
    position_error_m: float
    rotation_error_rad: float
    iterations: int
    seed_index: int


@dataclass(frozen=True, kw_only=True)
class IkSettings:
    """Solver settings."""

    max_iterations: int = 300
    position_tolerance_m: float = 1e-4
    rotation_tolerance_rad: float = 1e-3
    damping: float = 1e-4
    step: float = 1.0
    limit_margin_rad: float = 0.02
    random_seeds: int = 6


def solve_ik(
    robot: RobotModel,
    base_T_target: NDArray,
    q_seed_rad: NDArray,
    *,
    target_name: str = "target",
    extra_seeds: list[NDArray] | None = None,
    settings: IkSettings | None = None,
) -> IkSolution:
    """Find joint angles that put the TCP at ``base_T_target``.

    Seeds are tried in order: ``q_seed_rad``, then ``extra_seeds``, then random configurations
    from a fixed generator. Among the converged solutions, the one closest to ``q_seed_rad``
    wins. Solutions stay ``limit_margin_rad`` inside the joint limits.

    Args:
        robot: The arm.
        base_T_target: Desired TCP pose (4x4) [m].
        q_seed_rad: Starting configuration, usually the current one (7,) [rad].
        target_name: Name used in the error message.
        extra_seeds: More starting configurations.
        settings: Solver settings.

    Returns:
        The best solution.

    Raises:
        UnreachableError: No seed converged; ``why`` says whether the target is out of reach
            or blocked by the joint limits.
    """
    pin = _pinocchio()
    cfg = settings or IkSettings()
    model, data = robot.model, robot.data
    target = pin.SE3(np.asarray(base_T_target, dtype=float))
    low = robot.limits.q_min_rad + cfg.limit_margin_rad
    high = robot.limits.q_max_rad - cfg.limit_margin_rad
    rng = np.random.default_rng(0)
    seeds = [np.asarray(q_seed_rad, dtype=float)] + [np.asarray(s, dtype=float) for s in extra_seeds or []]
    seeds += [rng.uniform(low, high) for _ in range(cfg.random_seeds)]

    solutions: list[IkSolution] = []
    best_pos, best_rot = np.inf, np.inf
    for index, seed in enumerate(seeds):
        q = np.clip(seed, low, high)
        for iteration in range(cfg.max_iterations):
            pin.framesForwardKinematics(model, data, q)
            current = data.oMf[robot.tcp_frame_id]
            error = pin.log6(current.actInv(target)).vector
            pos_err = float(np.linalg.norm(current.translation - target.translation))
            rot_err = float(np.linalg.norm(error[3:]))
            if pos_err < cfg.position_tolerance_m and rot_err < cfg.rotation_tolerance_rad:
                solutions.append(IkSolution(q.copy(), pos_err, rot_err, iteration, index))
                break
            jac = pin.computeFrameJacobian(model, data, q, robot.tcp_frame_id, pin.ReferenceFrame.LOCAL)
            dq = jac.T @ np.linalg.solve(jac @ jac.T + cfg.damping * np.eye(6), error)
            q = np.clip(pin.integrate(model, q, cfg.step * dq), low, high)
        else:
            best_pos, best_rot = min(best_pos, pos_err), min(best_rot, rot_err)
        if solutions and index == 0:
            break
    if not solutions:
        reach = np.linalg.norm(target.translation - np.array([0.0, 0.0, SHOULDER_Z_M]))
        why = "out_of_reach" if reach > PANDA_REACH_M else "joint_limits"
        raise UnreachableError(target_name, why, best_pos, best_rot)
    return min(solutions, key=lambda s: float(np.linalg.norm(s.q_rad - seeds[0])))
