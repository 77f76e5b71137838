"""``rtgrasp-robot calibrate``: hand-eye calibration, the printable board, the check, the crop.

``calibrate --name NAME`` collects samples (automatic pose set through the driver, or
``--manual``), saves them to ``calibration/NAME-samples/``, solves with every OpenCV method and
writes ``calibration/NAME.yaml``. ``calibrate solve`` re-solves saved samples; ``calibrate board``
writes the printable board; ``calibrate check`` points the TCP at the corners of a board lying on
the table; ``calibrate crop`` chooses the workspace crop and saves it with the calibration.
Each handler checks its options and calls one function of :mod:`rtgrasp_robot.calibration.workflow`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from rtgrasp_robot.cli.numbers import Whole
from rtgrasp_robot.cli.options import force_option, sim_truth_file, sim_truth_overrides, workcell_options

if TYPE_CHECKING:
    from rtgrasp_robot.calibration.solve import HandEyeResult
    from rtgrasp_robot.calibration.workflow import WrittenCalibration
    from rtgrasp_robot.workcell.schema import WorkcellConfig


def _workcell_options() -> argparse.ArgumentParser:
    """The options every calibrate action shares, as a parent parser: the workcell's and ``--calibration``."""
    parser = argparse.ArgumentParser(add_help=False, parents=[workcell_options(set_example="handeye.board.square_m=0.025")])
    parser.add_argument("--calibration", metavar="FILE", help="calibration file to use (overrides camera.calibration)")
    return parser


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``calibrate`` verb and its actions."""
    common = _workcell_options()
    parser = verbs.add_parser(
        "calibrate",
        help="hand-eye calibration of the camera (and: board, solve, check, crop)",
        description="Calibrate base_T_camera. Eye-to-hand (default): the camera is fixed and the ChArUco board "
        "(handeye.board) is on the flange. The robot visits an automatic pose set through the driver, every motion "
        "planned and checked; the raw samples go to calibration/NAME-samples/ and the result to calibration/NAME.yaml.",
        parents=[common, force_option("overwrite an existing calibration/NAME.yaml")],
    )
    parser.add_argument("--name", metavar="NAME", help="write calibration/NAME.yaml and calibration/NAME-samples/")
    parser.add_argument("--poses", type=Whole(ge=1), metavar="N", help="poses in the automatic set (default: handeye.poses, at least 15)")
    parser.add_argument("--eye-in-hand", action="store_true", help="the camera is on the flange and the board lies still")
    parser.add_argument("--manual", action="store_true", help="hand-guide the arm and press Enter for each sample")
    parser.set_defaults(handler=handle_collect)
    actions = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))

    board = actions.add_parser(
        "board",
        help="write the printable board (PDF or PNG) at its exact size",
        parents=[common, force_option("replace an existing board file")],
    )
    board.add_argument("--out", type=Path, required=True, metavar="FILE", help="board.pdf or board.png")
    board.set_defaults(handler=handle_board)

    solve = actions.add_parser(
        "solve", help="solve again from saved samples", parents=[common, force_option("overwrite an existing calibration/NAME.yaml")]
    )
    solve.add_argument("--samples", type=Path, required=True, metavar="DIR", help="a samples folder written by calibrate")
    solve.add_argument("--name", required=True, metavar="NAME", help="write calibration/NAME.yaml")
    solve.add_argument("--redetect", action="store_true", help="detect the board again in the saved images")
    solve.set_defaults(handler=handle_solve)

    check = actions.add_parser(
        "check", help="point the TCP at the corners of a board lying on the table and report the error in mm", parents=[common]
    )
    check.set_defaults(handler=handle_check)

    crop = actions.add_parser(
        "crop", help="choose the workspace crop on a captured frame and save it with the calibration", parents=[common]
    )
    crop.add_argument("--box", metavar="U0,V0[,W,H]", help="the crop's top-left pixel (and size, default 400x400), without asking")
    crop.set_defaults(handler=handle_crop)


# --------------------------------------------------------------------------- shared


def _config(args: argparse.Namespace, extra: list[str] | None = None) -> tuple[WorkcellConfig, str]:
    """The workcell the options describe, and where it came from; nothing is built yet."""
    from rtgrasp_robot.workcell.schema import build_raw, load_workcell

    overrides = list(extra or [])
    if args.calibration:
        overrides.append(f"camera.calibration={Path(args.calibration).resolve()}")
    raw = build_raw(args.config, overrides + sim_truth_overrides(args) + args.set, {"driver": args.driver, "camera": args.camera})
    source = str(args.config) if args.config else "<built-in workcell>"
    return load_workcell(raw, source), source


def _say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _needs_typed_answers(args: argparse.Namespace) -> bool:
    """Typed answers (a number, a box) need an operator at a terminal; ``--yes`` cannot give them."""
    return args.yes or not sys.stdin.isatty()


def _print_result(result: HandEyeResult) -> None:
    from rtgrasp_robot.calibration.solve import WARN_RESIDUAL_MM

    best = result.best
    print(f"{'method':<11} {'rms mm':>8} {'max mm':>8} {'rms deg':>8} {'rms px':>8}")
    for c in result.candidates:
        mark = "*" if c is best else " "
        print(
            f"{mark}{c.method:<10} {c.translation_rms_mm:8.2f} {c.translation_max_mm:8.2f} {c.rotation_rms_deg:8.3f} {c.reprojection_rms_px:8.2f}"
        )
    for method, reason in result.failed:
        print(f" {method:<10} failed: {reason}")
    print(f"\nper sample ({best.method}):  sample  mm  deg  px")
    for r in best.residuals:
        print(f"  {r.index:3d}  {r.translation_mm:6.2f}  {r.rotation_deg:6.3f}  {r.reprojection_px:6.2f}")
    for index, reason in result.rejected:
        print(f"  rejected sample {index}: {reason}")
    print(
        f"\n{len(result.used)} of {result.total} samples used; best: {best.method}, RMS {best.translation_rms_mm:.2f} mm / {best.rotation_rms_deg:.3f} deg"
    )
    if best.translation_rms_mm > WARN_RESIDUAL_MM:
        bar = "!" * 78
        _say(f"{bar}\nWARNING: {result.warnings[0]}\n{bar}")


def _report_written(written: WrittenCalibration) -> int:
    """Print the solution, the file written and how to use it; the exit code."""
    _print_result(written.result)
    path = written.path
    print(f"\nwrote {path}  (base_T_camera: p_base = base_T_camera @ p_camera)")
    if written.simulated:
        where = "--sim-truth" if Path(written.truth).resolve() == sim_truth_file() else f"--set camera.truth={written.truth}"
        print(f"check it in the simulation with: rtgrasp-robot calibrate check --calibration {path} {where}")
        print(f"use it in the simulation with: rtgrasp-robot run --objects household.yaml --set camera.calibration={path} {where}")
    else:
        print(f"use it with: rtgrasp-robot run --objects household.yaml --config WORKCELL --set camera.calibration={path}")
    return 0


# --------------------------------------------------------------------------- actions


def handle_collect(args: argparse.Namespace) -> int:
    """Collect samples, solve, write the calibration."""
    from rtgrasp_robot.calibration.poses import MIN_POSES
    from rtgrasp_robot.calibration.workflow import CalibrationEnd, collect_calibration
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.trials.operator import Operator

    if not args.name:
        raise UsageError("calibrate needs --name NAME (the result goes to calibration/NAME.yaml)")
    if args.poses is not None and args.poses < MIN_POSES:
        raise UsageError(f"--poses must be at least {MIN_POSES}, got {args.poses}")
    if args.manual and _needs_typed_answers(args):
        raise UsageError("--manual needs an operator at a terminal to hand-guide the arm and press Enter; drop --yes")
    config, source = _config(args, ["handeye.mount=eye-in-hand"] if args.eye_in_hand else [])
    result = collect_calibration(
        config,
        source,
        args.name,
        Operator(assume_yes=args.yes),
        force=args.force,
        poses=args.poses,
        manual=args.manual,
        say=_say,
    )
    if result.end is CalibrationEnd.DECLINED or result.written is None:  # a collection that ran wrote its file
        _say("stopped before moving the robot")
        return 1
    return _report_written(result.written)


def handle_solve(args: argparse.Namespace) -> int:
    """Solve saved samples again."""
    from rtgrasp_robot.calibration.workflow import solve_saved_samples

    config, source = _config(args)
    return _report_written(solve_saved_samples(config, source, args.samples, args.name, force=args.force, redetect=args.redetect))


def handle_board(args: argparse.Namespace) -> int:
    """Write the printable board."""
    from rtgrasp_robot.calibration.workflow import write_board
    from rtgrasp_robot.config.outputs import check_output_file
    from rtgrasp_robot.workcell.schema import build_raw, load_workcell

    check_output_file(args.out, force=args.force, parents=True)
    raw = build_raw(args.config, args.set, {})
    result = write_board(load_workcell(raw, str(args.config) if args.config else "<built-in workcell>"), args.out)
    print(f"wrote {result.path}: {result.description}")
    print("print it at 100 % (actual size), check the 100 mm bar, and glue it flat to a rigid plate")
    return 0


def handle_check(args: argparse.Namespace) -> int:
    """Point the TCP at board corners and report the error."""
    from rtgrasp_robot.calibration.workflow import CalibrationEnd, check_calibration
    from rtgrasp_robot.trials.operator import Operator

    config, source = _config(args)
    result = check_calibration(config, source, Operator(assume_yes=args.yes), say=_say)
    report = result.report
    if result.end is CalibrationEnd.DECLINED or report is None:  # a check that ran has its report
        return 1
    print(
        f"calibration check passed: {result.calibration}\n  board {report.level.height_error_mm:+.1f} mm from the table top, "
        f"tilt {report.level.tilt_deg:.2f} deg\n  pointing error (measured by {report.measured_by}): "
        + ", ".join(f"{e:.1f}" for e in report.point_errors_mm)
        + f" mm; max {report.max_error_mm:.1f} mm <= {result.limit_mm:.1f} mm"
    )
    return 0


def handle_crop(args: argparse.Namespace) -> int:
    """Choose the crop and save it into the calibration file."""
    from rtgrasp_robot.calibration.workflow import choose_crop, parse_box
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.trials.operator import Operator

    if args.box is None and _needs_typed_answers(args):
        raise UsageError("calibrate crop without --box asks the operator at a terminal; pass --box U0,V0[,W,H]")
    box = parse_box(args.box) if args.box is not None else None
    config, source = _config(args)
    result = choose_crop(config, source, Operator(assume_yes=args.yes), box, say=_say)
    u0, v0, width, height = result.box
    print(f"saved the crop {width}x{height} at ({u0}, {v0}) in {result.calibration} (preview: {result.preview})")
    return 0
