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

import enum
import math
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rtgrasp_robot.errors import CalibrationError, DegeneratePoseSetError, UnreachableError
from rtgrasp_robot.geometry.board import BoardConfig, project_points
from rtgrasp_robot.geometry.transforms import invert, make_transform
from rtgrasp_robot.workcell.hand_eye import MOUNTS, HandEyeConfig, Mount

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.calibration_file import Intrinsics
    from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope
    from rtgrasp_robot.robot.limits import JointLimits
    from rtgrasp_robot.robot.model import RobotModel

MIN_POSES = 15
MIN_ROTATION_SPAN_DEG = 10.0
MIN_AXIS_SPREAD = 0.05
GOLDEN_ANGLE_RAD = math.pi * (3.0 - math.sqrt(5.0))
IMAGE_MARGIN_PX = 25.0
POSE_TABLE_MARGIN_M = 0.03
"""Clearance every collision body of the arm keeps from the table at a calibration pose [m], so
that the joint motions between poses and home stay clear of it too."""


def rotation_about(axis: ArrayLike, angle_rad: float) -> NDArray[np.float64]:
    """Rotation about a unit ``axis`` by ``angle_rad`` [rad] (Rodrigues)."""
    unit = np.asarray(axis, dtype=float)
    unit = unit / np.linalg.norm(unit)
    k = np.array([[0, -unit[2], unit[1]], [unit[2], 0, -unit[0]], [-unit[1], unit[0], 0]])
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


@dataclass(frozen=True, kw_only=True, eq=False)
class PoseSetRequest:
    """What an automatic pose set is generated for.

    Attributes:
        mount: ``eye-to-hand`` (the camera fixed, the board on the flange) or ``eye-in-hand``.
        count: Number of poses, at least :data:`MIN_POSES`.
        base_T_fixed: Rough pose of the fixed part [m]: ``base_T_camera`` eye-to-hand,
            ``base_T_board`` eye-in-hand.
        tcp_T_mounted: Rough pose of the part on the flange [m]: ``tcp_T_board`` eye-to-hand,
            ``tcp_T_camera`` eye-in-hand.
        board: The board.
        intrinsics: The camera's full-image intrinsics (the board must stay inside that image).
        q_seed_rad: Where IK starts, and where every pose must be reachable from: the home
            configuration (7,) [rad].
        distance_m: Range of camera-to-board distances (nearest, farthest) [m].
        tilt_deg: Range of board tilts away from facing the camera (least, most) [deg].
        max_candidates: Views tried before giving up.

    Raises:
        ValueError: ``count`` below :data:`MIN_POSES`, or an unknown mount.
    """

    mount: Mount
    count: int
    base_T_fixed: NDArray[np.float64]
    tcp_T_mounted: NDArray[np.float64]
    board: BoardConfig
    intrinsics: Intrinsics
    q_seed_rad: NDArray[np.float64]
    distance_m: tuple[float, float] = (0.45, 0.75)
    tilt_deg: tuple[float, float] = (15.0, 35.0)
    max_candidates: int = 300

    def __post_init__(self) -> None:
        if self.count < MIN_POSES:
            raise ValueError(f"the pose set needs at least {MIN_POSES} poses, got {self.count}")
        if self.mount not in MOUNTS:
            raise ValueError(f"unknown mount {self.mount!r}; choose one of {', '.join(MOUNTS)}")
        object.__setattr__(self, "q_seed_rad", np.asarray(self.q_seed_rad, dtype=float))

    @classmethod
    def for_handeye(
        cls,
        handeye: HandEyeConfig,
        intrinsics: Intrinsics,
        *,
        base_T_fixed: NDArray,
        q_seed_rad: NDArray,
        count: int | None = None,
    ) -> PoseSetRequest:
        """The request a workcell's ``handeye`` section describes: its mount, board, mounted part,
        distances and tilts, and ``count`` poses (default: its ``poses``)."""
        return cls(
            mount=handeye.mount,
            count=handeye.poses if count is None else count,
            base_T_fixed=base_T_fixed,
            tcp_T_mounted=handeye.tcp_T_mounted(),
            board=handeye.board,
            intrinsics=intrinsics,
            q_seed_rad=q_seed_rad,
            distance_m=handeye.distance_m,
            tilt_deg=handeye.tilt_deg,
        )

    def base_T_tcp(self, camera_T_board: NDArray) -> NDArray[np.float64]:
        """The TCP target at which the board appears at ``camera_T_board`` [m]."""
        if self.mount == "eye-to-hand":
            return self.base_T_fixed @ camera_T_board @ invert(self.tcp_T_mounted)
        return self.base_T_fixed @ invert(camera_T_board) @ invert(self.tcp_T_mounted)


class Skip(enum.Enum):
    """Why a candidate view was skipped, in words (in the order the message lists them)."""

    OUTSIDE = "outside the workspace"
    UNREACHABLE = "unreachable"
    OUT_OF_VIEW = "board leaves the image"
    TOO_LOW = "too low"
    CONTACT = "close to the table or itself"
    NO_PATH = "no clear path from home"


