"""What the report's pictures cost: ``report`` with ``--out`` (the figure in three formats, Table II
and a contact sheet per session) against ``report`` without it (the text only), on the same sessions.

Runs one session of ``rtgrasp-robot run --objects household.yaml --world kinematic --limit N
--yes`` (the built-in simulated workcell, mock driver), then alternates the two reports in this
process and prints each one's median wall time.

    .venv/bin/python benchmarks/report_pictures.py [--limit 20] [--repeats 3]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import tempfile
import time
from pathlib import Path

from rtgrasp_robot.cli.main import main as cli
from rtgrasp_robot.config.builtin import HOUSEHOLD_OBJECTS, builtin_file


def quiet(args: list[str]) -> float:
    """Run one command with its output swallowed; returns its wall time [s]."""
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = cli(args)
    if code != 0:
        raise SystemExit(f"{' '.join(args[:2])} exited with {code}")
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        logs = Path(tmp) / "logs"
        quiet(
            [
                "run",
                "--objects",
                str(builtin_file(HOUSEHOLD_OBJECTS)),
                "--world",
                "kinematic",
                "--limit",
                str(args.limit),
                "--yes",
                "--out",
                str(logs),
            ]
        )
        (session,) = [p for p in logs.iterdir() if p.is_dir()]
        text_s, pictures_s = [], []
        for k in range(args.repeats):
            text_s.append(quiet(["report", str(session)]))
            pictures_s.append(quiet(["report", str(session), "--out", str(Path(tmp) / f"report-{k}")]))
        sheet = next((Path(tmp) / "report-0").glob("contact_sheet_*.png"))
        print(f"{args.limit} trials, {args.repeats} repeats each (medians):")
        print(f"  report (text only)           {statistics.median(text_s):6.2f} s")
        print(
            f"  report --out (with pictures) {statistics.median(pictures_s):6.2f} s"
            f"  (+{(statistics.median(pictures_s) - statistics.median(text_s)) / args.limit:.2f} s a trial)"
        )
        print(f"  contact sheet: {sheet.stat().st_size / 1024:.0f} kB")


if __name__ == "__main__":
    main()
