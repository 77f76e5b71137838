"""The ``calibrate`` actions as functions: collect and solve, solve saved samples, check, crop, board.

``rtgrasp-robot calibrate`` calls one of these once its options are checked; a script can call
them too. Each builds the workcell it needs (:func:`rtgrasp_robot.workcell.build.build_workcell`),
asks the operator through an :class:`~rtgrasp_robot.trials.operator.Operator`, reports progress
through ``say`` and returns a result for the caller to print.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.calibration.check import CheckReport, run_check
from rtgrasp_robot.calibration.collect import (
    RawSample,
    collect_automatic,
    collect_manual,
    load_samples,
    now_utc_iso,
    save_samples,
)
from rtgrasp_robot.calibration.crop_preview import write_crop_preview
from rtgrasp_robot.calibration.poses import CalibrationPose, PoseSetRequest, generate_pose_set
from rtgrasp_robot.calibration.record import write_result
from rtgrasp_robot.calibration.sim_board import show_mounted_board, show_table_board
from rtgrasp_robot.calibration.solve import HandEyeResult, solve_hand_eye
from rtgrasp_robot.errors import ConfigError, UsageError
from rtgrasp_robot.geometry.board import BoardConfig, write_printable
from rtgrasp_robot.geometry.calibration_file import CropConfig, Intrinsics, check_crop_fits, write_calibration
from rtgrasp_robot.trials.operator import Operator, require_attended
from rtgrasp_robot.trials.recovery import go_home
from rtgrasp_robot.workcell import build
from rtgrasp_robot.workcell.cell import Workcell
from rtgrasp_robot.workcell.hand_eye import HandEyeConfig
from rtgrasp_robot.workcell.schema import WorkcellConfig

if TYPE_CHECKING:
    from rtgrasp_robot.sim import World

Say = Callable[[str], None]
Box = tuple[int, int, int, int]
"""A crop box in pixels: ``(u0, v0, width, height)``."""

DEFAULT_CROP_SIZE_PX = 400
"""The crop's width and height when ``--box`` gives only its top-left pixel."""


class CalibrationEnd(StrEnum):
    """How a calibrate action that moves the robot ended."""

    DONE = "done"
    """The action ran to its end."""
    DECLINED = "declined"
    """The operator did not confirm the robot may move; it did not."""


@dataclass(frozen=True)
class WrittenCalibration:
    """A solved calibration, written to ``calibration/NAME.yaml``.

    Attributes:
        path: The calibration file written.
        result: The solution, the other candidates and the rejected samples.
        simulated: The workcell has a simulated scene (its camera has a ground truth).
        truth: The simulated camera's ground-truth calibration file.
    """

    path: Path
    result: HandEyeResult
    simulated: bool
    truth: Path


@dataclass(frozen=True)
class CollectResult:
    """What ``calibrate --name NAME`` collected and wrote.

    Attributes:
        end: How the collection ended.
        samples_dir: Where the raw samples were saved (``None`` when declined).
        samples: Samples saved.
        written: The calibration solved from them (``None`` when declined).
    """

    end: CalibrationEnd
    samples_dir: Path | None = None
    samples: int = 0
    written: WrittenCalibration | None = None


@dataclass(frozen=True)
class CheckResult:
    """How ``calibrate check`` ended.

    Attributes:
        end: How the check ended (a failed check raises instead).
        calibration: The calibration file checked.
        report: The board's level and the pointing errors (``None`` when declined).
        limit_mm: The largest accepted pointing error [mm].
    """

    end: CalibrationEnd
    calibration: Path
    report: CheckReport | None
    limit_mm: float


@dataclass(frozen=True)
class CropResult:
    """The crop ``calibrate crop`` saved.

    Attributes:
        box: The crop ``(u0, v0, width, height)`` [px].
        calibration: The calibration file it was saved in.
        preview: The frame with the crop drawn on it.
    """

    box: Box
    calibration: Path
    preview: Path


