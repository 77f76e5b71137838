"""What logging the arm costs a trial: the ``log`` stage's time and the ``.rrd`` file's size.

Runs ``rtgrasp-robot run --objects household.yaml --limit N --yes`` (the built-in simulated
workcell, mock driver) in this process, alternately without the arm (its loader patched to find
no meshes) and with it, and compares the per-trial medians from the sessions' journals and files.

    .venv/bin/python benchmarks/arm_logging.py [--limit 3] [--repeats 2]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import tempfile
from pathlib import Path
from unittest import mock

from rtgrasp_robot.cli.main import main as cli
from rtgrasp_robot.config.builtin import HOUSEHOLD_OBJECTS, builtin_file
from rtgrasp_robot.record.journal import SessionDir


def run_session(logs: Path, limit: int, with_arm: bool) -> tuple[list[float], list[int]]:
    """The ``log`` stage's seconds and the ``.rrd`` bytes of each trial of one session."""
    patch = contextlib.nullcontext() if with_arm else mock.patch("rtgrasp_robot.record.trial_log.load_arm", return_value=None)
    with patch, contextlib.redirect_stdout(io.StringIO()):
        code = cli(["run", "--objects", str(builtin_file(HOUSEHOLD_OBJECTS)), "--limit", str(limit), "--yes", "--out", str(logs)])
    if code != 0:
        raise SystemExit(f"run exited with {code}")
    (session,) = [p for p in logs.iterdir() if p.is_dir()]
    records = SessionDir.open(session).journal.records()
    return [r.durations_s["log"] for r in records], [(session / r.rrd_name).stat().st_size for r in records]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    results: dict[bool, tuple[list[float], list[int]]] = {False: ([], []), True: ([], [])}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats):
            for with_arm in (False, True):
                log_s, sizes = run_session(Path(tmp) / f"{i}-{with_arm}", args.limit, with_arm)
                results[with_arm][0].extend(log_s)
                results[with_arm][1].extend(sizes)
    (log0, size0), (log1, size1) = results[False], results[True]
    print(f"{len(log0)} trials each (run --limit {args.limit}, {args.repeats} sessions each, alternating)")
    print(
        f"log stage per trial [ms]:  without arm {1000 * statistics.median(log0):7.1f}   with arm {1000 * statistics.median(log1):7.1f}"
        f"   added {1000 * (statistics.median(log1) - statistics.median(log0)):+7.1f}"
    )
    print(
        f".rrd per trial [kB]:       without arm {statistics.median(size0) / 1000:7.0f}   with arm {statistics.median(size1) / 1000:7.0f}"
        f"   added {(statistics.median(size1) - statistics.median(size0)) / 1000:+7.0f} ({statistics.median(size1) / statistics.median(size0) - 1:+.0%})"
    )


if __name__ == "__main__":
    main()
