"""``rtgrasp-robot run``: a grasping session, every object in every placement.

A session is a plan (``session.json``): ``--resume`` runs the plan's unfinished trials, and
``--limit`` on a resume extends the plan. The process that runs a session holds its lock, and
Ctrl-C, SIGTERM and SIGHUP stop it at its next checkpoint (:mod:`rtgrasp_robot.stops`). The handler
checks the options and calls :func:`rtgrasp_robot.trials.session.run_session`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from rtgrasp_robot.cli.numbers import COUNT
from rtgrasp_robot.cli.options import (
    RenamedOption,
    model_options,
    predictor_overrides,
    sim_truth_overrides,
    threads_option,
    workcell_options,
)
from rtgrasp_robot.config.builtin import HOUSEHOLD_OBJECTS

if TYPE_CHECKING:
    from rtgrasp_robot.objects.object_set import TrialSpec
    from rtgrasp_robot.trials.operator import BaseOperator
    from rtgrasp_robot.trials.session import NewSession, ResumedSession, SessionResult

BUILTIN_PREFIX = "builtin:"
"""``--objects builtin:NAME`` names an object file shipped in the package (``rtgrasp_robot/data/``)."""
BUILTIN_OBJECT_FILES = (HOUSEHOLD_OBJECTS,)
"""The object files ``builtin:`` may name."""
HOW_TO_GET_OBJECTS = (
    f"make one here with `rtgrasp-robot init .` (it copies the example {HOUSEHOLD_OBJECTS} and a workcell file), "
    f"or run the built-in example: --objects {BUILTIN_PREFIX}{HOUSEHOLD_OBJECTS}"
)

RECORDED = (
    "config",
    "driver",
    "world",
    "bridge",
    "camera",
    "predictor",
    "model",
    "adapter",
    "model_server",
    "model_name",
    "model_variant",
    "instruction_source",
    "sim_truth",
    "set",
    "attempts",
)
"""The options a resumed session takes from its record instead."""


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``run`` verb."""
    parser = verbs.add_parser(
        "run",
        help="run a grasping session: every object of the object file in each of its placements",
        description="Run a grasping session. Without --config it runs the built-in simulated workcell "
        "(MuJoCo world, sim camera, mock driver, RT-Grasp with the shipped reasoning model), which needs no hardware "
        "and no download; --predictor geometric runs the weight-free baseline.",
        parents=[workcell_options(), model_options(), threads_option()],
    )
    parser.add_argument(
        "--objects",
        type=objects_file,
        metavar="FILE",
        help=f"object file, e.g. household.yaml (required unless --resume); {BUILTIN_PREFIX}{HOUSEHOLD_OBJECTS} is the built-in example",
    )
    parser.add_argument(
        "--bridge",
        metavar="ENDPOINT",
        help="drive the arm through the franka bridge at ENDPOINT, e.g. tcp://10.0.0.2:5555 (implies --driver bridge)",
    )
    parser.add_argument("--bridge-server-key", type=Path, metavar="FILE", help="with --bridge: the bridge's CurveZMQ public key file")
    parser.add_argument("--bridge-client-key", type=Path, metavar="FILE", help="with --bridge: this client's CurveZMQ secret key file")
    parser.add_argument(
        "--world",
        metavar="NAME",
        help="the simulated world: mujoco or kinematic (the mock driver moves a hand in it), or physics (franky-sim's "
        "FR3 behind the real bridge and pylibfranka, started as child processes; implies --driver bridge and robot.model=fr3)",
    )
    parser.add_argument(
        "--instruction-source",
        choices=("task", "object"),
        metavar="SOURCE",
        help="task (default): each trial's instruction is a training phrasing drawn for it, as in the paper's test; "
        "object: the object's instruction hint from the object file",
    )
    parser.add_argument(
        "--attempts",
        type=COUNT,
        metavar="N",
        help="grasps each trial may take (default 1): after a failed grasp the model is told what happened, in the same "
        "conversation, and grasps again; needs a model (--model or --model-server)",
    )
    parser.add_argument(
        "--limit", type=COUNT, metavar="N", help="plan the first N trials of the object file; with --resume, extend the plan to them"
    )
    parser.add_argument(
        "--out",
        "--logs",
        type=Path,
        default=Path("logs"),
        metavar="DIR",
        action=RenamedOption,
        dest="out",
        help="where session folders go (default: logs, in the current folder; --logs is its old name)",
    )
    parser.add_argument("--resume", type=Path, metavar="DIR", help="run the unfinished trials of the plan of the session in DIR")
    parser.add_argument(
        "--interactive",
        action="store_true",
        help="show each prediction (text, and the grasp in the live Rerun viewer) to accept, refine in words, or skip",
    )
    parser.add_argument(
        "--operator-script",
        type=Path,
        metavar="FILE",
        help="answer as the operator from a YAML file: per trial or object the instruction, the refinements and accept/skip, "
        "and every yes/no prompt (reviews each prediction like --interactive, unattended; see trials/operator_script.py)",
    )
    parser.set_defaults(handler=handle, stops_at_checkpoints=True)