@dataclass(frozen=True)
class BoardResult:
    """The printable board ``calibrate board`` wrote.

    Attributes:
        path: The PDF or PNG written.
        description: The board's layout and sizes, in words.
    """

    path: Path
    description: str


def _stderr(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- collect and solve


def collect_calibration(
    config: WorkcellConfig,
    source: str,
    name: str,
    operator: Operator,
    *,
    force: bool = False,
    poses: int | None = None,
    manual: bool = False,
    say: Say | None = None,
    show: Say = print,
) -> CollectResult:
    """Collect hand-eye samples, save them, solve with every method and write ``calibration/NAME.yaml``.

    Args:
        config: The workcell; ``config.handeye`` says the mount, board and pose set.
        source: Where the workcell came from, for messages.
        name: The calibration's name: ``calibration/NAME.yaml`` and ``calibration/NAME-samples/``.
        operator: Confirms the robot may move on real hardware; answers each manual sample.
        force: Overwrite an existing ``calibration/NAME.yaml``.
        poses: Poses in the automatic set, or samples to take by hand (default: ``handeye.poses``).
        manual: The operator hand-guides the arm and presses Enter for each sample.
        say: Prints a progress line (stderr by default).
        show: Prints the line that says where the samples were saved (stdout by default), as
            soon as they are, so it is shown even when solving them fails.

    Returns:
        The samples saved and the calibration written, or :attr:`CalibrationEnd.DECLINED`.

    Raises:
        UsageError: Eye-in-hand in the simulation, a real robot with nobody to answer, or a bad
            or taken ``name``.
        TooFewSamplesError: Too few samples show the board well enough to solve.
        CalibrationError: No solver gave an answer.
    """
    tell = say or _stderr
    he = config.handeye
    if he.mount == "eye-in-hand" and config.driver.simulated:
        raise UsageError("the simulated camera is fixed: eye-in-hand needs a camera on the flange (real hardware)")
    require_attended(config.driver, operator)
    cell = build.build_workcell(config, source, with_predictor=False)
    path = calibration_output(config, cell, name, force)
    with cell.camera, cell.driver:
        intrinsics, distortion = camera_intrinsics(cell)
        if cell.world is not None:
            show_mounted_board(cell.world, he, cell.robot.fk(cell.driver.q_rad))
        count = poses or he.poses
        if manual:
            samples = collect_manual(
                cell, he.board, intrinsics.matrix, distortion, ask=operator.ask, report=tell, count=count, settle_s=he.settle_s
            )
        else:
            pose_set = automatic_pose_set(cell, he, intrinsics, count)
            question = f"The robot will visit {len(pose_set)} calibration poses. Is the workspace clear and the board mounted?"
            if not cell.driver.simulated and not operator.confirm(question):
                return CollectResult(CalibrationEnd.DECLINED)
            samples = _visit(cell, pose_set, he, intrinsics.matrix, distortion)
    samples_dir = path.with_name(f"{name}-samples")
    save_samples(samples_dir, samples, he.board, intrinsics, distortion, he.mount)
    show(f"saved {len(samples)} samples to {samples_dir}")
    usable = [sample for s in samples if (sample := s.as_sample()) is not None]
    result = solve_hand_eye(usable, he.board, intrinsics.matrix, distortion, mount=he.mount)
    result = with_missing(result, tuple((s.index, s.problem) for s in samples if s.detection is None), len(samples))
    written = _write(config, cell, path, result, he.board, intrinsics, distortion, samples_dir, name)
    return CollectResult(CalibrationEnd.DONE, samples_dir, len(samples), written)


def automatic_pose_set(cell: Workcell, he: HandEyeConfig, intrinsics: Intrinsics, count: int) -> list[CalibrationPose]:
    """The planned and checked poses the robot visits, from home, for the workcell's mount.

    Raises:
        DegeneratePoseSetError: The poses would not turn the board enough to solve.
        UnreachableError: Too few poses are reachable.
    """
    config = cell.config
    fixed = cell.calibration.base_T_camera if he.mount == "eye-to-hand" else he.base_T_board_still()
    request = PoseSetRequest.for_handeye(he, intrinsics, base_T_fixed=fixed, q_seed_rad=np.array(config.robot.home_q_rad), count=count)
    return generate_pose_set(cell.robot, cell.envelope, request, limits=cell.robot.limits.scaled(config.motion.speed_scale))


def _visit(cell: Workcell, poses: list[CalibrationPose], he: HandEyeConfig, K: NDArray, distortion: tuple[float, ...]) -> list[RawSample]:
    """Visit the poses from home with a progress bar, back home at the end (or on an error)."""
    from tqdm import tqdm

    go_home(cell)
    bar = tqdm(total=len(poses), unit="pose", desc="calibration poses", file=sys.stderr, dynamic_ncols=True)
    try:
        return collect_automatic(
            cell, poses, he.board, K, distortion, settle_s=he.settle_s, report=bar.write, progress=lambda: bar.update(1)
        )
    finally:
        bar.close()
        go_home(cell)


def solve_saved_samples(
    config: WorkcellConfig,
    source: str,
    samples_dir: Path,
    name: str,
    *,
    force: bool = False,
    redetect: bool = False,
) -> WrittenCalibration:
    """Solve a samples folder written by :func:`collect_calibration` again and write ``calibration/NAME.yaml``.

    Args:
        config: The workcell (its robot's home is recorded as the capture pose).
        source: Where the workcell came from, for messages.
        samples_dir: The samples folder.
        name: The calibration's name.
        force: Overwrite an existing ``calibration/NAME.yaml``.
        redetect: Detect the board again in the saved images.

    Returns:
        The calibration written.

    Raises:
        UsageError: A bad or taken ``name``.
        ConfigError: The samples folder cannot be read.
        TooFewSamplesError: Too few samples show the board well enough to solve.
    """
    cell = build.build_workcell(config, source, with_predictor=False)
    path = calibration_output(config, cell, name, force)
    loaded = load_samples(samples_dir, redetect=redetect)
    result = solve_hand_eye(loaded.samples, loaded.board, loaded.intrinsics.matrix, loaded.distortion, mount=loaded.mount)
    result = with_missing(result, tuple(loaded.without_board), len(loaded.samples) + len(loaded.without_board))
    return _write(config, cell, path, result, loaded.board, loaded.intrinsics, loaded.distortion, Path(samples_dir).resolve(), name)


def with_missing(result: HandEyeResult, without_board: tuple[tuple[int, str], ...], total: int) -> HandEyeResult:
    """``result`` with the samples that showed no board first among the rejected ones, and ``total`` samples in all."""
    missing = tuple((index, f"no board: {why}") for index, why in without_board)
    return dataclasses.replace(result, rejected=missing + result.rejected, total=total)


def calibration_output(config: WorkcellConfig, cell: Workcell, name: str, force: bool) -> Path:
    """``calibration/NAME.yaml``, refusing to overwrite a file by accident or the sim's ground truth.

    Raises:
        UsageError: ``name`` is not a plain name, names the simulated camera's ground truth, or
            an existing file without ``force``.
    """
    if not name or "/" in name or name.startswith("."):
        raise UsageError(f"--name must be a plain name like 'lab-2026-12', got {name!r}")
    path = config.resolve(f"calibration/{name}.yaml")
    if cell.world is not None and path.resolve() == _truth(config).resolve():
        raise UsageError(f"{path} is where the simulated camera really is (its ground truth); choose another --name")
    if path.exists() and not force:
        raise UsageError(f"{path} exists; choose another --name or pass --force to overwrite it")
    return path


def camera_intrinsics(cell: Workcell) -> tuple[Intrinsics, tuple[float, ...]]:
    """The camera's own intrinsics and distortion if it reports them, else the calibration file's."""
    reported = cell.camera.factory_intrinsics()
    if reported is not None:
        return reported
    return cell.calibration.intrinsics, tuple(cell.calibration.distortion)


def _truth(config: WorkcellConfig) -> Path:
    return config.resolve(config.camera.scene_calibration() or config.camera.calibration)


def _write(
    config: WorkcellConfig,
    cell: Workcell,
    path: Path,
    result: HandEyeResult,
    board: BoardConfig,
    intrinsics: Intrinsics,
    distortion: tuple[float, ...],
    samples_dir: Path,
    name: str,
) -> WrittenCalibration:
    """Write the calibration, with the samples folder relative to it where it can."""
    home = np.array(config.robot.home_q_rad)
    try:
        samples_ref = str(samples_dir.relative_to(path.parent))
    except ValueError:
        samples_ref = str(samples_dir)
    write_result(
        path,
        name=name,
        result=result,
        board=board,
        intrinsics=intrinsics,
        distortion=distortion,
        crop=cell.calibration.crop,
        samples_dir=samples_ref,
        date=now_utc_iso(),
        base_T_tcp_capture=cell.robot.fk(home),
        capture_q_rad=home,
    )
    return WrittenCalibration(path, result, cell.world is not None, _truth(config))


# --------------------------------------------------------------------------- check


def check_calibration(config: WorkcellConfig, source: str, operator: Operator, *, say: Say | None = None) -> CheckResult:
    """Point the TCP at the corners of a board lying on the table and measure the error.

    In the simulation the board is put in the scene and the scene measures; on hardware the
    operator lays the board down and types each distance.

    Args:
        config: The workcell; its calibration is the one checked.
        source: Where the workcell came from, for messages.
        operator: Confirms the board is down and types the distances (real hardware).
        say: Prints a line per corner (stderr by default).

    Returns:
        The report, or :attr:`CalibrationEnd.DECLINED` when the operator is not ready.

    Raises:
        UsageError: A real robot with nobody to answer.
        BoardNotFoundError: The camera does not see the board.
        CalibrationCheckError: The board is not at table height, or a pointing error exceeds
            ``handeye.check_limit_mm``.
    """
    tell = say or _stderr
    require_attended(config.driver, operator, mover="calibrate check", fix=None)
    he = config.handeye
    cell = build.build_workcell(config, source, with_predictor=False)
    with cell.camera, cell.driver:
        intrinsics, distortion = camera_intrinsics(cell)
        go_home(cell)
        if cell.world is not None:
            measure, measured_by = _scene_measure(cell, cell.world, config), "scene"
        else:
            ready = "Lay the board flat on the table, printed side up, in the camera's view. The robot will point at its corners. Ready?"
            if not operator.confirm(ready):
                return CheckResult(CalibrationEnd.DECLINED, cell.calibration.path, None, he.check_limit_mm)
            measure, measured_by = _operator_measure(operator, he.check_height_m, tell), "operator"
        report = run_check(
            cell,
            he.board,
            intrinsics.matrix,
            distortion,
            height_m=he.check_height_m,
            limit_mm=he.check_limit_mm,
            measure=measure,
            measured_by=measured_by,
            report=tell,
        )
    return CheckResult(CalibrationEnd.DONE, cell.calibration.path, report, he.check_limit_mm)


def _scene_measure(cell: Workcell, world: World, config: WorkcellConfig) -> Callable[[int, NDArray], float]:
    """Put the board on the simulated table (the cell's ``world``); the measure is the TCP's horizontal distance to the true corner [mm]."""
    board = config.handeye.board
    base_T_board = show_table_board(world, board, config.table.origin_m, cell.robot.fk(cell.driver.q_rad))
    corners = board.corners_board_m()

    def measure(corner_id: int, base_T_tcp: NDArray) -> float:
        truth = (base_T_board @ np.append(corners[corner_id], 1.0))[:3]
        return float(np.linalg.norm(base_T_tcp[:2, 3] - truth[:2]) * 1000)

    return measure


def _operator_measure(operator: Operator, height_m: float, tell: Say) -> Callable[[int, Any], float]:
    """The operator types the horizontal distance [mm]; asked again until it is a number."""

    def measure(corner_id: int, base_T_tcp: Any) -> float:
        while True:
            text = operator.ask(
                f"TCP is {height_m * 100:.0f} cm above corner {corner_id}: horizontal distance from the finger tips' centre to the corner, in mm: "
            )
            try:
                return abs(float(text))
            except ValueError:
                tell("type a number of millimetres, e.g. 2.5")

    return measure


# --------------------------------------------------------------------------- crop


def parse_box(text: str) -> Box:
    """``U0,V0`` or ``U0,V0,W,H`` in whole pixels; the size defaults to 400x400.

    Raises:
        UsageError: Not whole pixels, a negative value or an empty size.
    """
    try:
        values = [int(v) for v in text.split(",")]
    except ValueError:
        raise UsageError(f"--box takes whole pixels U0,V0 or U0,V0,W,H, got {text!r}") from None
    if len(values) == 2:
        values += [DEFAULT_CROP_SIZE_PX, DEFAULT_CROP_SIZE_PX]
    if len(values) != 4 or min(values) < 0 or values[2] == 0 or values[3] == 0:
        raise UsageError(f"--box takes U0,V0 or U0,V0,W,H (non-negative, positive size), got {text!r}")
    return values[0], values[1], values[2], values[3]


def choose_crop(config: WorkcellConfig, source: str, operator: Operator, box: Box | None = None, *, say: Say | None = None) -> CropResult:
    """Capture a frame, choose the workspace crop on it and save the crop in the calibration file.

    Args:
        config: The workcell; its calibration file receives the crop.
        source: Where the workcell came from, for messages.
        operator: Keeps or types the box, shown drawn on the preview (when ``box`` is ``None``).
        box: The crop ``(u0, v0, width, height)`` [px], without asking.
        say: Explains an answer that is not a box (stderr by default).

    Returns:
        The crop saved, and where.

    Raises:
        UsageError: The crop leaves the image.
    """
    tell = say or _stderr
    cell = build.build_workcell(config, source, with_predictor=False)
    cal = cell.calibration
    with cell.camera:
        frame = cell.camera.capture()
    preview = cal.path.with_name(f"{cal.path.stem}-crop.png")
    current = cal.crop or config.camera.crop
    if box is None:
        box = _ask_box((current.u0_px, current.v0_px, current.width_px, current.height_px), operator, preview, frame.color_rgb, tell)
    crop = CropConfig(u0_px=box[0], v0_px=box[1], width_px=box[2], height_px=box[3])
    try:
        check_crop_fits(cal.intrinsics, crop, "--box", "crop")
    except ConfigError as err:
        raise UsageError(str(err)) from None
    write_crop_preview(frame.color_rgb, box, preview)
    write_calibration(
        cal.path,
        name=cal.name,
        base_T_camera=cal.base_T_camera,
        intrinsics=cal.intrinsics,
        distortion=cal.distortion,
        crop=crop,
        hand_eye=cal.hand_eye,
    )
    return CropResult(box, cal.path, preview)


def _ask_box(box: Box, operator: Operator, preview: Path, color_rgb: NDArray, tell: Say) -> Box:
    """Show ``box`` on the preview until the operator keeps one (Enter)."""
    while True:
        write_crop_preview(color_rgb, box, preview)
        text = operator.ask(
            f"crop {box[2]}x{box[3]} at ({box[0]}, {box[1]}), drawn in red on {preview} (grid every 100 px). "
            "Enter to keep it, or type U0,V0[,W,H]: "
        )
        if not text:
            return box
        try:
            box = parse_box(text)
        except UsageError as err:
            tell(str(err))


# --------------------------------------------------------------------------- board


def write_board(config: WorkcellConfig, out: Path) -> BoardResult:
    """Write the printable board (``handeye.board``) at its exact size.

    Args:
        config: The workcell; only its ``handeye.board`` is used.
        out: ``board.pdf`` or ``board.png``.

    Returns:
        The file written and the board, in words.

    Raises:
        UsageError: ``out`` is neither a PDF nor a PNG.
    """
    board = config.handeye.board
    try:
        path = write_printable(board, out)
    except ValueError as err:
        raise UsageError(str(err)) from None
    return BoardResult(path, board.describe())
