"""The automatic pose set: robot poses that show the board well and vary rotation about all axes.

A view is described by where the board is seen (its centre's direction in the image and its
distance from the camera) and how it is turned (a tilt of 15-35 degrees about an axis in the
board plane, the axis direction spread by the golden angle, and an in-plane turn). From the rough
pose of the fixed part (``base_T_camera`` eye-to-hand, ``base_T_board`` eye-in-hand) and of the
mounted part relative to the TCP, each view becomes a TCP target; targets outside the workspace,
unreachable by IK, or with the board leaving the image are skipped. Rough poses suffice (a few
centimetres, a few degrees): they only aim the views, the solver does not use them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.calibration.board import BoardConfig, project_points
from rtgrasp_robot.errors import CalibrationError, DegeneratePoseSetError, UnreachableError
from rtgrasp_robot.geometry.transforms import invert, make_transform
from rtgrasp_robot.robot.limits import JointLimits

MIN_POSES = 15
MIN_ROTATION_SPAN_DEG = 10.0
MIN_AXIS_SPREAD = 0.05
GOLDEN_ANGLE_RAD = math.pi * (3.0 - math.sqrt(5.0))
IMAGE_MARGIN_PX = 25.0
POSE_TABLE_MARGIN_M = 0.03
"""Clearance every collision body of the arm keeps from the table at a calibration pose [m], so
that the joint motions between poses and home stay clear of it too."""


def rotation_about(axis: NDArray, angle_rad: float) -> NDArray[np.float64]:
    """Rotation about a unit ``axis`` by ``angle_rad`` [rad] (Rodrigues)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle_rad) * k + (1 - math.cos(angle_rad)) * k @ k


def check_rotation_diversity(rotations: list[NDArray]) -> None:
    """Refuse pose sets from which hand-eye calibration is ill-posed.

    The relative rotations between all pairs of poses (in the TCP frame) must span at least
    :data:`MIN_ROTATION_SPAN_DEG` and turn about at least two clearly different axes.

    Args:
        rotations: TCP orientations in the base frame, 3x3 each.

    Raises:
        DegeneratePoseSetError: Too little rotation, or all about one axis.
    """
    import cv2

    axes, largest_deg = [], 0.0
    for i in range(len(rotations)):
        for j in range(i + 1, len(rotations)):
            rvec = cv2.Rodrigues(np.asarray(rotations[i]).T @ np.asarray(rotations[j]))[0].ravel()
            angle_deg = math.degrees(float(np.linalg.norm(rvec)))
            largest_deg = max(largest_deg, angle_deg)
            if angle_deg > 2.0:
                axes.append(rvec / np.linalg.norm(rvec))
    if largest_deg < MIN_ROTATION_SPAN_DEG:
        raise DegeneratePoseSetError(f"the {len(rotations)} poses differ in rotation by at most {largest_deg:.1f} degrees")
    scatter = np.einsum("ni,nj->ij", np.asarray(axes), np.asarray(axes)) / len(axes)
    values, vectors = np.linalg.eigh(scatter)
    if values[1] < MIN_AXIS_SPREAD * values[2]:
        axis = vectors[:, 2] * (1 if vectors[np.argmax(np.abs(vectors[:, 2])), 2] > 0 else -1)
        raise DegeneratePoseSetError(
            f"all {len(rotations)} poses rotate about one axis, ({axis[0]:+.2f}, {axis[1]:+.2f}, {axis[2]:+.2f}) in the TCP frame"
        )


@dataclass(frozen=True)
class CalibrationPose:
    """One pose of the set.

    Attributes:
        base_T_tcp: The TCP target [m].
        q_rad: An IK solution for it (7,) [rad].
        camera_T_board: Where the board should appear, from the rough poses [m].
    """

    base_T_tcp: NDArray[np.float64]
    q_rad: NDArray[np.float64]
    camera_T_board: NDArray[np.float64]


def _view(index: int, board: BoardConfig, distance_m: tuple[float, float], tilt_deg: tuple[float, float], spread: float) -> NDArray[np.float64]:
    """``camera_T_board`` of the ``index``-th view."""
    # Image direction on a sunflower spiral within +-spread of the optical axis (normalised coordinates).
    radius = spread * math.sqrt((index % 13 + 0.5) / 13)
    x_n, y_n = radius * math.cos(index * GOLDEN_ANGLE_RAD * 3), radius * math.sin(index * GOLDEN_ANGLE_RAD * 3) * 0.7
    ray = np.array([x_n, y_n, 1.0])
    ray /= np.linalg.norm(ray)
    d = distance_m[0] + (distance_m[1] - distance_m[0]) * ((index * 0.618034) % 1.0)
    z = ray
    x = np.cross([0.0, 1.0, 0.0], z)
    x /= np.linalg.norm(x)
    facing = np.column_stack([x, np.cross(z, x), z])
    tilt = math.radians(tilt_deg[0] + (tilt_deg[1] - tilt_deg[0]) * (index % 3) / 2)
    azimuth = index * GOLDEN_ANGLE_RAD
    turn = math.radians(25.0) * math.sin(index * 2.4)
    rotation = facing @ rotation_about([math.cos(azimuth), math.sin(azimuth), 0.0], tilt) @ rotation_about([0, 0, 1], turn)
    return make_transform(rotation, d * ray - rotation @ board.centre_board_m)


