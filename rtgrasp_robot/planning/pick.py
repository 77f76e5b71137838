"""The pick sequence: home -> pre-grasp -> grasp -> close -> lift -> hold -> home -> open.

The moves to the pre-grasp and back home are joint-space Ruckig motions; the approach
(pre-grasp -> grasp) and the lift are straight vertical TCP lines
(:mod:`~rtgrasp_robot.planning.cartesian`). :func:`plan_pick` returns a :class:`PickPlan` whose
every motion has already passed the plan check (:mod:`~rtgrasp_robot.planning.plan_checker`: start
state, limits, collisions, workspace), whose reports it keeps; executing it is the driver's job.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from franka_bridge.facts import FRANKA_HAND
from numpy.typing import NDArray

from rtgrasp_robot.errors import PlanningError, UnreachableError
from rtgrasp_robot.geometry.deprojection import GraspTarget
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.planning.cartesian import StraightPath, StraightSettings, plan_straight_motion
from rtgrasp_robot.planning.ik import solve_ik
from rtgrasp_robot.planning.plan_checker import PlanReport, plan_checker
from rtgrasp_robot.planning.trajectory import JointTrajectory, plan_joint_motion
from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope
from rtgrasp_robot.robot.model import RobotModel

WRIST_MARGIN_RAD = 0.3
"""Joint 7 is kept this far from its limits when either symmetric yaw allows it [rad]."""


class StepRole(StrEnum):
    """What a step of a pick is for."""

    APPROACH = "approach"
    GRASP = "grasp"
    LIFT = "lift"
    HOME = "home"


class GripperAction(StrEnum):
    """What a gripper step does."""

    GRASP = "grasp"
    OPEN = "open"


@dataclass(frozen=True)
class MoveStep:
    """Follow a joint trajectory.

    Attributes:
        trajectory: The motion.
        role: What it is for.
    """

    trajectory: JointTrajectory
    role: StepRole


@dataclass(frozen=True)
class GripperStep:
    """Operate the gripper.

    Attributes:
        action: Close with force, or open.
        width_m: Target width [m].
        role: What it is for.
        force_n: Grasp force [N] (``grasp`` only).
    """

    action: GripperAction
    width_m: float
    role: StepRole
    force_n: float = 0.0


@dataclass(frozen=True)
class WaitStep:
    """Hold still (at the lift, so the outcome can be judged on a held object).

    Attributes:
        duration_s: How long [s].
        role: What it is for.
    """

    duration_s: float
    role: StepRole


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
        paths: The straight approach and lift paths, by trajectory name.
        reports: The plan check of every motion, in order.
    """

    yaw_rad: float
    base_T_pregrasp: NDArray[np.float64]
    base_T_grasp: NDArray[np.float64]
    base_T_lift: NDArray[np.float64]
    waypoints_q_rad: dict[str, NDArray[np.float64]]
    steps: tuple[Step, ...]
    paths: dict[str, StraightPath] = field(default_factory=dict)
    reports: tuple[PlanReport, ...] = ()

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
    open_width_m: float = FRANKA_HAND.max_width_m
    hold_s: float = 1.0
    speed_scale: float = 0.5
    straight: StraightSettings = field(default_factory=StraightSettings)


def _wrap(angle_rad: float) -> float:
    return math.atan2(math.sin(angle_rad), math.cos(angle_rad))


