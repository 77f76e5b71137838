"""``rtgrasp-robot replay FILE.rrd [--summary | --png OUT | --web]``: look at a trial's log.

Without a display, ``--summary`` prints the trial, ``--png`` draws its crop with the predicted
grasp (:mod:`rtgrasp_robot.figures.grasp_picture`) and ``--web`` serves Rerun's web viewer on the
file (:mod:`rtgrasp_robot.cli.web_viewer`)."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from rtgrasp_robot.cli.numbers import Whole
from rtgrasp_robot.cli.options import force_option
from rtgrasp_robot.cli.web_viewer import GRPC_PORT, WEB_PORT
from rtgrasp_robot.errors import RtGraspError, TrialLogError
from rtgrasp_robot.record.reader import summarize_isolated

PORT = Whole(ge=1, le=65535)


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``replay`` verb."""
    parser = verbs.add_parser(
        "replay",
        help="open a trial's .rrd log in the Rerun viewer, serve it to a browser, draw it as a PNG, or summarise it",
        parents=[force_option("with --png: overwrite OUT.png")],
    )
    parser.add_argument("file", type=Path, metavar="FILE.rrd", help="a trial log written by 'run'")
    parser.add_argument(
        "--summary", action="store_true", help="print the trial's object, pose, text and outcome instead of opening the viewer"
    )
    parser.add_argument("--json", action="store_true", help="with --summary: print JSON")
    parser.add_argument(
        "--png",
        type=Path,
        metavar="OUT.png",
        help="draw the trial's crop with the predicted grasp rectangle, coloured by outcome, "
        "and the start of the reasoning into OUT.png (no display needed)",
    )
    parser.add_argument(
        "--web", action="store_true", help="serve Rerun's web viewer on the file and print its URL (no display needed; Ctrl-C stops it)"
    )
    parser.add_argument(
        "--web-port", type=PORT, default=WEB_PORT, metavar="PORT", help=f"with --web: the viewer page's HTTP port (default: {WEB_PORT})"
    )
    parser.add_argument(
        "--grpc-port",
        type=PORT,
        default=GRPC_PORT,
        metavar="PORT",
        help=f"with --web: the port the page reads the recording from (default: {GRPC_PORT})",
    )
    parser.add_argument(
        "--bind", default="127.0.0.1", metavar="ADDRESS", help="where the viewer's server listens (default: 127.0.0.1, this machine only)"
    )
    parser.set_defaults(handler=handle)


def format_readout(summary: dict) -> str:
    """The summary of one trial as text."""
    pose = summary["pose"]
    lines = [
        f"trial:       {summary['trial']}",
        f"object:      {summary['object']} ({summary['category']}), placement {summary['placement']}",
    ]
    if pose["x_m"] is not None:
        lines.append(f"pose:        x={pose['x_m']:+.3f} m, y={pose['y_m']:+.3f} m, yaw={pose['yaw_rad']:+.3f} rad (table frame)")
    lines.append(f"instruction: {summary['instruction']}")
    lines.append(f"predictor:   {summary['predictor']}")
    text = summary["text"] or "(none)"
    lines.append("text:        " + text.replace("\n", "\n             "))
    outcome = f"{summary['status']} ({summary['reason']})" if summary["status"] else "(not reached: the log ends before the outcome)"
    lines.append(f"outcome:     {outcome}")
    if summary["detail"]:
        lines.append(f"detail:      {summary['detail']}")
    if summary["gripper_width_m"] is not None:
        lines.append(f"gripper:     {summary['gripper_width_m'] * 1000:.1f} mm after the lift")
    lines.append("events:      " + ", ".join(e for e in summary["events"] if e))
    return "\n".join(lines)


def handle(args: argparse.Namespace) -> int:
    """Run the ``replay`` verb."""
    from rtgrasp_robot.errors import UsageError

    _check_modes(args)
    readout = summarize_isolated(args.file)  # before any viewer starts: a corrupt file is named here
    if not readout.entities:
        raise TrialLogError(
            f"'{args.file}' holds no trial data ({args.file.stat().st_size} bytes): it ends before its first complete write, as when a run stops at a trial's start"
        )
    if readout.summary["trial"] is None:
        raise TrialLogError(
            f"'{args.file}' is a Rerun recording but not a trial log: it has no trial information ('run' writes it first); "
            "open it with the Rerun viewer (rerun FILE) instead"
        )
    if args.summary:
        if args.json:
            print(json.dumps(readout.summary, indent=2))
        else:
            if readout.truncated:
                print("(this log was cut short; showing everything up to its last complete write)")
            print(format_readout(readout.summary))
        return 0
    if args.png is not None:
        return _write_png(args.file, args.png)
    if args.web:
        from rtgrasp_robot.cli.web_viewer import serve

        return serve(args.file, args.bind, args.web_port, args.grpc_port)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise UsageError(
            f"there is no display for the Rerun viewer; serve it to a browser (rtgrasp-robot replay {args.file} --web), "
            f"draw the trial (--png OUT.png) or print it (--summary)"
        )
    viewer = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    command = [viewer] if viewer else [sys.executable, "-m", "rerun"]
    try:
        return subprocess.call(command + ["--bind", args.bind, str(args.file)])
    except OSError as err:
        raise RtGraspError(f"could not start the Rerun viewer ({err}); try --summary on a machine without a display") from None


def _check_modes(args: argparse.Namespace) -> None:
    """Refuse options that do not go together, or an output that exists, before reading the file.

    Raises:
        UsageError: Two modes, or a ``--web`` option without ``--web``.
        ConfigError: ``--png``'s file exists (without ``--force``) or cannot be written.
    """
    from rtgrasp_robot.config.outputs import check_output_file
    from rtgrasp_robot.errors import UsageError

    modes = [name for name, on in (("--summary", args.summary), ("--png", args.png is not None), ("--web", args.web)) if on]
    if len(modes) > 1:
        raise UsageError(f"{' and '.join(modes)} do not go together; pass one of them")
    if not args.web and (args.web_port != WEB_PORT or args.grpc_port != GRPC_PORT):
        raise UsageError("--web-port and --grpc-port are for --web; add --web")
    if args.force and args.png is None:
        raise UsageError("--force is for --png; add --png OUT.png")
    if args.png is not None:
        check_output_file(args.png, option="--png", force=args.force)


def _write_png(rrd: Path, png: Path) -> int:
    """Draw one trial into ``png`` (the file was read once already, in a child: it does not crash the reader)."""
    from rtgrasp_robot.config.outputs import atomic_file
    from rtgrasp_robot.errors import OutputWriteError, UsageError
    from rtgrasp_robot.figures.grasp_picture import write_trial_png
    from rtgrasp_robot.record.grasp_view import grasp_view
    from rtgrasp_robot.record.reader import read_trial_log

    view = grasp_view(read_trial_log(rrd))
    try:
        with atomic_file(png) as partial:
            write_trial_png(view, partial)
    except OutputWriteError as err:
        raise UsageError(f"cannot write {png}: {err.reason}") from None
    print(f"picture: {png}  ({view.trial_id}, {view.status or 'no outcome'}{', no grasp drawn' if view.jaws is None else ''})")
    return 0
