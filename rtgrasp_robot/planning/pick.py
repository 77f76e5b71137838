"""The pick sequence: home -> pre-grasp -> grasp -> close -> lift -> hold -> home -> open.

:func:`plan_pick` returns a :class:`PickPlan` whose every motion has already passed
:func:`~rtgrasp_robot.planning.validation.check_limits` and
:func:`~rtgrasp_robot.planning.validation.check_workspace`; executing it is the driver's job.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import UnreachableError
from rtgrasp_robot.geometry.deprojection import GraspTarget
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.planning.ik import IkSolution, solve_ik
from rtgrasp_robot.planning.trajectory import JointTrajectory, plan_joint_motion
from rtgrasp_robot.planning.validation import SafetyEnvelope, check_limits, check_workspace
from rtgrasp_robot.robot.model import RobotModel


@dataclass(frozen=True)
class MoveStep:
    """Follow a joint trajectory."""

    trajectory: JointTrajectory


@dataclass(frozen=True)
class GripperStep:
    """Operate the gripper.

    Attributes:
        action: ``"grasp"`` (close with force) or ``"open"``.
        width_m: Target width [m].
        force_n: Grasp force [N] (``grasp`` only).
    """

    action: str
    width_m: float
    force_n: float = 0.0


@dataclass(frozen=True)
class WaitStep:
    """Hold still (at the lift, so the outcome can be judged on a held object).

    Attributes:
        duration_s: How long [s].
    """

    duration_s: float


Step = MoveStep | GripperStep | WaitStep


@dataclass(frozen=True)
class PickPlan:
    """A checked pick, ready for a driver.

    Attributes:
        yaw_rad: The closing-axis yaw chosen among the two symmetric ones [rad].
        base_T_pregrasp: TCP pose above the grasp [m].
        base_T_grasp: TCP pose where the fingers close [m].
        base_T_lift: TCP pose after lifting [m].
        waypoints_q_rad: Joint configurations by name (home, pregrasp, grasp, lift) [rad].
        steps: The motions and gripper actions, in order.
    """

    yaw_rad: float
    base_T_pregrasp: NDArray[np.float64]
    base_T_grasp: NDArray[np.float64]
    base_T_lift: NDArray[np.float64]
    waypoints_q_rad: dict[str, NDArray[np.float64]]
    steps: tuple[Step, ...]

    @property
    def trajectories(self) -> list[JointTrajectory]:
        """The motions, in order."""
        return [s.trajectory for s in self.steps if isinstance(s, MoveStep)]

    @property
    def motion_duration_s(self) -> float:
        """Total time in motion [s]."""
        return sum(t.duration_s for t in self.trajectories)


@dataclass(frozen=True, kw_only=True)
class PickSettings:
    """Parameters of the pick sequence."""

    pregrasp_height_m: float = 0.10
    lift_height_m: float = 0.15
    grasp_force_n: float = 20.0
    open_width_m: float = 0.08
    hold_s: float = 1.0
    speed_scale: float = 0.5


def _ik_chain(robot: RobotModel, q_home: NDArray, poses: dict[str, NDArray]) -> dict[str, IkSolution]:
    solutions: dict[str, IkSolution] = {}
    seed = q_home
    for name, pose in poses.items():
        solutions[name] = solve_ik(robot, pose, seed, target_name=name, extra_seeds=[q_home])
        seed = solutions[name].q_rad
    return solutions


def plan_pick(
    robot: RobotModel,
    target: GraspTarget,
    q_current_rad: NDArray,
    q_home_rad: NDArray,
    envelope: SafetyEnvelope,
    settings: PickSettings,
) -> PickPlan:
    """Plan and check the whole pick for a grasp target.

    Both closing-axis yaws (``yaw`` and ``yaw + pi``) are solved; the one whose joint path from
    home is shorter wins, which keeps joint 7 away from its limits and the wrist from flipping.

    Args:
        robot: The arm.
        target: The deprojected grasp.
        q_current_rad: Where the arm is now (7,) [rad].
        q_home_rad: Where it returns to (7,) [rad].
        envelope: Workspace bounds and table clearance.
        settings: Heights, force and speed.

    Returns:
        The checked plan.

    Raises:
        UnreachableError: Neither yaw gives reachable pre-grasp, grasp and lift poses.
        TrajectoryRejectedError: A motion fails the limit or workspace checks.
    """
    q_current = np.asarray(q_current_rad, dtype=float)
    q_home = np.asarray(q_home_rad, dtype=float)
    grasp_p = target.base_T_grasp[:3, 3]
    best: tuple[float, float, dict[str, IkSolution], dict[str, NDArray]] | None = None
    failure: UnreachableError | None = None
    for yaw in (target.yaw_rad, target.yaw_rad + math.pi):
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        rotation = top_down_rotation(yaw)
        poses = {
            "pregrasp": make_transform(rotation, grasp_p + [0.0, 0.0, settings.pregrasp_height_m]),
            "grasp": make_transform(rotation, grasp_p),
            "lift": make_transform(rotation, grasp_p + [0.0, 0.0, settings.lift_height_m]),
        }
        try:
            solutions = _ik_chain(robot, q_home, poses)
        except UnreachableError as err:
            failure = err
            continue
        cost = float(
            np.linalg.norm(solutions["pregrasp"].q_rad - q_home)
            + np.linalg.norm(solutions["grasp"].q_rad - solutions["pregrasp"].q_rad)
            + np.linalg.norm(solutions["lift"].q_rad - solutions["grasp"].q_rad)
        )
        if best is None or cost < best[0]:
            best = (cost, yaw, solutions, poses)
    if best is None:
        raise failure  # type: ignore[misc]  # set whenever no yaw succeeded
    _, yaw, solutions, poses = best

    limits = robot.limits.scaled(settings.speed_scale)
    waypoints = [
        ("start", q_current),
        ("pregrasp", solutions["pregrasp"].q_rad),
        ("grasp", solutions["grasp"].q_rad),
        ("lift", solutions["lift"].q_rad),
        ("home", q_home),
    ]
    motions = []
    for (a, qa), (b, qb) in zip(waypoints, waypoints[1:]):
        trajectory = plan_joint_motion(qa, qb, limits, name=f"{a}->{b}")
        check_limits(trajectory, robot.limits, qa)
        check_workspace(trajectory, robot, envelope)
        motions.append(trajectory)
    steps: tuple[Step, ...] = (
        MoveStep(motions[0]),
        MoveStep(motions[1]),
        GripperStep("grasp", 0.0, settings.grasp_force_n),
        MoveStep(motions[2]),
        WaitStep(settings.hold_s),
        MoveStep(motions[3]),
        GripperStep("open", settings.open_width_m),
    )
    return PickPlan(
        yaw_rad=yaw,
        base_T_pregrasp=poses["pregrasp"],
        base_T_grasp=poses["grasp"],
        base_T_lift=poses["lift"],
        waypoints_q_rad={"home": q_home, **{k: v.q_rad for k, v in solutions.items()}},
        steps=steps,
    )