def _view(
    index: int, board: BoardConfig, distance_m: tuple[float, float], tilt_deg: tuple[float, float], spread: float
) -> NDArray[np.float64]:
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
    robot: RobotModel,
    envelope: SafetyEnvelope,
    request: PoseSetRequest,
    *,
    limits: JointLimits | None = None,
) -> list[CalibrationPose]:
    """Generate ``request.count`` reachable poses that show the board and vary rotation well.

    Args:
        robot: The arm.
        envelope: The workcell's workspace bounds and table.
        request: The mount, the rough poses, the camera and the views wanted.
        limits: The limits motions will be planned with (default: the robot's); every pose must
            be reachable from ``request.q_seed_rad`` by a motion that passes the plan check, so
            that the collection can always go by way of home.

    Returns:
        The poses, ordered to keep joint motions short.

    Raises:
        CalibrationError: Fewer than ``request.count`` candidate views were reachable.
        DegeneratePoseSetError: The poses would not turn the board enough to solve.
    """
    search = _PoseSearch(robot, envelope, request, limits or robot.limits)
    poses: list[CalibrationPose] = []
    for index in range(request.max_candidates):
        if len(poses) == request.count:
            break
        pose = search.pose(index)
        if pose is not None:
            poses.append(pose)
    if len(poses) < request.count:
        why = ", ".join(f"{search.skipped[k]} {k.value}" for k in Skip if search.skipped[k])
        raise CalibrationError(
            f"only {len(poses)} of {request.count} calibration poses are reachable with the board in view ({why}); "
            "check the rough camera pose (camera.calibration) and the board mount, widen the workspace, or use --manual"
        )
    check_rotation_diversity([p.base_T_tcp[:3, :3] for p in poses])
    return poses


class _PoseSearch:
    """Turns candidate views into checked poses, one at a time, counting why views are skipped.

    Each pose's IK starts from the previous pose's solution, to keep the joint motions short.
    """

    def __init__(self, robot: RobotModel, envelope: SafetyEnvelope, request: PoseSetRequest, limits: JointLimits) -> None:
        from rtgrasp_robot.planning.collision import CollisionChecker
        from rtgrasp_robot.planning.plan_checker import plan_checker

        self.robot, self.envelope, self.request, self.limits = robot, envelope, request, limits
        k = request.intrinsics
        self.spread = 0.55 * min(k.width_px / (2 * k.fx_px), k.height_px / (2 * k.fy_px))
        board = request.board
        self.corners = np.array([[0, 0, 0], [board.width_m, 0, 0], [0, board.height_m, 0], [board.width_m, board.height_m, 0]])
        self.floor_z_m = envelope.table_z_m + envelope.table_clearance_m
        self.collisions = CollisionChecker(robot, envelope.table, table_margin_m=POSE_TABLE_MARGIN_M)
        self.checker = plan_checker(robot, envelope)
        self.q_prev_rad = request.q_seed_rad
        self.skipped: Counter[Skip] = Counter()

    def pose(self, index: int) -> CalibrationPose | None:
        """The ``index``-th view as a checked pose, or ``None`` (counted in :attr:`skipped`)."""
        aimed = self._aim(index)
        if aimed is None:
            return None
        base_T_tcp, q_rad, camera_T_board = aimed
        problem = self._problem(index, q_rad)
        if problem is not None:
            self.skipped[problem] += 1
            return None
        self.q_prev_rad = q_rad
        return CalibrationPose(base_T_tcp, q_rad, camera_T_board)

    def _aim(self, index: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
        """The first in-plane turn of the view that stays in the image and the workspace and that
        IK reaches: ``(base_T_tcp, q_rad, camera_T_board)``."""
        from rtgrasp_robot.planning.ik import solve_ik

        request, board = self.request, self.request.board
        view = _view(index, board, request.distance_m, request.tilt_deg, self.spread)
        for flip in (0.0, math.pi / 2, -math.pi / 2, math.pi):
            # the same view turned in the board plane: which turn the arm reaches depends on the mount
            turn = make_transform(
                rotation_about([0, 0, 1], flip), board.centre_board_m - rotation_about([0, 0, 1], flip) @ board.centre_board_m
            )
            camera_T_board = view @ turn
            if not self._in_image(camera_T_board):
                self.skipped[Skip.OUT_OF_VIEW] += 1
                continue
            base_T_tcp = request.base_T_tcp(camera_T_board)
            if not self._in_workspace(base_T_tcp[:3, 3]):
                self.skipped[Skip.OUTSIDE] += 1
                continue
            try:
                solution = solve_ik(
                    self.robot, base_T_tcp, self.q_prev_rad, target_name=f"calibration view {index}", extra_seeds=[request.q_seed_rad]
                )
            except UnreachableError:
                self.skipped[Skip.UNREACHABLE] += 1
                continue
            return base_T_tcp, solution.q_rad, camera_T_board
        return None

    def _in_workspace(self, tcp_base_m: NDArray) -> bool:
        """Whether a TCP position [m] lies within the envelope's x, y and z ranges."""
        e = self.envelope
        return all(lo <= v <= hi for v, (lo, hi) in zip(tcp_base_m, (e.x_m, e.y_m, e.z_m)))

    def _in_image(self, camera_T_board: NDArray) -> bool:
        """Whether the board's corners stay :data:`IMAGE_MARGIN_PX` inside the image."""
        k = self.request.intrinsics
        uv = project_points(camera_T_board, self.corners, k.matrix, (0, 0, 0, 0, 0))
        return not (
            np.any(uv < IMAGE_MARGIN_PX)
            or np.any(uv[:, 0] > k.width_px - IMAGE_MARGIN_PX)
            or np.any(uv[:, 1] > k.height_px - IMAGE_MARGIN_PX)
        )

    def _problem(self, index: int, q_rad: NDArray) -> Skip | None:
        """Why the arm cannot stand at ``q_rad`` for a calibration pose, or ``None``."""
        from rtgrasp_robot.planning.trajectory import plan_joint_motion

        if min(pos[2] for pos in self.robot.frame_positions(q_rad).values()) < self.floor_z_m:
            return Skip.TOO_LOW
        if self.collisions.contact(q_rad) is not None:
            return Skip.CONTACT
        from_home = plan_joint_motion(self.request.q_seed_rad, q_rad, self.limits, name=f"home to calibration view {index}")
        if not self.checker.check(from_home).ok:
            return Skip.NO_PATH
        return None
