"""``rtgrasp-robot reevaluate``: another predictor, offline, on a session's logged crops."""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rtgrasp_robot.cli.options import force_option, threads_option
from rtgrasp_robot.workcell.schema import DEFAULT_PREDICTOR

if TYPE_CHECKING:
    from rtgrasp_robot.predictors.predictor import GraspPredictor
    from rtgrasp_robot.record.journal import SessionDir
    from rtgrasp_robot.workcell.schema import WorkcellConfig

REEVALUATIONS = "reevaluations"


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``reevaluate`` verb."""
    parser = verbs.add_parser(
        "reevaluate",
        help="run another predictor on a session's logged crops and compare with the grasps the arm executed",
        description="Predict every finished trial of a session again from its logged crop (colour and depth) and instruction, "
        "and report per object how often the new grasp matches the executed grasp that lifted the object, and how often one "
        "that failed on it (the rectangle metric of `eval`). No robot and no simulator are used.",
        parents=[force_option("replace the outputs of an earlier reevaluation in --out"), threads_option()],
    )
    parser.add_argument("session", type=Path, metavar="SESSION_DIR", help="a session folder that `run` wrote")
    which = parser.add_mutually_exclusive_group()
    which.add_argument(
        "--predictor", metavar="NAME", help=f"a predictor backend, e.g. geometric or grconvnet (default: {DEFAULT_PREDICTOR})"
    )
    which.add_argument(
        "--model",
        type=_model,
        metavar="DIR|ID",
        help="a LLaVA-family model folder (the rtgrasp predictor), or a shipped model's id, e.g. rt-sim-tiny",
    )
    parser.add_argument("--adapter", type=Path, metavar="DIR", help="a LoRA adapter for --model")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="override a predictor setting, e.g. --set predictor.min_quality=0"
    )
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help=f"where the outputs go (default: {REEVALUATIONS}/<session folder name>/<predictor and model>, in the current folder)",
    )
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run ``reevaluate``."""
    from tqdm import tqdm

    from rtgrasp_robot.config.outputs import check_output_file, check_output_folder
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.evaluation.reevaluate import CSV_FILE, PREDICTIONS_FILE, TABLE_FILE, format_table, reevaluate, write_outputs
    from rtgrasp_robot.predictors.label import folder_label
    from rtgrasp_robot.record.journal import SessionDir

    if args.adapter is not None and args.model is None:
        raise UsageError("--adapter is a LoRA adapter of --model; give --model DIR too")
    if any(not item.startswith("predictor.") for item in args.set):
        raise UsageError(
            "reevaluate --set overrides predictor settings only (predictor.KEY=VALUE); the session's workcell is as it recorded"
        )
    session = SessionDir.open(args.session)
    config = predictor_workcell(session, args)
    label = predictor_label(config.predictor, args.set)
    out = args.out or Path(REEVALUATIONS) / session.path.resolve().name / folder_label(label)
    check_output_folder(out, force=None)
    if out.is_dir():
        for name in (CSV_FILE, TABLE_FILE, PREDICTIONS_FILE):
            check_output_file(out / name, force=args.force)
    predictor = build_predictor(session, config)
    bar = tqdm(unit="trial", desc="reevaluating", disable=not sys.stderr.isatty())
    result = reevaluate(session, predictor, label, on_trial=lambda _trial: bar.update(1))
    bar.close()
    print(format_table(result))
    written = write_outputs(result, out)
    print(f"\nwrote {', '.join(p.name for p in written)} to {out}")
    return 0


def _model(text: str) -> Path:
    """``--model``: a folder, or a shipped model's id (an unknown one is refused as the option's error)."""
    from rtgrasp_robot.config.shipped_models import resolve_model
    from rtgrasp_robot.errors import UsageError

    try:
        return resolve_model(text)
    except UsageError as error:
        raise argparse.ArgumentTypeError(str(error).removeprefix(f"--model {text}: ")) from None


def predictor_label(predictor: Any, assignments: list[str]) -> str:
    """What the outputs call the predictor: its backend and model (``rtgrasp rt-sim-tiny``, the
    default model included), then every other ``--set`` as ``KEY=VALUE``."""
    from rtgrasp_robot.predictors.label import method_label

    named = ("predictor.model=", "predictor.adapter=")
    return " ".join([method_label(predictor), *(a.removeprefix("predictor.") for a in assignments if not a.startswith(named))])


def predictor_workcell(session: SessionDir, args: argparse.Namespace) -> WorkcellConfig:
    """The session's recorded workcell with the command line's predictor and ``--set`` overrides.

    Raises:
        ConfigError: The predictor or a setting is unknown.
    """
    from rtgrasp_robot.workcell.schema import apply_override, load_workcell, select_backend

    raw = copy.deepcopy(session.meta["workcell"])
    select_backend(raw, "predictor", args.predictor or ("rtgrasp" if args.model else DEFAULT_PREDICTOR))
    flags = [f"predictor.{k}={Path(v).resolve()}" for k, v in (("model", args.model), ("adapter", args.adapter)) if v]
    for assignment in flags + args.set:
        apply_override(raw, assignment)
    return load_workcell(raw, f"{session.path}/session.json with the command line's predictor")


def build_predictor(session: SessionDir, config: WorkcellConfig) -> GraspPredictor:
    """The workcell's predictor, with the camera pose the session's trials logged (not the
    calibration file's, which may have changed or stayed behind).

    Raises:
        ConfigError: A backend refuses its settings, or the trials logged different poses.
    """
    import numpy as np

    from rtgrasp_robot.evaluation.reevaluate import logged_camera
    from rtgrasp_robot.geometry.calibration_file import Calibration
    from rtgrasp_robot.robot.model import load_robot
    from rtgrasp_robot.workcell.build_context import build_context

    base_T_camera, crop, path = logged_camera(session)
    # predictors read only the camera pose from the calibration; the crop's own intrinsics come with each crop
    calibration = Calibration("logged", np.asarray(base_T_camera), crop.intrinsics, (0.0,) * 5, path)
    try:
        return config.predictor.make(build_context(config, calibration, load_robot(config.robot.model)))
    except ValueError as error:  # a backend refusing this combination of settings
        from rtgrasp_robot.errors import UsageError

        raise UsageError(str(error)) from None
