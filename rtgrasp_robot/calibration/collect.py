"""Collecting samples through the driver, and keeping them on disk.

Every motion to a calibration pose is planned with Ruckig and passes the same limit and
workspace checks as a grasp before the driver may execute it. After each motion the arm settles,
the camera captures, and the board must be found before the robot moves on; a pose where it is
not found is retried once and then recorded as a sample without a board, with the reason.

On disk, a samples folder holds ``samples.yaml`` (board, intrinsics, mount, and per sample the
measured joints, ``base_T_tcp``, the detected corner ids and pixels, and ``camera_T_board``) and
one ``sample_NN.png`` per sample, the image the corners were detected in.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.calibration.solve import Sample
from rtgrasp_robot.errors import BoardNotFoundError, ConfigError, PlanningError
from rtgrasp_robot.geometry.board import BoardConfig, BoardDetection, board_pose, detect_board

if TYPE_CHECKING:
    from rtgrasp_robot.calibration.poses import CalibrationPose
    from rtgrasp_robot.geometry.calibration_file import Intrinsics
    from rtgrasp_robot.workcell.cell import Workcell

SAMPLES_FORMAT = "rtgrasp-handeye-samples/1"
SAMPLES_FILE = "samples.yaml"


@dataclass
class RawSample:
    """What was recorded at one pose.

    Attributes:
        index: Sample number (0-based).
        q_rad: Measured joints (7,) [rad].
        base_T_tcp: Forward kinematics of ``q_rad`` [m].
        image_rgb: The captured colour image.
        detection: The board found in it, or ``None``.
        problem: Why there is no detection.
    """

    index: int
    q_rad: NDArray[np.float64]
    base_T_tcp: NDArray[np.float64]
    image_rgb: NDArray[np.uint8]
    detection: BoardDetection | None
    problem: str = ""

    def as_sample(self) -> Sample | None:
        """The solver's view of it (``None`` without a detection)."""
        if self.detection is None:
            return None
        d = self.detection
        return Sample(self.index, self.base_T_tcp, d.ids, d.corners_px, d.camera_T_board, d.reprojection_px)


def move_to(cell: Workcell, q_goal_rad: NDArray, name: str) -> None:
    """Plan, check and execute a rest-to-rest motion, like every motion of a trial.

    Raises:
        PlanningError: The motion could not be planned or failed a check; the robot did not move.
    """
    from rtgrasp_robot.planning.plan_checker import plan_checker
    from rtgrasp_robot.planning.trajectory import plan_joint_motion

    q = cell.driver.q_rad
    trajectory = plan_joint_motion(q, q_goal_rad, cell.robot.limits.scaled(cell.config.motion.speed_scale), name=name)
    plan_checker(cell.robot, cell.envelope).check(trajectory, q).raise_for_failure()
    cell.driver.execute(trajectory)


def capture_sample(
    cell: Workcell, index: int, board: BoardConfig, camera_matrix: NDArray, distortion: tuple[float, ...], settle_s: float
) -> RawSample:
    """Let the arm settle, capture and look for the board."""
    cell.driver.wait(settle_s)
    q = cell.driver.q_rad
    frame = cell.camera.capture()
    try:
        detection: BoardDetection | None = detect_board(frame.color_rgb, board, camera_matrix, distortion)
        problem = ""
    except BoardNotFoundError as err:
        detection, problem = None, str(err)
    return RawSample(index, q, cell.robot.fk(q), frame.color_rgb, detection, problem)


def collect_automatic(
    cell: Workcell,
    poses: list[CalibrationPose],
    board: BoardConfig,
    camera_matrix: NDArray,
    distortion: tuple[float, ...],
    *,
    settle_s: float,
    report: Callable[[str], None] = lambda text: None,
    progress: Callable[[], object] = lambda: None,
) -> list[RawSample]:
    """Visit every pose through the driver and take a sample at each.

    Args:
        cell: The connected workcell.
        poses: The pose set.
        board: The board on the flange (or lying still, eye-in-hand).
        camera_matrix: 3x3 K [px].
        distortion: OpenCV distortion coefficients.
        settle_s: Pause before each capture [s].
        report: Receives one line per pose that was skipped or showed no board.
        progress: Called after each pose.

    Returns:
        One sample per pose reached (with or without a board).

    Raises:
        CaptureError: The camera failed.
    """
    samples: list[RawSample] = []
    for k, pose in enumerate(poses):
        try:
            move_to(cell, pose.q_rad, f"calibration pose {k}")
        except PlanningError as first:
            try:  # the direct motion may sweep out of the workspace; try again by way of home
                move_to(cell, np.array(cell.config.robot.home_q_rad), f"calibration pose {k} via home")
                move_to(cell, pose.q_rad, f"calibration pose {k}")
            except PlanningError as err:
                report(f"pose {k}: skipped, the motion failed its checks: {err} (directly: {first})")
                progress()
                continue
        sample = capture_sample(cell, len(samples), board, camera_matrix, distortion, settle_s)
        if sample.detection is None:
            sample = capture_sample(cell, len(samples), board, camera_matrix, distortion, settle_s)
        if sample.detection is None:
            report(f"pose {k}: the board is not visible, recorded without it: {sample.problem}")
        samples.append(sample)
        progress()
    return samples