def objects_file(text: str) -> Path:
    """``--objects``: an object file that exists, or ``builtin:NAME`` for one shipped in the package.

    Raises:
        argparse.ArgumentTypeError: An unknown built-in name, or a file that does not exist (saying how to get one).
    """
    from rtgrasp_robot.config.builtin import builtin_file

    if text.startswith(BUILTIN_PREFIX):
        wanted = text.removeprefix(BUILTIN_PREFIX)
        name = next((f for f in BUILTIN_OBJECT_FILES if wanted in (f, Path(f).stem)), None)
        if name is None:
            raise argparse.ArgumentTypeError(
                f"no built-in object file {text!r}; the built-in ones are {', '.join(BUILTIN_PREFIX + f for f in BUILTIN_OBJECT_FILES)}"
            )
        return builtin_file(name)
    path = Path(text).expanduser()
    if not path.exists() and not path.is_symlink():
        where = " in the current folder" if not path.is_absolute() and len(path.parts) == 1 else ""
        raise argparse.ArgumentTypeError(f"{text} does not exist{where}; {HOW_TO_GET_OBJECTS}")
    return path


def handle(args: argparse.Namespace) -> int:
    """Check the options, run the session, and report how it ended."""
    from rtgrasp_robot.trials.session import run_session

    request = _request(args)
    operator_for = _operator_factory(args)
    result = run_session(
        request,
        operator_for,
        review=args.interactive or args.operator_script is not None,
        live_viewer=live_viewer_url if args.interactive else None,
    )
    return _report_end(result)


def _request(args: argparse.Namespace) -> NewSession | ResumedSession:
    """The session the options ask for; nothing is read or built yet.

    Raises:
        UsageError: Options that contradict each other, or a resume that would change the recorded workcell.
    """
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.objects.object_set import InstructionSource
    from rtgrasp_robot.trials.session import BUILT_IN_SOURCE, NewSession, ResumedSession

    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit must be at least 1, got {args.limit}")
    if args.attempts is not None and args.attempts < 1:
        raise UsageError(f"--attempts must be at least 1, got {args.attempts}")
    if args.interactive and not args.yes and not sys.stdin.isatty():
        raise UsageError("--interactive needs an operator at a terminal")
    if args.resume is not None:
        overriding = [name for name in RECORDED if getattr(args, name)]
        if overriding:
            raise UsageError(
                f"--resume continues a session with the workcell it recorded; drop --{', --'.join(o.replace('_', '-') for o in overriding)}"
            )
        return ResumedSession(args.resume, args.objects, args.limit)
    if args.objects is None:
        raise UsageError(f"run needs an object file: --objects FILE, or --resume DIR; {HOW_TO_GET_OBJECTS}")
    return NewSession(
        args.objects,
        _fresh_workcell(args),
        str(args.config) if args.config else BUILT_IN_SOURCE,
        InstructionSource(args.instruction_source or InstructionSource.TASK.value),
        args.out,
        args.limit,
        args.attempts or 1,
    )


def _operator_factory(args: argparse.Namespace) -> Callable[[Sequence[TrialSpec]], BaseOperator]:
    """Makes the terminal's operator (``--yes`` answers for it), or the ``--operator-script``'s.

    Raises:
        UsageError: ``--operator-script`` with ``--yes`` or ``--interactive``.
    """
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.trials.operator import Operator
    from rtgrasp_robot.trials.operator_script import ScriptedOperator, load_operator_script

    if args.operator_script is None:
        return lambda trials: Operator(assume_yes=args.yes)
    if args.yes or args.interactive:
        raise UsageError("--operator-script answers every prompt and reviews every prediction; leave out --yes and --interactive")
    return lambda trials: ScriptedOperator(load_operator_script(args.operator_script, trials))


