"""Straight Cartesian motions (the approach and the lift), time-parameterised with Ruckig.

Ruckig's community version plans to a single target state: it has no intermediate waypoints, so
a straight TCP line cannot be handed to it as such. Instead:

1. **Waypoints.** The TCP segment is cut into waypoints ``waypoint_spacing_m`` apart, each
   solved by IK seeded with the previous waypoint's solution (one seed, no restarts), so the
   joint path stays on one branch. A step larger than ``max_joint_step_rad`` between two
   waypoints is a discontinuity (a wrist flip) and is refused.
2. **Path.** A polynomial ``q(s)``, ``s`` in [0, 1], is fitted to the waypoints by least squares
   with both ends pinned, so the motion starts and ends exactly at the waypoint configurations
   and has continuous derivatives of every order.
3. **Timing.** Ruckig plans the 1-D rest-to-rest motion ``s(t)`` from 0 to 1. Its velocity,
   acceleration and jerk bounds come from the chain rule and the path's derivative bounds
   ``Q1 = max|q'|``, ``Q2 = max|q''|``, ``Q3 = max|q'''|`` (per joint, over s)::

       |dq|   <= Q1 v
       |ddq|  <= Q2 v^2 + Q1 a
       |dddq| <= Q3 v^3 + 3 Q2 v a + Q1 j

   ``v``, ``a`` and ``j`` are the largest values that keep every joint within its (scaled)
   limits. The sampled trajectory is then checked with
   :func:`~rtgrasp_robot.planning.trajectory_checks.check_limits`; if rounding makes it fail, the bounds
   shrink by 10 % and it is planned again.
4. **Check.** Every 10 ms sample is mapped through FK, and the TCP's distance from the segment
   and its rotation from the segment's orientation must stay below 5 mm and 1 deg. Where the
   joint path bends sharply (the arm folded close to its base) and the fit strays more than
   0.5 mm, the path is built again with denser waypoints and a higher degree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from franka_bridge.profiles import ProfileFailed, rest_to_rest
from numpy.typing import NDArray

from rtgrasp_robot.errors import PathDeviationError, TrajectoryGenerationError, TrajectoryLimitError, UnreachableError
from rtgrasp_robot.planning.collision import sample_indices
from rtgrasp_robot.planning.ik import IkSettings, solve_ik
from rtgrasp_robot.planning.trajectory import CONTROL_PERIOD_S, JointTrajectory, sample_profile
from rtgrasp_robot.planning.trajectory_checks import check_limits, tcp_poses
from rtgrasp_robot.robot.limits import JointLimits
from rtgrasp_robot.robot.model import RobotModel, _pinocchio


@dataclass(frozen=True, kw_only=True)
class StraightSettings:
    """How straight motions are built and checked.

    Attributes:
        waypoint_spacing_m: Distance between IK waypoints along the segment [m].
        max_joint_step_rad: Largest joint change between neighbouring waypoints [rad].
        polynomial_degree: Degree of the fitted joint path [-].
        position_tolerance_m: Largest TCP distance from the segment [m].
        rotation_tolerance_rad: Largest TCP rotation from the segment's orientation [rad].
        waypoint_tolerance_m: IK tolerance of each waypoint [m].
        fit_tolerance_m: A path whose TCP strays further than this from the line is built again
            with half the waypoint spacing and a polynomial 4 degrees higher [m].
        refinements: How many times a path may be built again [-].
    """

    waypoint_spacing_m: float = 0.01
    max_joint_step_rad: float = 0.3
    polynomial_degree: int = 7
    position_tolerance_m: float = 0.005
    rotation_tolerance_rad: float = math.radians(1.0)
    waypoint_tolerance_m: float = 1e-6
    fit_tolerance_m: float = 0.0005
    refinements: int = 2


@dataclass(frozen=True)
class StraightPath:
    """A joint path whose TCP follows a straight segment.

    Attributes:
        name: What it is for, e.g. ``"pregrasp->grasp"``.
        base_T_start: TCP pose at the start (4x4) [m].
        base_T_goal: TCP pose at the end (4x4) [m].
        waypoints_q_rad: IK solutions along the segment (M, 7) [rad].
        coefficients: Polynomial coefficients of ``q(s)``, lowest power first (degree + 1, 7).
    """

    name: str
    base_T_start: NDArray[np.float64]
    base_T_goal: NDArray[np.float64]
    waypoints_q_rad: NDArray[np.float64]
    coefficients: NDArray[np.float64]

    def q_at(self, s: NDArray | float, derivative: int = 0) -> NDArray[np.float64]:
        """``d^n q / ds^n`` at path parameters ``s`` (in [0, 1]): (len(s), 7) [rad]."""
        coefficients: NDArray = self.coefficients
        for _ in range(derivative):
            coefficients = np.polynomial.polynomial.polyder(coefficients, axis=0)
        powers = np.power.outer(np.atleast_1d(np.asarray(s, dtype=float)), np.arange(len(coefficients)))
        return powers @ coefficients

    @property
    def start_rad(self) -> NDArray[np.float64]:
        """Joint configuration at the start [rad]."""
        return self.waypoints_q_rad[0]

    @property
    def goal_rad(self) -> NDArray[np.float64]:
        """Joint configuration at the end [rad]."""
        return self.waypoints_q_rad[-1]


def straight_path(
    robot: RobotModel,
    base_T_goal: NDArray,
    q_start_rad: NDArray,
    *,
    name: str = "straight",
    settings: StraightSettings | None = None,
) -> StraightPath:
    """IK along the straight TCP segment from FK(``q_start_rad``) to ``base_T_goal``.

    The orientation is interpolated on SO(3) (constant when both ends share it).

    Raises:
        UnreachableError: A waypoint has no solution near its neighbour's, or the joints jump
            between two waypoints (``why`` is ``"joint_limits"`` or ``"discontinuity"``).
    """
    pin = _pinocchio()
    cfg = settings or StraightSettings()
    q_start = np.asarray(q_start_rad, dtype=float)
    start = pin.SE3(robot.fk(q_start))
    goal = pin.SE3(np.asarray(base_T_goal, dtype=float))
    length = float(np.linalg.norm(goal.translation - start.translation))
    count = max(2, int(math.ceil(length / cfg.waypoint_spacing_m)) + 1)
    # Each waypoint continues from its neighbour by descent alone: the closed form's nearest branch
    # sample could still sit a grid step away along the self-motion, and a path must not jump.
    ik = IkSettings(
        position_tolerance_m=cfg.waypoint_tolerance_m,
        rotation_tolerance_rad=cfg.waypoint_tolerance_m,
        random_seeds=0,
        max_iterations=30,
        joint7_samples=0,
    )
    waypoints = [q_start]
    for index in range(1, count):
        s = index / (count - 1)
        pose = pin.SE3.Interpolate(start, goal, s)
        solution = solve_ik(robot, pose.homogeneous, waypoints[-1], target_name=f"{name} at {s * length * 1000:.0f} mm", settings=ik)
        step = float(np.max(np.abs(solution.q_rad - waypoints[-1])))
        if step > cfg.max_joint_step_rad:
            raise UnreachableError(f"{name} at {s * length * 1000:.0f} mm", "discontinuity", 0.0, 0.0)
        waypoints.append(solution.q_rad)
    q = np.array(waypoints)
    return StraightPath(name, start.homogeneous, goal.homogeneous, q, _fit(q, cfg.polynomial_degree))


def _fit(q: NDArray, degree: int) -> NDArray[np.float64]:
    """Least-squares ``q(s) = q0 + (q1 - q0) s + s (1 - s) sum_k c_k s^k`` through the waypoints."""
    s = np.linspace(0.0, 1.0, len(q))
    q0, q1 = q[0], q[-1]
    linear = np.zeros((degree + 1, q.shape[1]))
    linear[0], linear[1] = q0, q1 - q0
    free = min(degree - 1, len(q) - 2)
    if free <= 0:
        return linear
    basis = (s * (1 - s))[:, None] * np.power.outer(s, np.arange(free))
    residual = q - (q0 + np.outer(s, q1 - q0))
    c, *_ = np.linalg.lstsq(basis, residual, rcond=None)
    coefficients = linear
    bump = np.array([0.0, 1.0, -1.0])  # s - s^2
    for k in range(free):
        term = np.polynomial.polynomial.polymul(np.eye(1, k + 1, k).ravel(), bump)
        coefficients[: len(term)] += np.outer(term, c[k])
    return coefficients


def time_straight_path(
    path: StraightPath,
    limits: JointLimits,
    *,
    dt_s: float = CONTROL_PERIOD_S,
    grid: int = 201,
    attempts: int = 6,
) -> JointTrajectory:
    """Time-parameterise a straight path, rest to rest, within ``limits``.

    Args:
        path: The joint path.
        limits: Limits to stay within (already scaled by the speed factor).
        dt_s: Sample period [s].
        grid: Points of ``s`` at which the path's derivative bounds are taken [-].
        attempts: Plans tried, each with 10 % lower bounds than the last [-].

    Returns:
        The sampled trajectory: starts exactly at ``path.start_rad``, ends exactly at
        ``path.goal_rad``, at rest at both ends.

    Raises:
        TrajectoryGenerationError: Ruckig failed, or no attempt stayed within the limits.
    """
    s = np.linspace(0.0, 1.0, grid)
    q1, q2, q3 = (np.max(np.abs(path.q_at(s, n)), axis=0) * 1.02 + 1e-12 for n in (1, 2, 3))
    dq, ddq, dddq = limits.dq_max_rad_s, limits.ddq_max_rad_s2, limits.dddq_max_rad_s3
    v = float(np.min(np.minimum.reduce([dq / q1, np.sqrt(0.5 * ddq / q2), np.cbrt(0.25 * dddq / q3)])))
    a = float(np.min(np.minimum((ddq - q2 * v**2) / q1, 0.25 * dddq / (3 * q2 * v))))
    j = float(np.min((dddq - q3 * v**3 - 3 * q2 * v * a) / q1))
    last: Exception | None = None
    for attempt in range(attempts):
        factor = 0.9**attempt
        trajectory = _sample(path, v * factor, a * factor, j * factor, dt_s)
        try:
            check_limits(trajectory, limits)
        except TrajectoryLimitError as err:
            last = err
            continue
        return trajectory
    raise TrajectoryGenerationError(f"could not time '{path.name}' within the limits: {last}")


def _sample(path: StraightPath, v: float, a: float, j: float, dt_s: float) -> JointTrajectory:
    try:
        profile = rest_to_rest([0.0], [1.0], [v], [a], [j], dt_s)
    except ProfileFailed as err:
        raise TrajectoryGenerationError(f"Ruckig could not plan '{path.name}': {err.result}") from None
    steps = int(np.ceil(profile.duration / dt_s - 1e-9))
    states = sample_profile(profile, np.append(np.arange(steps) * dt_s, profile.duration))[:, :, 0]
    s, sd, sdd = np.clip(states[:, 0], 0.0, 1.0), states[:, 1], states[:, 2]
    d1 = path.q_at(s, 1)
    q = path.q_at(s)
    dq = d1 * sd[:, None]
    ddq = path.q_at(s, 2) * (sd**2)[:, None] + d1 * sdd[:, None]
    q[0], q[-1] = path.start_rad, path.goal_rad
    dq[0] = dq[-1] = ddq[0] = ddq[-1] = 0.0
    return JointTrajectory(name=path.name, dt_s=dt_s, q_rad=q, dq_rad_s=dq, ddq_rad_s2=ddq)


def path_deviation(
    robot: RobotModel, trajectory: JointTrajectory, path: StraightPath, period_s: float = 0.01
) -> tuple[float, float, float]:
    """Largest TCP distance from the straight segment and rotation from its orientation.

    Returns:
        ``(position error [m], rotation error [rad], time of the worst sample [s])``, over
        samples ``period_s`` apart and the last one.
    """
    pin = _pinocchio()
    a, b = path.base_T_start[:3, 3], path.base_T_goal[:3, 3]
    axis = b - a
    length2 = float(axis @ axis)
    indices = sample_indices(len(trajectory.q_rad), trajectory.dt_s, period_s)
    poses = tcp_poses(robot, trajectory.q_rad[indices])
    p = poses[:, :3, 3]
    u = np.clip((p - a) @ axis / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(p))
    position = np.linalg.norm(p - (a + u[:, None] * axis), axis=1)
    start, goal = pin.SE3(path.base_T_start), pin.SE3(path.base_T_goal)
    if np.allclose(start.rotation, goal.rotation, atol=1e-12):
        reference = np.broadcast_to(start.rotation, (len(p), 3, 3))
    else:
        reference = np.array([pin.SE3.Interpolate(start, goal, float(x)).rotation for x in u])
    cosine = (np.einsum("nij,nij->n", reference, poses[:, :3, :3]) - 1.0) / 2.0
    rotation = np.arccos(np.clip(cosine, -1.0, 1.0))
    worst = int(np.argmax(np.maximum(position / 0.005, rotation / math.radians(1.0))))
    return float(position[worst]), float(rotation[worst]), indices[worst] * trajectory.dt_s


def plan_straight_motion(
    robot: RobotModel,
    base_T_goal: NDArray,
    q_start_rad: NDArray,
    limits: JointLimits,
    *,
    name: str = "straight",
    settings: StraightSettings | None = None,
) -> tuple[JointTrajectory, StraightPath]:
    """Plan, time and check a straight TCP motion from FK(``q_start_rad``) to ``base_T_goal``.

    Returns:
        The trajectory and the path it follows.

    Raises:
        UnreachableError: See :func:`straight_path`.
        TrajectoryGenerationError: See :func:`time_straight_path`.
        PathDeviationError: The TCP strays more than the tolerances from the segment.
    """
    cfg = settings or StraightSettings()
    for refinement in range(cfg.refinements + 1):
        finer = replace(
            cfg, waypoint_spacing_m=cfg.waypoint_spacing_m / 2**refinement, polynomial_degree=cfg.polynomial_degree + 4 * refinement
        )
        path = straight_path(robot, base_T_goal, q_start_rad, name=name, settings=finer)
        trajectory = time_straight_path(path, limits)
        position, rotation, t = path_deviation(robot, trajectory, path)
        if position <= cfg.fit_tolerance_m and rotation <= cfg.rotation_tolerance_rad / 4:
            break
    if position > cfg.position_tolerance_m or rotation > cfg.rotation_tolerance_rad:
        raise PathDeviationError(name, position, rotation, t)
    return trajectory, path
