"""Checks every trajectory passes before it may reach a robot.

:func:`check_limits` is what libfranka itself would enforce, and the bridge's own check: it
runs :func:`franka_bridge.checks.first_limit_violation`, which differentiates the commanded
positions at the sample period, as the controller sees them, with the robot at rest before the
first and after the last sample, and compares position, velocity, acceleration and jerk with
the robot's limits. :func:`check_workspace` adds the workcell's safety envelope: the TCP inside
the workspace box and the hand, fingers and wrist links above the table, every 10 ms.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from franka_bridge.checks import derivatives, first_limit_violation
from numpy.typing import NDArray

from rtgrasp_robot.errors import TrajectoryLimitError, TrajectoryStartError, WorkspaceError
from rtgrasp_robot.planning.collision import TableBox, sample_indices
from rtgrasp_robot.planning.trajectory import JointTrajectory
from rtgrasp_robot.robot.limits import JointLimits
from rtgrasp_robot.robot.model import RobotModel, _pinocchio

__all__ = ["START_TOLERANCE_RAD", "SafetyEnvelope", "check_limits", "check_workspace", "derivatives"]

START_TOLERANCE_RAD = 1e-3
WORKSPACE_CHECK_PERIOD_S = 0.01


def check_limits(
    trajectory: JointTrajectory,
    limits: JointLimits,
    q_current_rad: NDArray | None = None,
    *,
    start_tolerance_rad: float = START_TOLERANCE_RAD,
) -> None:
    """Refuse a trajectory that a Franka controller would abort.

    Args:
        trajectory: The trajectory to check.
        limits: The robot's (unscaled) limits.
        q_current_rad: The measured configuration; the trajectory must start there.
        start_tolerance_rad: Accepted start discrepancy per joint [rad].

    Raises:
        TrajectoryStartError: It does not start at ``q_current_rad``.
        TrajectoryLimitError: The first violation in time, naming joint, limit, value and time.
        ValueError: The samples are not finite or the shape is wrong.
    """
    q = np.asarray(trajectory.q_rad, dtype=float)
    if q.ndim != 2 or q.shape[1] != len(limits.q_min_rad) or len(q) < 1:
        raise ValueError(f"trajectory '{trajectory.name}' has shape {q.shape}; expected (N, {len(limits.q_min_rad)})")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"trajectory '{trajectory.name}' contains non-finite positions")
    if q_current_rad is not None:
        offset = np.abs(q[0] - np.asarray(q_current_rad, dtype=float))
        joint = int(np.argmax(offset))
        if offset[joint] > start_tolerance_rad:
            raise TrajectoryStartError(joint + 1, float(offset[joint]), start_tolerance_rad)

    violation = first_limit_violation(q, trajectory.dt_s, limits)
    if violation is not None:
        raise TrajectoryLimitError(violation.joint, violation.quantity, violation.value, violation.bound, violation.time_s)


@dataclass(frozen=True, kw_only=True)
class SafetyEnvelope:
    """Where the arm may go, in the base frame.

    Attributes:
        x_m: TCP x range [m].
        y_m: TCP y range [m].
        z_m: TCP z range [m].
        table_z_m: Height of the table top [m].
        table_clearance_m: How far the hand, fingers and wrist-link frames stay above the table [m].
        table_center_xy_m: Centre of the table top [m].
        table_size_xy_m: Edge lengths of the table top [m].
        collision_margin_m: How close the collision geometry may come to the table [m].
    """

    x_m: tuple[float, float]
    y_m: tuple[float, float]
    z_m: tuple[float, float]
    table_z_m: float
    table_clearance_m: float
    table_center_xy_m: tuple[float, float] = (0.5, 0.0)
    table_size_xy_m: tuple[float, float] = (1.6, 1.6)
    collision_margin_m: float = 0.002

    @property
    def table(self) -> TableBox:
        """The table as a collision box."""
        return TableBox(top_z_m=self.table_z_m, center_xy_m=self.table_center_xy_m, size_xy_m=self.table_size_xy_m)


def check_workspace(trajectory: JointTrajectory, robot: RobotModel, envelope: SafetyEnvelope) -> None:
    """Refuse a trajectory that leaves the workspace or brings the arm down onto the table.

    The TCP must stay inside the workspace box; the TCP, hand, finger and wrist-link frames must
    stay ``table_clearance_m`` above the table. Samples are checked every 10 ms and at the end.

    Raises:
        WorkspaceError: The first frame and time that violates the envelope.
    """
    indices = sample_indices(len(trajectory.q_rad), trajectory.dt_s, WORKSPACE_CHECK_PERIOD_S)
    floor = envelope.table_z_m + envelope.table_clearance_m
    names = list(robot.frame_ids)
    tcp_index = names.index(robot.tcp_frame)
    low = np.array([envelope.x_m[0], envelope.y_m[0], envelope.z_m[0]])
    high = np.array([envelope.x_m[1], envelope.y_m[1], envelope.z_m[1]])
    positions = frame_positions_m(robot, trajectory.q_rad[indices])  # (samples, frames, 3)
    tcp = positions[:, tcp_index]
    outside = (tcp < low) | (tcp > high)
    below = positions[:, :, 2] < floor
    bad = np.flatnonzero(outside.any(axis=1) | below.any(axis=1))
    if len(bad) == 0:
        return
    first = int(bad[0])  # the first sample in time
    t = indices[first] * trajectory.dt_s
    if outside[first].any():
        axis = int(np.argmax(outside[first]))
        raise WorkspaceError(robot.tcp_frame, tcp[first], t, f"{low[axis]:g} <= {'xyz'[axis]} <= {high[axis]:g} m")
    index = int(np.argmax(below[first]))
    raise WorkspaceError(names[index], positions[first, index], t, f"z >= {floor:g} m (table + clearance)")


def frame_positions_m(robot: RobotModel, q_rad: NDArray) -> NDArray[np.float64]:
    """Base-frame positions of the robot's :attr:`~RobotModel.frame_ids` frames at each configuration.

    An arm whose joints all turn about their z axes (the Panda, the FR3) is posed for all
    configurations at once in numpy, joint by joint down the chain, from Pinocchio's joint and
    frame placements; this agrees with Pinocchio's forward kinematics to rounding (about 1e-15 m,
    ``tests/planning/test_trajectory_checks.py``). Any other arm is posed by Pinocchio, one
    configuration at a time.

    Args:
        robot: The arm.
        q_rad: Configurations (N, 7) [rad].

    Returns:
        Positions (N, frames, 3) [m], the frames in the order of ``robot.frame_ids``.
    """
    q = np.asarray(q_rad, dtype=float)
    chain = _z_chain(robot)
    if chain is None:
        return _pinocchio_frame_positions(robot, q)
    joint_placements, frame_parents, frame_placements = chain
    n = len(q)
    turn = np.zeros((n, 4, 4))
    turn[:, 2, 2] = turn[:, 3, 3] = 1.0
    base_T_joint = [np.broadcast_to(np.eye(4), (n, 4, 4))]
    for j, parent_T_joint in enumerate(joint_placements):
        c, s = np.cos(q[:, j]), np.sin(q[:, j])
        turn[:, 0, 0], turn[:, 0, 1], turn[:, 1, 0], turn[:, 1, 1] = c, -s, s, c
        base_T_joint.append(base_T_joint[-1] @ parent_T_joint @ turn)
    return np.stack(
        [
            base_T_joint[parent][:, :3, :3] @ placement[:3, 3] + base_T_joint[parent][:, :3, 3]
            for parent, placement in zip(frame_parents, frame_placements)
        ],
        axis=1,
    )


@lru_cache(maxsize=8)
def _z_chain(robot: RobotModel) -> tuple[list[NDArray], list[int], list[NDArray]] | None:
    """The arm's joint placements, and each checked frame's joint and placement in it, when every
    joint is a serial turn about its z axis (``None`` otherwise)."""
    model = robot.model
    if [model.joints[j].shortname() for j in range(1, model.njoints)] != ["JointModelRZ"] * (model.njoints - 1):
        return None
    if any(model.parents[j] != j - 1 for j in range(1, model.njoints)):
        return None
    joints = [model.jointPlacements[j].homogeneous.copy() for j in range(1, model.njoints)]
    frames = [model.frames[f] for f in robot.frame_ids.values()]
    return joints, [int(f.parentJoint) for f in frames], [f.placement.homogeneous.copy() for f in frames]


def _pinocchio_frame_positions(robot: RobotModel, q_rad: NDArray) -> NDArray[np.float64]:
    pin = _pinocchio()
    model, data, update = robot.model, robot.model.createData(), pin.updateFramePlacement
    ids = list(robot.frame_ids.values())
    out = np.empty((len(q_rad), len(ids), 3))
    for k, q in enumerate(q_rad):
        pin.forwardKinematics(model, data, q)
        for f, frame_id in enumerate(ids):
            out[k, f] = update(model, data, frame_id).translation
    return out


def tcp_poses(robot: RobotModel, q_rad: NDArray) -> NDArray[np.float64]:
    """``base_T_tcp`` at each configuration, the same numbers as :meth:`RobotModel.fk`, placing
    only the joints and the TCP frame (``fk`` places all of the model's frames).

    Args:
        robot: The arm.
        q_rad: Configurations (N, 7) [rad].

    Returns:
        Poses (N, 4, 4) [m].
    """
    pin = _pinocchio()
    model, data, frame = robot.model, robot.model.createData(), robot.tcp_frame_id
    out = np.empty((len(q_rad), 4, 4))
    for k, q in enumerate(q_rad):
        pin.forwardKinematics(model, data, q)
        out[k] = pin.updateFramePlacement(model, data, frame).homogeneous
    return out
