"""Where a physics-world session's time went: its stages, the rest, and the simulator's pace.

    python benchmarks/physics_time.py SESSION [SESSION ...] [--markdown]

For each session folder (``run --world physics`` wrote it) it prints the trials and lifts, the
wall time from the session's creation to its last journaled trial, and per trial the mean time of
each stage the journal records (``durations_s``: ``home`` readies the arm, ``execute`` runs the
plan on the simulated robot, and so on). ``unstaged`` is the rest of a trial's share of the wall
time: placing the object and letting it settle, the start of the simulator and the bridge, and
the journal. ``lift execute`` is the median ``execute`` of the lifted trials: the motions, the
grasp, the hold and the release. ``simulated s per s`` is the pace the simulator reported in
``simulator.log`` when it stopped (sessions from before the pacer have none).
"""

from __future__ import annotations

import argparse
import re
import statistics
import sys
from datetime import datetime
from pathlib import Path

from rtgrasp_robot.record.journal import SessionDir

STAGES = ("home", "capture", "predict", "deproject", "plan", "execute", "recover", "log")
"""The stages a trial's ``durations_s`` may hold, in the order a trial runs them."""
PACE = re.compile(r"([0-9.]+) simulated s per s \(asked ([0-9.]+)\), (\d+) stalls")


def _instant(iso: str) -> datetime:
    return datetime.fromisoformat(iso)


def session_times(path: Path) -> dict[str, object]:
    """One session's figures, by column name (see the module's docstring)."""
    session = SessionDir.open(path)
    records = list(session.journal.read().finished().values())
    if not records:
        raise SystemExit(f"{path}: no finished trial in its journal")
    created = _instant(session.meta["created"])
    last = max(_instant(r.finished_at) for r in records if r.finished_at is not None)
    wall_s = (last - created).total_seconds()
    per_trial = {stage: sum(r.durations_s.get(stage, 0.0) for r in records) / len(records) for stage in STAGES}
    lifted = [r for r in records if r.succeeded]
    pace = PACE.search((path / "simulator.log").read_text(errors="replace")) if (path / "simulator.log").exists() else None
    return {
        "session": path.name,
        "trials": len(records),
        "lifted": len(lifted),
        "wall_s": wall_s,
        "per_trial_s": wall_s / len(records),
        **{f"{stage}_s": per_trial[stage] for stage in STAGES},
        "unstaged_s": wall_s / len(records) - sum(per_trial.values()),
        "lift_execute_s": statistics.median(r.durations_s.get("execute", 0.0) for r in lifted) if lifted else float("nan"),
        "pace": "–" if pace is None else f"{float(pace.group(1)):.3f} (asked {float(pace.group(2)):g}, {pace.group(3)} stalls)",
    }


def _cell(value: object) -> str:
    return f"{value:.3f}" if isinstance(value, float) else str(value)


def table(rows: list[dict[str, object]], markdown: bool) -> str:
    """The sessions as columns, one figure a row."""
    names = [name for name in rows[0] if name != "session"]
    head = ["figure", *(str(row["session"]) for row in rows)]
    body = [[name, *(_cell(row[name]) for row in rows)] for name in names]
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "| --- |" + " ---: |" * len(rows)]
        return "\n".join(lines + ["| " + " | ".join(line) + " |" for line in body])
    widths = [max(len(line[i]) for line in [head, *body]) for i in range(len(head))]
    return "\n".join("  ".join(cell.ljust(width) for cell, width in zip(line, widths, strict=True)) for line in [head, *body])


def main(argv: list[str] | None = None) -> int:
    """Print the table for the sessions on the command line."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sessions", nargs="+", type=Path, help="session folders of physics-world runs")
    parser.add_argument("--markdown", action="store_true", help="a Markdown table")
    args = parser.parse_args(argv)
    for path in args.sessions:
        if not (path / "session.json").is_file():
            parser.exit(2, f"{path} is not a session folder (no session.json); pass the folder `run` printed\n")
    print(table([session_times(path) for path in args.sessions], args.markdown))
    return 0


if __name__ == "__main__":
    sys.exit(main())