def plan_pick(
    robot: RobotModel,
    target: GraspTarget,
    q_current_rad: NDArray,
    q_home_rad: NDArray,
    envelope: SafetyEnvelope,
    settings: PickSettings,
) -> PickPlan:
    """Plan and check the whole pick for a grasp target.

    The pre-grasp is solved for both closing-axis yaws (``yaw`` and ``yaw + pi``), from the
    current configuration first, then home; collisions make a solution invalid. The yaws are
    ranked by joint distance from the current configuration, with a penalty when joint 7 comes
    within :data:`WRIST_MARGIN_RAD` of a limit; the best one whose whole sequence plans and
    passes the checks wins. The approach and the lift follow the IK solutions continuously from
    the pre-grasp, so the wrist cannot flip between pre-grasp, grasp and lift.

    Args:
        robot: The arm.
        target: The deprojected grasp.
        q_current_rad: Where the arm is now (7,) [rad].
        q_home_rad: Where it returns to (7,) [rad].
        envelope: Workspace bounds and the table.
        settings: Heights, force and speed.

    Returns:
        The checked plan.

    Raises:
        UnreachableError: Neither yaw gives reachable pre-grasp, grasp and lift poses.
        TrajectoryRejectedError: A motion fails a check (limits, collision, workspace, or the
            straightness of the approach or lift), for both yaws.
    """
    q_current = np.asarray(q_current_rad, dtype=float)
    q_home = np.asarray(q_home_rad, dtype=float)
    checker = plan_checker(robot, envelope)
    grasp_p = target.base_T_grasp[:3, 3]
    up = np.array([0.0, 0.0, 1.0])
    q7_low, q7_high = robot.limits.q_min_rad[6], robot.limits.q_max_rad[6]
    candidates = []
    failures: list[PlanningError] = []
    for yaw in (_wrap(target.yaw_rad), _wrap(target.yaw_rad + math.pi)):
        rotation = top_down_rotation(yaw)
        pregrasp = make_transform(rotation, grasp_p + settings.pregrasp_height_m * up)
        try:
            solution = solve_ik(robot, pregrasp, q_current, target_name="pregrasp", extra_seeds=[q_home], collisions=checker.collisions)
        except UnreachableError as err:
            failures.append(err)
            continue
        q7 = solution.q_rad[6]
        wrist_margin = min(q7 - q7_low, q7_high - q7)
        cost = float(np.linalg.norm(solution.q_rad - q_current)) + (10.0 if wrist_margin < WRIST_MARGIN_RAD else 0.0)
        candidates.append((cost, yaw, solution.q_rad, rotation))
    for _, yaw, q_pregrasp, rotation in sorted(candidates, key=lambda c: c[0]):
        try:
            return _plan_sequence(robot, checker, yaw, rotation, grasp_p, q_current, q_pregrasp, q_home, settings)
        except PlanningError as err:
            failures.append(err)
    raise failures[0]


def _plan_sequence(robot, checker, yaw, rotation, grasp_p, q_current, q_pregrasp, q_home, settings: PickSettings) -> PickPlan:
    limits = robot.limits.scaled(settings.speed_scale)
    up = np.array([0.0, 0.0, 1.0])
    poses = {
        "pregrasp": make_transform(rotation, grasp_p + settings.pregrasp_height_m * up),
        "grasp": make_transform(rotation, grasp_p),
        "lift": make_transform(rotation, grasp_p + settings.lift_height_m * up),
    }
    approach, approach_path = plan_straight_motion(
        robot, poses["grasp"], q_pregrasp, limits, name="pregrasp->grasp", settings=settings.straight
    )
    lift, lift_path = plan_straight_motion(
        robot, poses["lift"], approach_path.goal_rad, limits, name="grasp->lift", settings=settings.straight
    )
    motions = [
        plan_joint_motion(q_current, q_pregrasp, limits, name="start->pregrasp"),
        approach,
        lift,
        plan_joint_motion(lift_path.goal_rad, q_home, limits, name="lift->home"),
    ]
    reports = []
    for trajectory in motions:
        report = checker.check(trajectory, trajectory.start_rad)
        report.raise_for_failure()
        reports.append(report)
    steps: tuple[Step, ...] = (
        MoveStep(motions[0], StepRole.APPROACH),
        MoveStep(motions[1], StepRole.APPROACH),
        GripperStep(GripperAction.GRASP, 0.0, StepRole.GRASP, settings.grasp_force_n),
        MoveStep(motions[2], StepRole.LIFT),
        WaitStep(settings.hold_s, StepRole.LIFT),
        MoveStep(motions[3], StepRole.HOME),
        GripperStep(GripperAction.OPEN, settings.open_width_m, StepRole.HOME),
    )
    return PickPlan(
        yaw_rad=yaw,
        base_T_pregrasp=poses["pregrasp"],
        base_T_grasp=poses["grasp"],
        base_T_lift=poses["lift"],
        waypoints_q_rad={"home": q_home, "pregrasp": q_pregrasp, "grasp": approach_path.goal_rad, "lift": lift_path.goal_rad},
        steps=steps,
        paths={approach.name: approach_path, lift.name: lift_path},
        reports=tuple(reports),
    )
