"""Solve hand-eye calibration with every OpenCV method, judge each by its residuals, reject outliers.

Frames: ``base`` (robot base), ``tcp`` (``panda_hand_tcp``, where the board or camera is
mounted), ``camera`` (optical frame) and ``board`` (see :mod:`rtgrasp_robot.geometry.board`). Each sample gives
``base_T_tcp`` (forward kinematics of the measured joints) and ``camera_T_board`` (PnP of the
detected corners). The chain that must close is

* eye-to-hand (camera fixed, board on the flange): ``base_T_tcp @ tcp_T_board = base_T_camera @ camera_T_board``;
  unknowns ``base_T_camera`` (the result) and ``tcp_T_board``;
* eye-in-hand (camera on the flange, board fixed): ``base_T_tcp @ tcp_T_camera @ camera_T_board = base_T_board``;
  unknowns ``tcp_T_camera`` (the result) and ``base_T_board``.

A sample's residual is how far the two sides of its chain put the board: the distance between
the board centres [mm] and the angle between the board orientations [deg], both in the base
frame; and the RMS distance between the detected corners and the corners the solution predicts
[px]. OpenCV's five hand-eye methods and two robot-world/hand-eye methods are run, plus a
Levenberg-Marquardt refinement of the best of them on the corner reprojection error; the
solution with the smallest RMS corner reprojection residual wins (it weighs every corner of every
view, where the board-centre residual mixes in each view's PnP depth error).

Outliers are removed one at a time before the refinement: while the worst sample of the linear
solution with the smallest median reprojection residual stands out from the others (by five
median absolute deviations, three times the median and 2.5 px of corner reprojection), it is
rejected with its numbers, and everything is solved again, up to 30 % of the samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.calibration.poses import check_rotation_diversity
from rtgrasp_robot.errors import CalibrationError, TooFewSamplesError
from rtgrasp_robot.geometry.board import MAX_DETECTION_REPROJECTION_PX, MIN_CORNERS, BoardConfig, project_points
from rtgrasp_robot.geometry.transforms import invert, make_transform, rotation_angle_rad

MOUNTS = ("eye-to-hand", "eye-in-hand")
HAND_EYE_METHODS = ("tsai", "park", "horaud", "andreff", "daniilidis")
ROBOT_WORLD_METHODS = ("li", "shah")
REFINED = "refined"
MIN_SAMPLES = 10
WARN_RESIDUAL_MM = 5.0
OUTLIER_FLOOR_PX = 2.5
OUTLIER_MADS = 5.0
MAX_REJECTED_FRACTION = 0.3


@dataclass(frozen=True)
class Sample:
    """One robot pose with the board detected in one image.

    Attributes:
        index: The sample's number in the collection (0-based).
        base_T_tcp: TCP pose from forward kinematics [m].
        ids: ChArUco corner ids, (N,).
        corners_px: Detected corner positions, (N, 2) [px].
        camera_T_board: Board pose from PnP [m].
        reprojection_px: RMS reprojection error of the PnP pose [px].
    """

    index: int
    base_T_tcp: NDArray[np.float64]
    ids: NDArray[np.int64]
    corners_px: NDArray[np.float64]
    camera_T_board: NDArray[np.float64]
    reprojection_px: float


@dataclass(frozen=True)
class SampleResidual:
    """How well one sample agrees with a solution.

    Attributes:
        index: The sample.
        translation_mm: Distance between the board centres the two sides of the chain give [mm].
        rotation_deg: Angle between their board orientations [deg].
        reprojection_px: RMS distance of detected to predicted corners [px].
    """

    index: int
    translation_mm: float
    rotation_deg: float
    reprojection_px: float


@dataclass(frozen=True)
class Solution:
    """One solver's answer.

    Attributes:
        method: ``tsai``, ``park``, ``horaud``, ``andreff``, ``daniilidis``, ``li``, ``shah`` or ``refined``.
        mount: ``eye-to-hand`` or ``eye-in-hand``.
        result_T: ``base_T_camera`` (eye-to-hand) or ``tcp_T_camera`` (eye-in-hand) [m].
        other_T: ``tcp_T_board`` (eye-to-hand) or ``base_T_board`` (eye-in-hand) [m].
        residuals: Per used sample.
    """

    method: str
    mount: str
    result_T: NDArray[np.float64]
    other_T: NDArray[np.float64]
    residuals: tuple[SampleResidual, ...]

    @property
    def translation_rms_mm(self) -> float:
        """RMS board-centre residual [mm]."""
        return float(np.sqrt(np.mean([r.translation_mm**2 for r in self.residuals])))

    @property
    def rotation_rms_deg(self) -> float:
        """RMS orientation residual [deg]."""
        return float(np.sqrt(np.mean([r.rotation_deg**2 for r in self.residuals])))

    @property
    def reprojection_rms_px(self) -> float:
        """RMS corner reprojection residual [px]."""
        return float(np.sqrt(np.mean([r.reprojection_px**2 for r in self.residuals])))

    @property
    def translation_max_mm(self) -> float:
        """Largest board-centre residual [mm]."""
        return max(r.translation_mm for r in self.residuals)

    @property
    def rotation_max_deg(self) -> float:
        """Largest orientation residual [deg]."""
        return max(r.rotation_deg for r in self.residuals)


@dataclass(frozen=True)
class HandEyeResult:
    """The chosen solution, the others, and what was rejected.

    Attributes:
        best: The solution with the smallest RMS corner reprojection residual.
        candidates: Every solution that was computed, best first.
        failed: ``(method, reason)`` for solvers that gave no usable answer.
        rejected: ``(sample index, reason)`` for every rejected sample.
        used: Indices of the samples the best solution is computed from.
        total: Number of samples given.
    """

    best: Solution
    candidates: tuple[Solution, ...]
    failed: tuple[tuple[str, str], ...]
    rejected: tuple[tuple[int, str], ...]
    used: tuple[int, ...]
    total: int
    warnings: tuple[str, ...] = field(default=())

    @property
    def mount(self) -> str:
        """``eye-to-hand`` or ``eye-in-hand``."""
        return self.best.mount


# --------------------------------------------------------------------------- helpers


def _rotation(rotvec: NDArray) -> NDArray[np.float64]:
    import cv2

    return np.asarray(cv2.Rodrigues(np.asarray(rotvec, dtype=float).reshape(3, 1))[0], dtype=np.float64)


def average_transform(transforms: list[NDArray]) -> NDArray[np.float64]:
    """The chordal mean of rigid transforms: mean translation, nearest rotation to the mean matrix."""
    stack = np.asarray(transforms, dtype=float)
    u, _, vt = np.linalg.svd(stack[:, :3, :3].mean(axis=0))
    rotation = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    return make_transform(rotation, stack[:, :3, 3].mean(axis=0))


def board_in_base(mount: str, base_T_tcp: NDArray, result_T: NDArray, other_T: NDArray, camera_T_board: NDArray) -> tuple[NDArray, NDArray]:
    """The board's pose in the base frame from the two sides of the chain: (robot side, camera side)."""
    if mount == "eye-to-hand":
        return base_T_tcp @ other_T, result_T @ camera_T_board
    return other_T, base_T_tcp @ result_T @ camera_T_board


