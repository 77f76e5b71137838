"""Inverse kinematics on the TCP frame: damped least squares, the closed form, joint limits, seeds.

Three sources of solutions, in this order:

1. The caller's seed (usually the current configuration) runs a Levenberg-Marquardt-damped
   least-squares iteration on the SE(3) log error, with every step projected back inside the
   joint limits minus a margin; joints already pressed against a limit are taken out of the
   step (active set), so the others do the work.
2. The closed-form Franka solver gives every branch (shoulder, elbow, wrist) at any joint-7
   angle, and a search over joint 7 looks for the valid one (inside the margin, within
   tolerance, collision-free) closest to the seed: the wrist does not flip and the elbow does
   not swap sides when a nearer solution exists. By default (``closed_form="compiled"``) that
   search is :mod:`~rtgrasp_robot.planning.ik_closest`'s branch and bound, compiled: it
   bounds how close each branch can come between the angles it has evaluated and halves the
   most promising interval until none can beat the best by ``closest_tolerance_rad``, so it
   also finds the closest solution inside the narrow joint-7 windows near a singularity, a
   limit or the arm's reach. The other names of ``closed_form`` run the sampled search of
   before with a per-angle core (:mod:`~rtgrasp_robot.planning.analytic_ik`'s numpy closed
   form, or frankik's): the seed's angle and ``joint7_samples`` spread over joint 7's range,
   then finer grids around the closest candidates of ``joint7_basins`` apart stretches of
   the branches, then around the winner. Joint 6 is also offered as q6 + 2 pi, since its
   range reaches past pi.
3. Only if none is valid: more descents from the caller's extra seeds, then from random ones
   (alternately the caller's seed plus Gaussian noise and uniform in the limits). A seed that
   stalls is abandoned early: the failures of plain DLS are local minima against a joint
   limit, and a fresh seed escapes them faster than more iterations do. These stop after
   ``max_solutions`` valid solutions, and the closest wins.

The closed form is what keeps both the choice and the tail good: on 10,000 random reachable
targets the descent-only solver's p99 was 3.96 ms keeping the first solution and 7.44 ms keeping
the closest of three (``benchmarks/ik.py``, 2026-12-13); the figures with the closed form are
in ``BENCHMARKS.md``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import MissingExtraError, UnreachableError
from rtgrasp_robot.planning.analytic_ik import CLOSED_FORMS, default_closed_form, within_limits
from rtgrasp_robot.robot.model import RobotModel, _pinocchio

if TYPE_CHECKING:
    from rtgrasp_robot.planning.collision import CollisionChecker

COMPILED = "compiled"
"""``IkSettings.closed_form`` of the compiled branch and bound over joint 7."""
JOINT7_MIN_WIDTH_RAD = 1e-4
"""The compiled search halves no joint-7 interval narrower than this [rad]."""
JOINT7_MAX_SAMPLES = 150
"""Most joint-7 angles the compiled search evaluates for one target [-]."""
JOINT7_REFINE_SAMPLES = 9
"""Joint-7 angles of each finer closed-form pass around a candidate (odd: the candidate's own included) [-]."""
CLOSED_FORM = -1
"""``IkSolution.seed_index`` of a closed-form solution."""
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
        iterations: Iterations used by the winning seed (0 for a closed-form solution).
        seed_index: Which seed converged (0 = the caller's seed; :data:`CLOSED_FORM` for a
            solution of the closed-form solver).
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
        joint7_samples: Joint-7 angles, spread over its range, at which the closed-form solver
            offers every branch first (0: descents only) [-].
        joint7_basins: Candidates apart in joint space around which the sampled search (not the
            compiled one) refines joint 7 [-].
        closest_tolerance_rad: The compiled search stops when no joint-7 interval can hold a
            solution this much closer to the seed than the best found [rad].
        closed_form_collision_checks: Most closed-form candidates checked for collisions before
            falling back to more descents [-].
        closed_form: ``"compiled"``: the compiled branch and bound over joint 7
            (:mod:`~rtgrasp_robot.planning.ik_closest`); else the sampled search with a per-angle
            core, a key of :data:`~rtgrasp_robot.planning.analytic_ik.CLOSED_FORMS` or ``"auto"``
            (frankik where it is installed and offers every solution within the robot's limits,
            else numpy).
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
    joint7_samples: int = 16
    joint7_basins: int = 3
    closest_tolerance_rad: float = 0.03
    closed_form_collision_checks: int = 8
    closed_form: str = "compiled"


_DEFAULT_SETTINGS = IkSettings()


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
    if target_matrix.shape != (4, 4) or not math.isfinite(float(target_matrix.sum())):
        raise ValueError(f"{target_name}: base_T_target must be a finite 4x4 transform, got shape {target_matrix.shape}")
    pin = _pinocchio()
    cfg = settings or _DEFAULT_SETTINGS
    target = pin.SE3(target_matrix)
    low = robot.limits.q_min_rad + cfg.limit_margin_rad
    high = robot.limits.q_max_rad - cfg.limit_margin_rad
    first = np.asarray(q_seed_rad, dtype=float)
    fixed = [first] + [np.asarray(s, dtype=float) for s in extra_seeds or []]
    rng = None

    solutions: list[IkSolution] = []
    collided = 0
    best_pos, best_rot = np.inf, np.inf
    if cfg.joint7_samples > 0:
        search = _compiled_closed_form if cfg.closed_form == COMPILED else _closest_closed_form
        chosen, checked_collisions = search(robot, target, target_matrix, first, low, high, cfg, collisions)
        if chosen is not None:
            return chosen
        collided += checked_collisions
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


def _compiled_closed_form(
    robot: RobotModel,
    target,
    target_matrix: NDArray,
    seed: NDArray,
    low: NDArray,
    high: NDArray,
    cfg: IkSettings,
    collisions: CollisionChecker | None,
) -> tuple[IkSolution | None, int]:
    """The valid closed-form solution closest to ``seed``, by the compiled branch and bound over joint 7.

    The closest valid candidate is checked first; only if it fails the tolerance or collides
    are the others checked, closest first.

    Returns:
        ``(solution or None, how many candidates collided)``.
    """
    kernel = _ik_closest()
    base_T_flange = np.ascontiguousarray(target_matrix @ robot.tcp_T_flange)
    grid, _ = _joint7_grid(float(low[6]), float(high[6]), cfg.joint7_samples)
    # Writable float64 copies: numba compiles one specialisation per array type, and a read-only
    # seed (a driver's state) would make every process compile the search twice (about 4 s each).
    q, valid, _, _, best_sample, best_branch = kernel.closest_solutions(
        base_T_flange,
        np.array(seed, dtype=np.float64),
        np.array(low, dtype=np.float64),
        np.array(high, dtype=np.float64),
        np.array(grid, dtype=np.float64),
        cfg.closest_tolerance_rad,
        JOINT7_MIN_WIDTH_RAD,
        JOINT7_MAX_SAMPLES,
        kernel.CHORD_FACTOR,
        kernel.END_DRIFT,
    )
    if best_sample < 0:
        return None, 0
    chosen = q[best_sample, best_branch]
    pos_err, rot_err = _errors(robot, target, chosen)
    within = pos_err <= cfg.position_tolerance_m and rot_err <= cfg.rotation_tolerance_rad
    if within and (collisions is None or collisions.contact(chosen) is None):
        return IkSolution(chosen, pos_err, rot_err, 0, CLOSED_FORM), 0
    return _closest_of(robot, target, q[valid], seed, cfg, collisions)


@functools.cache
def _ik_closest():
    """The compiled search's module, imported on first use (numba takes about a second to import)."""
    try:
        from rtgrasp_robot.planning import ik_closest
    except ModuleNotFoundError as error:
        if error.name != "numba":
            raise
        raise MissingExtraError("numba", "core") from None
    return ik_closest


def _closest_closed_form(
    robot: RobotModel,
    target,
    target_matrix: NDArray,
    seed: NDArray,
    low: NDArray,
    high: NDArray,
    cfg: IkSettings,
    collisions: CollisionChecker | None,
) -> tuple[IkSolution | None, int]:
    """The valid closed-form solution closest to ``seed``, searched coarse to fine over joint 7.

    1. Every branch at the seed's joint-7 angle and at ``joint7_samples`` across the range.
    2. Around each of the ``joint7_basins`` closest candidates that lie apart in joint space
       (the closest of another branch, or of another stretch of the same branch), every branch
       at :data:`JOINT7_REFINE_SAMPLES` angles within one coarse step either side: the closest
       point of a branch lies within a step of its closest coarse sample unless a limit cuts
       the branch between samples.
    3. Around the winner, :data:`JOINT7_REFINE_SAMPLES` angles within one fine step either side.

    Returns:
        ``(solution or None, how many candidates collided)``.
    """
    base_T_flange = target_matrix @ robot.tcp_T_flange
    name = cfg.closed_form
    if name == "auto":
        name = default_closed_form(tuple(robot.limits.q_min_rad), tuple(robot.limits.q_max_rad))
    closed_form = CLOSED_FORMS[name]
    low7, high7 = float(low[6]), float(high[6])
    coarse, step = _joint7_grid(low7, high7, cfg.joint7_samples)
    candidates = within_limits(closed_form(base_T_flange, np.concatenate([[seed[6]], coarse])), low, high)
    if not len(candidates):
        return None, 0
    distances = np.linalg.norm(candidates - seed, axis=1)
    centres = _basin_joint7(candidates, distances, cfg.joint7_basins, 2.0 * step)
    offsets = np.linspace(-step, step, JOINT7_REFINE_SAMPLES)
    fine = np.clip((centres[:, None] + offsets).ravel(), low7, high7)
    candidates = np.concatenate([candidates, within_limits(closed_form(base_T_flange, fine), low, high)])
    distances = np.linalg.norm(candidates - seed, axis=1)
    fine_step = 2.0 * step / (JOINT7_REFINE_SAMPLES - 1)
    finest = np.clip(candidates[int(np.argmin(distances)), 6] + offsets * (fine_step / step), low7, high7)
    candidates = np.concatenate([candidates, within_limits(closed_form(base_T_flange, finest), low, high)])
    return _closest_of(robot, target, candidates, seed, cfg, collisions)


@functools.lru_cache(maxsize=8)
def _joint7_grid(low_rad: float, high_rad: float, samples: int) -> tuple[NDArray, float]:
    """The coarse joint-7 grid over the range, and its spacing [rad]."""
    return np.linspace(low_rad, high_rad, samples), (high_rad - low_rad) / max(samples - 1, 1)


def _basin_joint7(candidates: NDArray, distances: NDArray, count: int, apart_rad: float) -> NDArray:
    """The joint-7 angles [rad] of up to ``count`` candidates, closest first, each at least
    ``apart_rad`` from every one taken before it in joint space."""
    taken: list[NDArray] = []
    for k in np.argsort(distances, kind="stable"):
        q = candidates[k]
        if all(float(np.linalg.norm(q - t)) >= apart_rad for t in taken):
            taken.append(q)
            if len(taken) == count:
                break
    return np.array([t[6] for t in taken])


def _closest_of(
    robot: RobotModel,
    target,
    candidates: NDArray,
    seed: NDArray,
    cfg: IkSettings,
    collisions: CollisionChecker | None,
) -> tuple[IkSolution | None, int]:
    """The candidate (already inside the margin) closest to ``seed`` that is within tolerance
    and collision-free, checking at most ``closed_form_collision_checks`` candidates for collisions."""
    order = np.argsort(np.linalg.norm(candidates - seed, axis=1), kind="stable")
    limit = cfg.closed_form_collision_checks
    collided = 0
    for k in order:
        q = candidates[k]
        pos_err, rot_err = _errors(robot, target, q)
        if pos_err > cfg.position_tolerance_m or rot_err > cfg.rotation_tolerance_rad:
            continue
        if collisions is not None:
            if collided >= limit:
                break
            if collisions.contact(q) is not None:
                collided += 1
                continue
        return IkSolution(q, pos_err, rot_err, 0, CLOSED_FORM), collided
    return None, collided


def _errors(robot: RobotModel, target, q: NDArray) -> tuple[float, float]:
    """TCP position [m] and rotation [rad] errors of ``q`` from ``target``.

    Only the joints and the TCP frame are placed (``framesForwardKinematics`` would place all of
    the model's frames, about 40 us of a solve).
    """
    pin = _pinocchio()
    pin.forwardKinematics(robot.model, robot.data, q)
    current = pin.updateFramePlacement(robot.model, robot.data, robot.tcp_frame_id)
    rotation_error = pin.log3(current.rotation.T @ target.rotation)
    return math.hypot(*(current.translation - target.translation)), math.hypot(*rotation_error)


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