def generate_pose_set(
    robot,
    *,
    mount: str,
    count: int,
    fixed_T: NDArray,
    mount_T: NDArray,
    board: BoardConfig,
    camera_matrix: NDArray,
    image_size_px: tuple[int, int],
    envelope,
    q_seed_rad: NDArray,
    distance_m: tuple[float, float] = (0.45, 0.75),
    tilt_deg: tuple[float, float] = (15.0, 35.0),
    max_candidates: int = 300,
    limits: JointLimits | None = None,
) -> list[CalibrationPose]:
    """Generate ``count`` reachable poses that show the board and vary rotation well.

    Args:
        robot: The arm (:class:`~rtgrasp_robot.robot.model.RobotModel`).
        mount: ``eye-to-hand`` or ``eye-in-hand``.
        count: Number of poses, at least :data:`MIN_POSES`.
        fixed_T: Rough ``base_T_camera`` (eye-to-hand) or ``base_T_board`` (eye-in-hand) [m].
        mount_T: Rough ``tcp_T_board`` (eye-to-hand) or ``tcp_T_camera`` (eye-in-hand) [m].
        board: The board.
        camera_matrix: 3x3 K [px].
        image_size_px: (width, height) [px].
        envelope: The workcell's :class:`~rtgrasp_robot.planning.validation.SafetyEnvelope`.
        q_seed_rad: Where IK starts (the home configuration) [rad].
        distance_m: Range of camera-to-board distances [m].
        tilt_deg: Range of board tilts away from facing the camera [deg].
        max_candidates: Views tried before giving up.
        limits: The limits motions will be planned with (default: the robot's); every pose must
            be reachable from ``q_seed_rad`` by a motion that passes the plan check, so that the
            collection can always go by way of home.

    Returns:
        The poses, ordered to keep joint motions short.

    Raises:
        ValueError: ``count`` below :data:`MIN_POSES` or an unknown mount.
        CalibrationError: Fewer than ``count`` candidate views were reachable.
    """
    from rtgrasp_robot.planning.check import plan_checker
    from rtgrasp_robot.planning.collision import CollisionChecker
    from rtgrasp_robot.planning.ik import solve_ik
    from rtgrasp_robot.planning.trajectory import plan_joint_motion

    if count < MIN_POSES:
        raise ValueError(f"the pose set needs at least {MIN_POSES} poses, got {count}")
    if mount not in ("eye-to-hand", "eye-in-hand"):
        raise ValueError(f"unknown mount {mount!r}")
    width, height = image_size_px
    spread = 0.55 * min(width / (2 * camera_matrix[0, 0]), height / (2 * camera_matrix[1, 1]))
    corners = np.array([[0, 0, 0], [board.width_m, 0, 0], [0, board.height_m, 0], [board.width_m, board.height_m, 0]])
    mount_inv = invert(mount_T)
    floor = envelope.table_z_m + envelope.table_clearance_m
    poses: list[CalibrationPose] = []
    q_prev = np.asarray(q_seed_rad, dtype=float)
    skipped = {"outside the workspace": 0, "unreachable": 0, "board leaves the image": 0, "too low": 0, "close to the table or itself": 0, "no clear path from home": 0}
    collisions = CollisionChecker(robot, envelope.table, table_margin_m=POSE_TABLE_MARGIN_M)
    for index in range(max_candidates):
        if len(poses) == count:
            break
        found = None
        for flip in (0.0, math.pi / 2, -math.pi / 2, math.pi):
            # the same view turned in the board plane: which turn the arm reaches depends on the mount
            view = _view(index, board, distance_m, tilt_deg, spread)
            turn = make_transform(rotation_about([0, 0, 1], flip), board.centre_board_m - rotation_about([0, 0, 1], flip) @ board.centre_board_m)
            camera_T_board = view @ turn
            uv = project_points(camera_T_board, corners, camera_matrix, (0, 0, 0, 0, 0))
            if np.any(uv < IMAGE_MARGIN_PX) or np.any(uv[:, 0] > width - IMAGE_MARGIN_PX) or np.any(uv[:, 1] > height - IMAGE_MARGIN_PX):
                skipped["board leaves the image"] += 1
                continue
            if mount == "eye-to-hand":
                base_T_tcp = fixed_T @ camera_T_board @ mount_inv
            else:
                base_T_tcp = fixed_T @ invert(camera_T_board) @ mount_inv
            p = base_T_tcp[:3, 3]
            if not all(lo <= v <= hi for v, (lo, hi) in zip(p, (envelope.x_m, envelope.y_m, envelope.z_m))):
                skipped["outside the workspace"] += 1
                continue
            try:
                solution = solve_ik(robot, base_T_tcp, q_prev, target_name=f"calibration view {index}", extra_seeds=[np.asarray(q_seed_rad, dtype=float)])
            except UnreachableError:
                skipped["unreachable"] += 1
                continue
            found = solution
            break
        if found is None:
            continue
        solution = found
        if min(pos[2] for pos in robot.frame_positions(solution.q_rad).values()) < floor:
            skipped["too low"] += 1
            continue
        if collisions.contact(solution.q_rad) is not None:
            skipped["close to the table or itself"] += 1
            continue
        from_home = plan_joint_motion(np.asarray(q_seed_rad, dtype=float), solution.q_rad, limits or robot.limits, name=f"home to calibration view {index}")
        if not plan_checker(robot, envelope).check(from_home).ok:
            skipped["no clear path from home"] += 1
            continue
        poses.append(CalibrationPose(base_T_tcp, solution.q_rad, camera_T_board))
        q_prev = solution.q_rad
    if len(poses) < count:
        why = ", ".join(f"{n} {k}" for k, n in skipped.items() if n)
        raise CalibrationError(
            f"only {len(poses)} of {count} calibration poses are reachable with the board in view ({why}); "
            "check the rough camera pose (camera.calibration) and the board mount, widen the workspace, or use --manual"
        )
    check_rotation_diversity([p.base_T_tcp[:3, :3] for p in poses])
    return poses