def predicted_camera_T_board(mount: str, base_T_tcp: NDArray, result_T: NDArray, other_T: NDArray) -> NDArray[np.float64]:
    """Where a solution says the camera sees the board at robot pose ``base_T_tcp``."""
    if mount == "eye-to-hand":
        return invert(result_T) @ base_T_tcp @ other_T
    return invert(base_T_tcp @ result_T) @ other_T


def sample_residuals(
    mount: str, result_T: NDArray, other_T: NDArray, samples: list[Sample], board: BoardConfig, camera_matrix: NDArray, distortion: NDArray
) -> tuple[SampleResidual, ...]:
    """Residuals of every sample under one solution."""
    centre = np.append(board.centre_board_m, 1.0)
    corners = board.corners_board_m()
    out = []
    for s in samples:
        robot_side, camera_side = board_in_base(mount, s.base_T_tcp, result_T, other_T, s.camera_T_board)
        translation_mm = float(np.linalg.norm((robot_side @ centre - camera_side @ centre)[:3]) * 1000)
        rotation_deg = math.degrees(rotation_angle_rad(robot_side[:3, :3], camera_side[:3, :3]))
        predicted = project_points(
            predicted_camera_T_board(mount, s.base_T_tcp, result_T, other_T), corners[s.ids], camera_matrix, distortion
        )
        reprojection_px = float(np.sqrt(np.mean(np.sum((predicted - s.corners_px) ** 2, axis=1))))
        out.append(SampleResidual(s.index, translation_mm, rotation_deg, reprojection_px))
    return tuple(out)