def _report_end(result: SessionResult) -> int:
    """Print the summary and what to do next; the exit code."""
    from rtgrasp_robot.cli.exit_codes import EXIT_FAILURE, EXIT_INTERRUPTED
    from rtgrasp_robot.trials.session import SessionEnd
    from rtgrasp_robot.trials.signals import StopSignal, interrupt_name

    resume = f"rtgrasp-robot run --resume {result.path}"
    if result.end is SessionEnd.INTERRUPTED and not result.summary:  # stopped before the first trial
        interrupt = result.interrupt
        again = f"Resume with: {resume}" if result.path is not None else "Nothing was recorded; start it again with the same command."
        _report(f"Interrupted by {interrupt_name(interrupt)} before the first trial; the robot did not move.\n{again}")
        return interrupt.exit_code if isinstance(interrupt, StopSignal) else EXIT_INTERRUPTED
    if result.end is SessionEnd.DECLINED:
        _report("stopped before moving the robot")
        return EXIT_FAILURE
    _report("", sys.stdout)
    _report(result.summary, sys.stdout)
    _report(f"\nlogs: {result.path}  (chart: {result.chart.name if result.chart else '-'})", sys.stdout)
    if result.end is SessionEnd.INTERRUPTED:
        interrupt = result.interrupt
        _report(
            f"\nInterrupted by {interrupt_name(interrupt)}: the robot was stopped and the trial in progress recorded as aborted.\n"
            f"Resume with: {resume}",
        )
        return interrupt.exit_code if isinstance(interrupt, StopSignal) else EXIT_INTERRUPTED
    if result.end is SessionEnd.LOST:
        _report(
            f"\nThe session stopped: {result.lost_detail}.\n"
            f"The trial in progress is recorded as aborted. Check the robot and the bridge, then resume with: {resume}",
        )
        return EXIT_FAILURE
    if result.remaining:
        _report(f"{result.remaining} planned trials remain; continue with: {resume}")
    elif result.planned < result.object_trials:
        _report(
            f"the plan ({result.planned} of the object file's {result.object_trials} trials) is done; run more with: "
            f"{resume} --limit N (up to {result.object_trials})"
        )
    return 0


def _fresh_workcell(args: argparse.Namespace) -> dict:
    """The raw workcell a new session runs with, from ``--config``, the backend flags and ``--set``.

    Raises:
        UsageError: Flags that contradict each other.
    """
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.workcell.schema import build_raw

    predictor_name, model_flags = predictor_overrides(args)
    if args.bridge and args.driver not in (None, "bridge"):
        raise UsageError(f"--bridge drives the arm with the bridge driver; drop --driver {args.driver}")
    if (args.bridge_server_key or args.bridge_client_key) and not args.bridge:
        raise UsageError("--bridge-server-key and --bridge-client-key go with --bridge ENDPOINT")
    if (args.bridge_server_key is None) != (args.bridge_client_key is None):
        raise UsageError("CurveZMQ needs both --bridge-server-key and --bridge-client-key")
    world_flags, world_driver = _world_flags(args)
    backends = {
        "driver": args.driver or world_driver or ("bridge" if args.bridge else None),
        "camera": args.camera,
        "predictor": predictor_name,
    }
    if args.bridge:
        model_flags.append(f"driver.endpoint={args.bridge}")
        if args.bridge_server_key:
            model_flags.append(f"driver.server_public_key={args.bridge_server_key.resolve()}")
            model_flags.append(f"driver.client_secret_key={args.bridge_client_key.resolve()}")
    return build_raw(args.config, world_flags + model_flags + sim_truth_overrides(args) + args.set, backends)


def _report(text: str, stream: TextIO | None = None) -> None:
    """Print a line of the session's report; a terminal that hung up (SIGHUP) loses it quietly,
    as the files in the session folder hold it."""
    try:
        print(text, file=stream or sys.stderr, flush=True)
    except OSError:
        pass


def _world_flags(args: argparse.Namespace) -> tuple[list[str], str | None]:
    """``--world``'s overrides and the driver it implies.

    Raises:
        UsageError: An unknown world, or one that contradicts ``--driver`` or ``--bridge``.
    """
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.sim import WorldConfig

    if args.world is None:
        return [], None
    if args.world not in WorldConfig.choices():
        raise UsageError(f"--world must be one of {', '.join(WorldConfig.choices())}, got {args.world!r}")
    if args.world == "physics":
        if args.bridge:
            raise UsageError("--world physics starts its own bridge; drop --bridge")
        if args.driver not in (None, "bridge"):
            raise UsageError(f"--world physics is driven through the bridge; drop --driver {args.driver}")
        return ["robot.model=fr3", "driver.world.type=physics"], "bridge"
    if args.bridge or args.driver not in (None, "mock"):
        raise UsageError(f"the {args.world} world is moved by the mock driver; drop --driver/--bridge, or use --world physics")
    return [f"driver.world.type={args.world}"], "mock"


VIEWER_PORT = 9876


def live_viewer_url() -> str | None:
    """Start the Rerun viewer for ``--interactive`` when there is a display; its gRPC URL."""
    import os

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print("no display: predictions are shown as text; open the trial logs later with 'rtgrasp-robot replay'", file=sys.stderr)
        return None
    import rerun as rr

    try:
        rr.spawn(port=VIEWER_PORT, connect=False)
    except Exception as err:  # noqa: BLE001 - the viewer is a convenience; the session goes on without it
        print(f"could not start the Rerun viewer ({err}); predictions are shown as text", file=sys.stderr)
        return None
    return f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"
