"""Inverse kinematics on the TCP frame: damped least squares with joint limits and seeds.

Each seed runs a Levenberg-Marquardt-damped least-squares iteration on the SE(3) log error,
with every step projected back inside the joint limits minus a margin; joints already pressed
against a limit are taken out of the step (active set), so the others do the work. A seed that stalls (its
error stops shrinking) is abandoned early, which is what keeps the slow tail short: the failures
of plain DLS are local minima against a joint limit, and a fresh seed escapes them faster than
more iterations do.

Seeds are tried in order: the caller's (usually the current configuration), then the caller's
extra seeds, then random ones from a fixed generator, alternately the caller's seed plus
Gaussian noise (solutions near it) and uniform in the limits (escapes). When the caller's seed
converges its solution is taken: it is the one reached continuously from where the arm is, and
the nearest in practice. Otherwise seeds are tried until ``max_solutions`` valid solutions
have been found (or the seeds run out) and the one closest to the caller's seed wins. The
default is 1, for the solve-time tail: on 10,000 random reachable targets, p99 3.96 ms with 1
against 7.44 ms with 3 (``benchmarks/ik.py``, same machine, 2026-12-13). Solutions
that collide, when a :class:`~rtgrasp_robot.planning.collision.CollisionChecker` is given, are
not valid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import UnreachableError
from rtgrasp_robot.robot.model import RobotModel, _pinocchio

if TYPE_CHECKING:
    from rtgrasp_robot.planning.collision import CollisionChecker

PANDA_REACH_M = 0.855
"""Distance from the shoulder (joint 2) to the farthest TCP position [m]."""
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
    """Solver settings.

    Attributes:
        max_iterations: Iterations per seed [-].
        position_tolerance_m: Converged below this TCP position error [m].
        rotation_tolerance_rad: Converged below this TCP rotation error [rad].
        damping: Levenberg-Marquardt damping added to the squared error [-].
        limit_margin_rad: Solutions stay this far inside the joint limits [rad].
        random_seeds: Random seeds tried after the caller's [-].
        stall_iterations: A seed whose error has not halved in this many iterations is dropped [-].
        max_solutions: Stop once this many seeds converged (the closest of them wins) [-].
        local_seed_spread_rad: When positive, every other random seed is the caller's seed
            plus Gaussian noise of this spread, which finds solutions nearer to it [rad].
    """

    max_iterations: int = 60
    position_tolerance_m: float = 1e-4
    rotation_tolerance_rad: float = 1e-3
    damping: float = 1e-2
    limit_margin_rad: float = 0.02
    random_seeds: int = 80
    stall_iterations: int = 10
    max_solutions: int = 1
    local_seed_spread_rad: float = 1.0


def solve_ik(
    robot: RobotModel,
    base_T_target: NDArray,
    q_seed_rad: NDArray,
    *,
    target_name: str = "target",
    extra_seeds: list[NDArray] | None = None,
    settings: IkSettings | None = None,
    collisions: CollisionChecker | None = None,
) -> IkSolution:
    """Find joint angles that put the TCP at ``base_T_target``.

    Args:
        robot: The arm.
        base_T_target: Desired TCP pose (4x4) [m].
        q_seed_rad: Starting configuration, usually the current one (7,) [rad].
        target_name: Name used in the error message.
        extra_seeds: More starting configurations, tried before the random ones.
        settings: Solver settings.
        collisions: When given, solutions in collision are rejected.

    Returns:
        The best solution (see the module docstring for which one wins).

    Raises:
        UnreachableError: No valid solution; ``why`` is ``"out_of_reach"`` (beyond the arm's
            reach), ``"collision"`` (solutions exist but all collide) or ``"joint_limits"``
            (within reach, but no seed converged inside the limits).
        ValueError: ``base_T_target`` is not a finite 4x4 transform.
    """
    target_matrix = np.asarray(base_T_target, dtype=float)
    if target_matrix.shape != (4, 4) or not np.all(np.isfinite(target_matrix)):
        raise ValueError(f"{target_name}: base_T_target must be a finite 4x4 transform, got shape {target_matrix.shape}")
    pin = _pinocchio()
    cfg = settings or IkSettings()
    target = pin.SE3(target_matrix)
    low = robot.limits.q_min_rad + cfg.limit_margin_rad
    high = robot.limits.q_max_rad - cfg.limit_margin_rad
    first = np.asarray(q_seed_rad, dtype=float)
    fixed = [first] + [np.asarray(s, dtype=float) for s in extra_seeds or []]
    rng = None

    solutions: list[IkSolution] = []
    collided = 0
    best_pos, best_rot = np.inf, np.inf
    for index in range(len(fixed) + cfg.random_seeds):
        if index < len(fixed):
            seed = fixed[index]
        else:
            rng = rng or np.random.default_rng(0)
            if cfg.local_seed_spread_rad > 0 and index % 2:
                seed = first + rng.normal(0.0, cfg.local_seed_spread_rad, first.shape)
            else:
                seed = rng.uniform(low, high)
        found, pos_err, rot_err = _descend(robot, target, seed, low, high, cfg)
        best_pos, best_rot = min(best_pos, pos_err), min(best_rot, rot_err)
        if found is None:
            continue
        q, iterations = found
        if collisions is not None and collisions.contact(q) is not None:
            collided += 1
            continue
        solutions.append(IkSolution(q, pos_err, rot_err, iterations, index))
        if index == 0 or len(solutions) >= cfg.max_solutions:
            break
    if not solutions:
        if collided:
            why = "collision"
        else:
            reach = np.linalg.norm(target.translation - np.array([0.0, 0.0, SHOULDER_Z_M]))
            why = "out_of_reach" if reach > PANDA_REACH_M else "joint_limits"
        raise UnreachableError(target_name, why, best_pos, best_rot)
    return min(solutions, key=lambda s: float(np.linalg.norm(s.q_rad - first)))


def _descend(robot: RobotModel, target, seed: NDArray, low: NDArray, high: NDArray, cfg: IkSettings):
    """One seed's damped least-squares descent.

    Returns:
        ``((q, iterations) or None, position error, rotation error)``.
    """
    pin = _pinocchio()
    model, data, frame = robot.model, robot.data, robot.tcp_frame_id
    local = pin.ReferenceFrame.LOCAL
    q = np.minimum(np.maximum(seed, low), high)
    target_p = target.translation
    eye = np.eye(6)
    pos_tol2, rot_tol2 = cfg.position_tolerance_m**2, cfg.rotation_tolerance_rad**2
    best_norm, best_at = np.inf, 0
    pos2 = rot2 = np.inf
    for iteration in range(cfg.max_iterations):
        pin.computeJointJacobians(model, data, q)
        current = pin.updateFramePlacement(model, data, frame)
        error = pin.log6(current.actInv(target)).vector
        offset = current.translation - target_p
        pos2 = float(offset @ offset)
        rot2 = float(error[3:] @ error[3:])
        if pos2 < pos_tol2 and rot2 < rot_tol2:
            return (q, iteration), math.sqrt(pos2), math.sqrt(rot2)
        norm = float(error @ error)
        if norm < 0.25 * best_norm:
            best_norm, best_at = norm, iteration
        elif iteration - best_at > cfg.stall_iterations:
            break
        jac = pin.getFrameJacobian(model, data, frame, local)
        damping = (cfg.damping * norm + 1e-9) * eye
        dq = jac.T @ np.linalg.solve(jac @ jac.T + damping, error)
        blocked = ((q <= low) & (dq < 0)) | ((q >= high) & (dq > 0))
        if blocked.any():
            # Joints pressed against a limit cannot help: solve with the others only.
            jac = jac * ~blocked
            dq = jac.T @ np.linalg.solve(jac @ jac.T + damping, error)
        q = np.minimum(np.maximum(q + dq, low), high)
    return None, math.sqrt(pos2), math.sqrt(rot2)