# --------------------------------------------------------------------------- solvers


def _opencv_solutions(mount: str, samples: list[Sample]) -> tuple[list[tuple[str, NDArray, NDArray]], list[tuple[str, str]]]:
    """Every OpenCV method's (method, result_T, other_T), and the methods that failed."""
    import cv2

    G = [s.base_T_tcp for s in samples]
    C = [s.camera_T_board for s in samples]
    G_inv = [invert(g) for g in G]
    solutions: list[tuple[str, NDArray, NDArray]] = []
    failed: list[tuple[str, str]] = []
    # calibrateHandEye solves base_T_gripper_i @ X @ target_T... for X = gripper_T_cam; eye-to-hand
    # passes tcp_T_base as "gripper2base", which makes X = base_T_camera.
    robot = G if mount == "eye-in-hand" else G_inv
    for name in HAND_EYE_METHODS:
        flag = getattr(cv2, f"CALIB_HAND_EYE_{name.upper()}")
        try:
            R, t = cv2.calibrateHandEye(
                [g[:3, :3] for g in robot], [g[:3, 3] for g in robot], [c[:3, :3] for c in C], [c[:3, 3] for c in C], method=flag
            )
        except cv2.error as err:
            failed.append((name, str(err).strip().splitlines()[-1]))
            continue
        X = make_transform(R, np.asarray(t).ravel())
        if not np.all(np.isfinite(X)) or abs(np.linalg.det(X[:3, :3]) - 1) > 1e-3:
            failed.append((name, "no finite rotation"))
            continue
        if mount == "eye-to-hand":
            Y = average_transform([gi @ X @ c for gi, c in zip(G_inv, C)])  # tcp_T_board
        else:
            Y = average_transform([g @ X @ c for g, c in zip(G, C)])  # base_T_board
        solutions.append((name, X, Y))
    # calibrateRobotWorldHandEye solves cam_T_world_i @ world_T_base = cam_T_gripper @ gripper_T_base_i.
    # eye-to-hand:  camera_T_board_i @ board_T_tcp = camera_T_base @ base_T_tcp_i
    # eye-in-hand:  camera_T_board_i @ board_T_base = camera_T_tcp @ tcp_T_base_i
    moving = G if mount == "eye-to-hand" else G_inv
    for name in ROBOT_WORLD_METHODS:
        flag = getattr(cv2, f"CALIB_ROBOT_WORLD_HAND_EYE_{name.upper()}")
        try:
            R_w, t_w, R_g, t_g = cv2.calibrateRobotWorldHandEye(
                [c[:3, :3] for c in C],
                [c[:3, 3].reshape(3, 1) for c in C],
                [m[:3, :3] for m in moving],
                [m[:3, 3].reshape(3, 1) for m in moving],
                method=flag,
            )
        except cv2.error as err:
            failed.append((name, str(err).strip().splitlines()[-1]))
            continue
        board_T_other = make_transform(R_w, np.asarray(t_w).ravel())
        camera_T_mount = make_transform(R_g, np.asarray(t_g).ravel())
        if not (np.all(np.isfinite(board_T_other)) and np.all(np.isfinite(camera_T_mount))):
            failed.append((name, "no finite solution"))
            continue
        solutions.append((name, invert(camera_T_mount), invert(board_T_other)))
    return solutions, failed


