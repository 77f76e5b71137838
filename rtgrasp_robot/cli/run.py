"""``rtgrasp-robot run``: a grasping session, every object in every placement."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from rtgrasp_robot.errors import SessionError


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``run`` verb."""
    parser = verbs.add_parser(
        "run",
        help="run a grasping session: every object of the object file in each of its placements",
        description="Run a grasping session. Without --config it runs the built-in simulated workcell "
        "(MuJoCo world, sim camera, mock driver, geometric predictor), which needs no hardware.",
    )
    parser.add_argument("--objects", type=Path, metavar="FILE", help="object file, e.g. household.yaml (required unless --resume)")
    parser.add_argument("--config", type=Path, metavar="FILE", help="workcell YAML (default: the built-in simulated workcell)")
    parser.add_argument("--driver", metavar="NAME", help="driver backend (overrides driver.type)")
    parser.add_argument("--bridge", metavar="ENDPOINT", help="drive the arm through the franka bridge at ENDPOINT, e.g. tcp://10.0.0.2:5555 (implies --driver bridge)")
    parser.add_argument("--bridge-server-key", type=Path, metavar="FILE", help="with --bridge: the bridge's CurveZMQ public key file")
    parser.add_argument("--bridge-client-key", type=Path, metavar="FILE", help="with --bridge: this client's CurveZMQ secret key file")
    parser.add_argument(
        "--world", metavar="NAME",
        help="the simulated world: mujoco or kinematic (the mock driver moves a hand in it), or physics (franky-sim's "
        "FR3 behind the real bridge and pylibfranka, started as child processes; implies --driver bridge and robot.model=fr3)",
    )
    parser.add_argument("--camera", metavar="NAME", help="camera backend (overrides camera.type)")
    parser.add_argument("--predictor", metavar="NAME", help="predictor backend (overrides predictor.type)")
    parser.add_argument("--model", metavar="DIR", help="model folder for the rtgrasp predictor (implies --predictor rtgrasp)")
    parser.add_argument("--adapter", metavar="DIR", help="with --predictor rtgrasp: a LoRA adapter folder (sets predictor.adapter)")
    parser.add_argument("--model-server", metavar="URL", help="an OpenAI-compatible server running RT-Grasp (implies --predictor rtgrasp-server)")
    parser.add_argument("--model-name", metavar="NAME", help="with --model-server: the served model's name")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override one workcell value, e.g. --set motion.speed_scale=0.3 (repeatable)")
    parser.add_argument(
        "--instruction-source", choices=("task", "object"), metavar="SOURCE",
        help="task (default): each trial's instruction is a training phrasing drawn for it, as in the paper's test; "
        "object: the object's instruction hint from the object file",
    )
    parser.add_argument("--limit", type=int, metavar="N", help="stop after N trials")
    parser.add_argument("--logs", type=Path, default=Path("logs"), metavar="DIR", help="where session folders go (default: logs)")
    parser.add_argument("--resume", type=Path, metavar="DIR", help="continue the session in DIR after its last finished trial")
    parser.add_argument("--yes", action="store_true", help="answer operator prompts with yes (unattended runs)")
    parser.add_argument(
        "--interactive", action="store_true",
        help="show each prediction (text, and the grasp in the live Rerun viewer) to accept, refine in words, or skip",
    )
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run the ``run`` verb."""
    from tqdm import tqdm

    from rtgrasp_robot.cli.main import EXIT_FAILURE, EXIT_INTERRUPTED, UsageError
    from rtgrasp_robot.config.objects import load_objects
    from rtgrasp_robot.config.workcell import build_raw, load_workcell
    from rtgrasp_robot.trials import outcome as O
    from rtgrasp_robot.trials.context import InstructionSource
    from rtgrasp_robot.trials.journal import SessionDir
    from rtgrasp_robot.trials.loop import TrialRunner, all_trials, build_workcell, go_home
    from rtgrasp_robot.trials.operator import Operator
    from rtgrasp_robot.trials.plot import plot_success
    from rtgrasp_robot.trials.summary import format_summary

    if args.limit is not None and args.limit < 1:
        raise UsageError(f"--limit must be at least 1, got {args.limit}")
    session: SessionDir | None = None
    if args.resume is not None:
        overriding = [f for f in ("config", "driver", "world", "bridge", "camera", "predictor", "model", "adapter", "model_server", "model_name",
                                  "instruction_source") if getattr(args, f)] + (["set"] if args.set else [])
        if overriding:
            raise UsageError(
                f"--resume continues a session with the workcell it recorded; drop --{', --'.join(o.replace('_', '-') for o in overriding)}"
            )
        session = SessionDir.open(args.resume)
        raw = session.meta["workcell"]
        # sessions recorded before the source was a choice gave the predictor the objects' hints
        instruction_source = InstructionSource(session.meta.get("instruction_source", InstructionSource.OBJECT.value))
        source = f"{session.path}/session.json"
        objects_path = Path(session.meta["objects_path"])
        objects = load_objects(args.objects or objects_path)
        if objects.sha256 != session.meta["objects_sha256"]:
            raise SessionError(
                f"{objects.path} has changed since the session started; resume with the same object file"
            )
    else:
        if args.objects is None:
            raise UsageError("run needs --objects FILE (e.g. --objects household.yaml), or --resume DIR")
        objects = load_objects(args.objects)
        if (args.model or args.adapter) and args.model_server:
            raise UsageError("choose a local model (--model) or a model server (--model-server), not both")
        implied = "rtgrasp" if args.model or args.adapter else "rtgrasp-server" if args.model_server or args.model_name else None
        predictor_name = args.predictor or implied
        if args.bridge and args.driver not in (None, "bridge"):
            raise UsageError(f"--bridge drives the arm with the bridge driver; drop --driver {args.driver}")
        if (args.bridge_server_key or args.bridge_client_key) and not args.bridge:
            raise UsageError("--bridge-server-key and --bridge-client-key go with --bridge ENDPOINT")
        if (args.bridge_server_key is None) != (args.bridge_client_key is None):
            raise UsageError("CurveZMQ needs both --bridge-server-key and --bridge-client-key")
        world_flags, world_driver = _world_flags(args)
        backends = {"driver": args.driver or world_driver or ("bridge" if args.bridge else None), "camera": args.camera, "predictor": predictor_name}
        model_flags = [f"predictor.{name}={Path(value).resolve()}" for name, value in (("model", args.model), ("adapter", args.adapter)) if value]
        model_flags += [f"predictor.{name}={value}" for name, value in (("url", args.model_server), ("model_name", args.model_name)) if value]
        if args.bridge:
            model_flags.append(f"driver.endpoint={args.bridge}")
            if args.bridge_server_key:
                model_flags.append(f"driver.server_public_key={args.bridge_server_key.resolve()}")
                model_flags.append(f"driver.client_secret_key={args.bridge_client_key.resolve()}")
        raw = build_raw(args.config, world_flags + model_flags + args.set, backends)
        source = str(args.config) if args.config else "<built-in workcell>"
        instruction_source = InstructionSource(args.instruction_source or InstructionSource.TASK.value)
    config = load_workcell(raw, source)
    try:
        cell = build_workcell(config, source, objects.objects)
    except ValueError as error:  # a backend refusing this combination of settings
        raise UsageError(str(error)) from None
    operator = Operator(assume_yes=args.yes)
    if not cell.driver.simulated and not args.yes and not sys.stdin.isatty():
        raise UsageError("this driver moves a real robot and needs an operator at a terminal; pass --yes for an unattended run")
    if args.interactive and not args.yes and not sys.stdin.isatty():
        raise UsageError("--interactive needs an operator at a terminal")

    if session is None:
        session = SessionDir.create(
            args.logs,
            objects.path.stem,
            {
                "objects_path": str(objects.path.resolve()),
                "objects_sha256": objects.sha256,
                "workcell": raw | {"base_dir": config.base_dir},
                "workcell_source": source,
                "predictor": config.predictor.type,
                "driver": config.driver.type,
                "camera": config.camera.type,
                "instruction_source": instruction_source.value,
            },
        )
    if cell.world is not None:
        cell.world.log_dir = session.path
    journal = session.journal
    journal.repair()
    trials = all_trials(objects, instruction_source)
    done = journal.finished()
    pending = [t for t in trials if t.trial_id not in done]
    if args.limit is not None:
        pending = pending[: args.limit]
    method = cell.predictor.name
    print(
        f"session {session.path}  ({len(done)}/{len(trials)} trials done; running {len(pending)}; "
        f"driver {config.driver.type}, camera {config.camera.type}, predictor {method})",
        file=sys.stderr,
    )

    live_url = live_viewer_url() if args.interactive else None
    runner = TrialRunner(cell, session, operator, interactive=args.interactive, live_url=live_url)
    interrupted = False
    lost = None
    with cell.world or contextlib.nullcontext(), cell.camera, cell.driver:
        if not cell.driver.simulated and pending and not operator.confirm("The robot will move. Is the workspace clear?"):
            print("stopped before moving the robot", file=sys.stderr)
            return 1
        if pending:
            cell.driver.gripper_move(cell.driver.max_width_m)
            go_home(cell)
        bar = tqdm(total=len(trials), initial=len(done), unit="trial", desc="trials", file=sys.stderr, dynamic_ncols=True)
        try:
            for trial in pending:
                bar.set_postfix_str(trial.trial_id)
                outcome = runner.run(trial)
                mark = "ok " if outcome.status == O.SUCCESS else "-- "
                bar.write(f"{mark}{trial.trial_id:<24} {outcome.status:<8} {outcome.reason}: {outcome.detail}", file=sys.stderr)
                bar.update(1)
                if outcome.reason in (O.CONNECTION_LOST, O.NOT_HOME):
                    lost = outcome.detail
                    break
        except KeyboardInterrupt:
            interrupted = True
        finally:
            bar.close()

    records = journal.records()
    summary = format_summary(method, records, [o.name for o in objects.objects], placements=5)
    (session.path / "summary.txt").write_text(summary + "\n", encoding="utf-8")
    chart = plot_success(method, records, [o.name for o in objects.objects], session.path / "summary.png")
    print()
    print(summary)
    print(f"\nlogs: {session.path}  (chart: {chart.name})")
    if interrupted:
        print(
            f"\nInterrupted: the robot was stopped and the trial in progress recorded as aborted.\n"
            f"Resume with: rtgrasp-robot run --resume {session.path}",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    if lost is not None:
        print(
            f"\nThe session stopped: {lost}.\n"
            f"The trial in progress is recorded as aborted. Check the robot and the bridge, then resume with: "
            f"rtgrasp-robot run --resume {session.path}",
            file=sys.stderr,
        )
        return EXIT_FAILURE
    remaining = len(trials) - len(journal.finished())
    if remaining:
        print(f"{remaining} trials remain; continue with: rtgrasp-robot run --resume {session.path}", file=sys.stderr)
    return 0


def _world_flags(args: argparse.Namespace) -> tuple[list[str], str | None]:
    """``--world``'s overrides and the driver it implies.

    Raises:
        UsageError: An unknown world, or one that contradicts ``--driver`` or ``--bridge``.
    """
    from rtgrasp_robot.cli.main import UsageError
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
    except Exception as err:  # the viewer is a convenience; the session goes on without it
        print(f"could not start the Rerun viewer ({err}); predictions are shown as text", file=sys.stderr)
        return None
    return f"rerun+http://127.0.0.1:{VIEWER_PORT}/proxy"
