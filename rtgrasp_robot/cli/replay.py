"""``rtgrasp-robot replay FILE.rrd [--summary]``: look at a trial's log."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from rtgrasp_robot.errors import RtGraspError, TrialLogError
from rtgrasp_robot.record.reader import summarize_isolated


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``replay`` verb."""
    parser = verbs.add_parser("replay", help="open a trial's .rrd log in the Rerun viewer, or summarise it")
    parser.add_argument("file", type=Path, metavar="FILE.rrd", help="a trial log written by 'run'")
    parser.add_argument("--summary", action="store_true", help="print the trial's object, pose, text and outcome instead of opening the viewer")
    parser.add_argument("--json", action="store_true", help="with --summary: print JSON")
    parser.add_argument("--bind", default="127.0.0.1", metavar="ADDRESS", help="where the viewer's server listens (default: 127.0.0.1, this machine only)")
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
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise UsageError(f"there is no display for the Rerun viewer; print the trial instead: rtgrasp-robot replay {args.file} --summary")
    viewer = shutil.which("rerun") or shutil.which("rerun", path=str(Path(sys.executable).parent))
    command = [viewer] if viewer else [sys.executable, "-m", "rerun"]
    try:
        return subprocess.call(command + ["--bind", args.bind, str(args.file)])
    except OSError as err:
        raise RtGraspError(f"could not start the Rerun viewer ({err}); try --summary on a machine without a display") from None