def _right_perturb(T: NDArray, delta: NDArray) -> NDArray[np.float64]:
    return T @ make_transform(_rotation(delta[:3]), delta[3:])


def refine(
    mount: str,
    result_T: NDArray,
    other_T: NDArray,
    samples: list[Sample],
    board: BoardConfig,
    camera_matrix: NDArray,
    distortion: NDArray,
    *,
    iterations: int = 30,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Levenberg-Marquardt on both unknowns, minimising the corner reprojection error [px].

    Returns:
        The refined ``(result_T, other_T)``.
    """
    corners = board.corners_board_m()
    points = [corners[s.ids] for s in samples]
    detected = np.concatenate([s.corners_px.ravel() for s in samples])

    def residual(X: NDArray, Y: NDArray) -> NDArray:
        predicted = [
            project_points(predicted_camera_T_board(mount, s.base_T_tcp, X, Y), p, camera_matrix, distortion).ravel()
            for s, p in zip(samples, points)
        ]
        return np.concatenate(predicted) - detected

    X, Y = np.asarray(result_T, dtype=float), np.asarray(other_T, dtype=float)
    r = residual(X, Y)
    cost = float(r @ r)
    damping = 1e-3
    eps = 1e-7
    for _ in range(iterations):
        J = np.empty((len(r), 12))
        for k in range(12):
            d = np.zeros(12)
            d[k] = eps
            J[:, k] = (residual(_right_perturb(X, d[:6]), _right_perturb(Y, d[6:])) - r) / eps
        H, g = J.T @ J, J.T @ r
        improved = False
        for _ in range(10):
            step = -np.linalg.solve(H + damping * np.diag(np.diag(H) + 1e-12), g)
            X_new, Y_new = _right_perturb(X, step[:6]), _right_perturb(Y, step[6:])
            r_new = residual(X_new, Y_new)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                X, Y, r = X_new, Y_new, r_new
                improved = cost - cost_new > 1e-12 * max(cost, 1.0)
                cost = cost_new
                damping = max(damping / 10, 1e-9)
                break
            damping *= 10
        if not improved:
            break
    return X, Y


def _robust_limit(values: NDArray, floor: float) -> tuple[float, float]:
    """(median, limit): a value beyond the limit stands out from the others."""
    median = float(np.median(values))
    mad = 1.4826 * float(np.median(np.abs(values - median)))
    return median, max(floor, median + OUTLIER_MADS * mad, 3 * median)


def _outlier(residuals: tuple[SampleResidual, ...]) -> tuple[int, str] | None:
    """The worst sample if it stands out from the rest, with the reason.

    Judged on the corner reprojection residual [px]: the board-centre [mm] and orientation [deg]
    residuals are reported but not judged, since they carry each view's own PnP error (depth
    along the line of sight, a fraction of a degree for a frontal board) where the reprojection
    of every corner does not.
    """
    t = np.array([r.translation_mm for r in residuals])
    px = np.array([r.reprojection_px for r in residuals])
    med_px, limit_px = _robust_limit(px, OUTLIER_FLOOR_PX)
    worst = int(np.argmax(px))
    if px[worst] <= limit_px:
        return None
    r = residuals[worst]
    return r.index, (
        f"residual {r.reprojection_px:.1f} px ({r.translation_mm:.1f} mm, {r.rotation_deg:.2f} deg) against a median of "
        f"{med_px:.1f} px ({float(np.median(t)):.1f} mm; limit {limit_px:.1f} px): its robot pose and its board view "
        "disagree with the other samples (the board shifted on its mount, a stale joint reading, or motion blur)"
    )


def screen_samples(
    samples: list[Sample], *, max_reprojection_px: float = MAX_DETECTION_REPROJECTION_PX, min_corners: int = MIN_CORNERS
) -> tuple[list[Sample], list[tuple[int, str]]]:
    """Drop samples whose board detection is too poor to use, with the reason."""
    kept, rejected = [], []
    for s in samples:
        if len(s.ids) < min_corners:
            rejected.append((s.index, f"only {len(s.ids)} board corners detected (at least {min_corners})"))
        elif s.reprojection_px > max_reprojection_px:
            rejected.append(
                (
                    s.index,
                    f"poor board detection: PnP reprojection {s.reprojection_px:.2f} px > {max_reprojection_px:.2f} px (blur, glare or a bent board)",
                )
            )
        else:
            kept.append(s)
    return kept, rejected


def solve_hand_eye(
    samples: list[Sample],
    board: BoardConfig,
    camera_matrix: NDArray,
    distortion: NDArray | tuple[float, ...],
    *,
    mount: str = "eye-to-hand",
    min_samples: int = MIN_SAMPLES,
    reject_outliers: bool = True,
) -> HandEyeResult:
    """Solve with every method, reject outliers, pick the solution with the smallest residual.

    Args:
        samples: The collected samples.
        board: The board the samples show.
        camera_matrix: 3x3 intrinsics K [px].
        distortion: OpenCV distortion coefficients.
        mount: ``eye-to-hand`` (camera fixed, board on the flange) or ``eye-in-hand``.
        min_samples: Fewest usable samples to solve from.
        reject_outliers: Remove, one at a time, the worst sample while it stands out.

    Returns:
        The result.

    Raises:
        ValueError: ``mount`` is unknown.
        TooFewSamplesError: Fewer than ``min_samples`` usable samples.
        DegeneratePoseSetError: The robot rotations do not span two axes.
        CalibrationError: No solver gave an answer.
    """
    if mount not in MOUNTS:
        raise ValueError(f"mount must be one of {', '.join(MOUNTS)}, got {mount!r}")
    K = np.asarray(camera_matrix, dtype=float)
    dist = np.asarray(distortion, dtype=float)
    used, rejected = screen_samples(list(samples))
    if len(used) < min_samples:
        raise TooFewSamplesError(len(used), min_samples, rejected)
    check_rotation_diversity([s.base_T_tcp[:3, :3] for s in used])
    max_outliers = int(MAX_REJECTED_FRACTION * len(used))
    outliers = 0
    while True:
        found, failed = _opencv_solutions(mount, used)
        if not found:
            raise CalibrationError("no hand-eye solver gave an answer: " + "; ".join(f"{m}: {r}" for m, r in failed))
        candidates = [Solution(m, mount, X, Y, sample_residuals(mount, X, Y, used, board, K, dist)) for m, X, Y in found]
        # Outliers are judged on the linear solution with the smallest median reprojection
        # residual: least squares (the refinement) would spread one bad sample over all others.
        start = min(candidates, key=lambda c: float(np.median([r.reprojection_px for r in c.residuals])))
        outlier = _outlier(start.residuals) if reject_outliers else None
        if outlier is None or outliers >= max_outliers or len(used) - 1 < min_samples:
            X, Y = refine(mount, start.result_T, start.other_T, used, board, K, dist)
            candidates.append(Solution(REFINED, mount, X, Y, sample_residuals(mount, X, Y, used, board, K, dist)))
            candidates.sort(key=lambda c: c.reprojection_rms_px)
            best = candidates[0]
            break
        rejected.append(outlier)
        outliers += 1
        used = [s for s in used if s.index != outlier[0]]
    warnings = []
    if best.translation_rms_mm > WARN_RESIDUAL_MM:
        warnings.append(
            f"the best solution ({best.method}) leaves an RMS residual of {best.translation_rms_mm:.1f} mm, above "
            f"{WARN_RESIDUAL_MM:.0f} mm: do not trust it for grasping. Check the board is rigidly mounted and flat, "
            "its printed size matches square_m/marker_m, the intrinsics are the camera's, and re-collect"
        )
    return HandEyeResult(
        best=best,
        candidates=tuple(candidates),
        failed=tuple(failed),
        rejected=tuple(rejected),
        used=tuple(s.index for s in used),
        total=len(samples),
        warnings=tuple(warnings),
    )