def collect_manual(
    cell: Workcell,
    board: BoardConfig,
    camera_matrix: NDArray,
    distortion: tuple[float, ...],
    *,
    ask: Callable[[str], str],
    report: Callable[[str], None],
    count: int,
    settle_s: float = 0.0,
) -> list[RawSample]:
    """The operator hand-guides the arm and presses Enter for each sample.

    A sample without the board is discarded and the operator is asked again; typing ``done``
    ends the collection early.

    Returns:
        The samples with a board.
    """
    samples: list[RawSample] = []
    while len(samples) < count:
        answer = ask(
            f"sample {len(samples) + 1}/{count}: move the arm to a new pose (turn the board differently), then press Enter, or type done: "
        )
        if answer.strip().lower() == "done":
            break
        sample = capture_sample(cell, len(samples), board, camera_matrix, distortion, settle_s)
        if sample.detection is None:
            report(f"not taken: {sample.problem}")
            continue
        report(f"sample {len(samples) + 1}: {len(sample.detection.ids)} corners, PnP {sample.detection.reprojection_px:.2f} px")
        samples.append(sample)
    return samples


# --------------------------------------------------------------------------- on disk


def _rows(matrix: NDArray) -> list[list[float]]:
    return [[float(f"{v:.9f}") for v in row] for row in np.asarray(matrix, dtype=float)]


def save_samples(
    folder: Path, samples: list[RawSample], board: BoardConfig, intrinsics: Intrinsics, distortion: tuple[float, ...], mount: str
) -> Path:
    """Write the raw samples (images, corners, robot poses) to ``folder``.

    Returns:
        The ``samples.yaml`` path.
    """
    import cv2

    from rtgrasp_robot.config.loader import dump_yaml, to_plain

    folder.mkdir(parents=True, exist_ok=True)
    entries = []
    for s in samples:
        image = f"sample_{s.index:02d}.png"
        if not cv2.imwrite(str(folder / image), cv2.cvtColor(s.image_rgb, cv2.COLOR_RGB2BGR)):
            raise OSError(f"could not write {folder / image}")
        entry = {"sample": s.index, "image": image, "q_rad": [float(v) for v in s.q_rad], "base_T_tcp": _rows(s.base_T_tcp)}
        if s.detection is not None:
            d = s.detection
            entry |= {
                "corner_ids": [int(i) for i in d.ids],
                "corners_px": [[round(float(u), 4), round(float(v), 4)] for u, v in d.corners_px],
                "camera_T_board": _rows(d.camera_T_board),
                "reprojection_px": round(float(d.reprojection_px), 4),
            }
        else:
            entry["problem"] = s.problem
        entries.append(entry)
    doc = {
        "format": SAMPLES_FORMAT,
        "mount": mount,
        "board": to_plain(board),
        "intrinsics": to_plain(intrinsics),
        "distortion": [float(d) for d in distortion],
        "samples": entries,
    }
    path = folder / SAMPLES_FILE
    path.write_text(dump_yaml(doc), encoding="utf-8")
    return path


@dataclass(frozen=True)
class SampleSet:
    """Samples read back from disk."""

    mount: str
    board: BoardConfig
    intrinsics: Intrinsics
    distortion: tuple[float, ...]
    samples: list[Sample]
    without_board: list[tuple[int, str]]


def load_samples(folder: Path, *, redetect: bool = False) -> SampleSet:
    """Read a samples folder.

    Args:
        folder: The folder :func:`save_samples` wrote.
        redetect: Detect the board again in the saved images instead of using the saved corners.

    Raises:
        ConfigError: The folder or its ``samples.yaml`` is missing or malformed.
    """
    import cv2
    import yaml

    from rtgrasp_robot.config.loader import load
    from rtgrasp_robot.geometry.calibration_file import Intrinsics

    path = Path(folder) / SAMPLES_FILE
    if not path.is_file():
        raise ConfigError(str(path), "", "does not exist: point --samples at a folder written by 'rtgrasp-robot calibrate'")
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
        if doc.get("format") != SAMPLES_FORMAT:
            raise ValueError(f"format is {doc.get('format')!r}, expected {SAMPLES_FORMAT!r}")
        board = load(BoardConfig, doc["board"], str(path), "board")
        intrinsics = load(Intrinsics, doc["intrinsics"], str(path), "intrinsics")
        distortion = tuple(float(v) for v in doc["distortion"])
        samples, without = [], []
        for e in doc["samples"]:
            base_T_tcp = np.array(e["base_T_tcp"], dtype=float)
            if redetect:
                bgr = cv2.imread(str(Path(folder) / e["image"]), cv2.IMREAD_COLOR)
                if bgr is None:
                    raise ValueError(f"image {e['image']} is missing")
                try:
                    d = detect_board(np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8), board, intrinsics.matrix, distortion)
                except BoardNotFoundError as err:
                    without.append((int(e["sample"]), str(err)))
                    continue
                samples.append(Sample(int(e["sample"]), base_T_tcp, d.ids, d.corners_px, d.camera_T_board, d.reprojection_px))
            elif "corner_ids" in e:
                ids = np.array(e["corner_ids"], dtype=np.int64)
                corners = np.array(e["corners_px"], dtype=float)
                camera_T_board, rms = board_pose(ids, corners, board, intrinsics.matrix, distortion)
                samples.append(Sample(int(e["sample"]), base_T_tcp, ids, corners, camera_T_board, rms))
            else:
                without.append((int(e["sample"]), str(e.get("problem", "no board"))))
    except (KeyError, TypeError, ValueError, AttributeError, IndexError, yaml.YAMLError, cv2.error) as err:
        mark = getattr(err, "problem_mark", None)
        if mark is not None:  # a YAML syntax error: where, and what
            problem = f"not valid YAML at line {mark.line + 1}: {getattr(err, 'problem', '')}"
        else:
            problem = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ConfigError(str(path), "", f"is malformed ({problem}); collect the samples again with 'rtgrasp-robot calibrate'") from None
    return SampleSet(str(doc.get("mount", "eye-to-hand")), board, intrinsics, distortion, samples, without)


def now_utc_iso() -> str:
    """The current time, ISO 8601 UTC, to the second."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
