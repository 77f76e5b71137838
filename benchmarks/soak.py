"""A soak: physics sessions of a whole object file back to back, watching memory, files and children.

Runs ``rtgrasp-robot run --objects FILE --world physics --yes`` ``--sessions`` times (default 3,
each the 135 trials of household.yaml, about 13 minutes), one after the other, as subprocesses.
Every ``--sample-s`` seconds (default 60) it samples the resident memory and the open file
descriptors of the app and of every child (the simulator, the bridge). It writes every sample to
``samples.csv`` and a summary to ``summary.txt`` in ``--out``, and prints the summary: each
process's peak memory and descriptors per session and their growth from the first session to the
last (the goal: under 5%), children restarted within a session (a PID that changes), the trial
time per session, and every trial whose status is neither success nor failure (from the journals).

    .venv/bin/python benchmarks/soak.py [--sessions 3] [--limit N] [--sample-s 60] [--objects household.yaml]
        [--model DIR | --predictor NAME] [--out DIR [--force]]

``--limit N`` runs the first N trials of the object file per session, for a short soak.
``--model DIR`` (or ``--predictor NAME``) soaks a learned model (or another predictor) instead of
the workcell's default predictor, so the app's memory is watched with the model loaded.
"""

from __future__ import annotations

import argparse
import csv
import re
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

from rtgrasp_robot.record.trial_record import TrialRecord

GROWTH_GOAL = 0.05
"""Largest accepted growth of a process's peak memory or descriptors, first session to last."""
DRIFT_SAMPLES = 4
"""The fewest settled samples of a process in a session that its in-session growth is measured on."""
APP = "app"
ROLES = (("rtgrasp_robot.sim.physics.server", "simulator"), ("franka_bridge", "bridge"))
"""A child's role, by a word of its command line."""
COMMAND_CHARS = 160
SAMPLE_FIELDS = ("session", "t_s", "role", "pid", "rss_bytes", "fds", "command")


@dataclass(frozen=True)
class Sample:
    """One process at one moment.

    Attributes:
        session: 1-based session number.
        t_s: Time since the session's start [s].
        role: ``app``, ``simulator``, ``bridge``, or another child's program name.
        pid: Its process id.
        rss_bytes: Resident memory [bytes].
        fds: Open file descriptors.
        command: Its command line (shortened).
    """

    session: int
    t_s: float
    role: str
    pid: int
    rss_bytes: int
    fds: int
    command: str = ""


@dataclass(frozen=True)
class SessionRun:
    """What one session did.

    Attributes:
        number: 1-based session number.
        folder: Its session folder (``None`` when it made none).
        exit_code: The app's exit code.
        wall_s: From start to exit [s].
        records: Its journal's intact records.
        left_running: Children still running after the app exited, as ``"role (pid)"``.
    """

    number: int
    folder: Path | None
    exit_code: int
    wall_s: float
    records: list[TrialRecord] = field(default_factory=list)
    left_running: list[str] = field(default_factory=list)

    def trial_times_s(self) -> list[float]:
        """Each recorded trial's time, the sum of its stages [s]."""
        return [sum(r.durations_s.values()) for r in self.records]

    def unusual(self) -> list[TrialRecord]:
        """The records whose status is neither success nor failure."""
        return [r for r in self.records if not r.finished]


def role_of(cmdline: Sequence[str], name: str) -> str:
    """The role of a child process, from its command line: ``simulator``, ``bridge``, else the
    module it runs (``python -m MODULE``, or the first one ``python -c CODE`` imports) or its
    program name."""
    joined = " ".join(cmdline)
    known = next((role for word, role in ROLES if word in joined), None)
    if known is not None:
        return known
    if "-m" in cmdline[:-1]:
        return cmdline[cmdline.index("-m") + 1]
    code = cmdline[cmdline.index("-c") + 1] if "-c" in cmdline[:-1] else ""
    imported = re.search(
        r"(?:from|import)\s+([\w.]+)", code
    )  # multiprocessing's helpers: python -c "from multiprocessing.spawn import ..."
    return imported.group(1) if imported else name


def growth(first: float, last: float) -> float:
    """Relative change from ``first`` to ``last`` (0.05 is 5%); 0 when both are 0."""
    if first == 0:
        return 0.0 if last == 0 else float("inf")
    return (last - first) / first


def peaks(samples: Iterable[Sample]) -> dict[str, dict[int, tuple[int, int]]]:
    """Per role, per session: the peak memory [bytes] and the peak descriptors."""
    out: dict[str, dict[int, tuple[int, int]]] = {}
    for s in samples:
        rss, fds = out.setdefault(s.role, {}).get(s.session, (0, 0))
        out[s.role][s.session] = (max(rss, s.rss_bytes), max(fds, s.fds))
    return out


def drift(samples: Iterable[Sample]) -> dict[str, float]:
    """Per role, the largest growth of memory within one session (a leak per trial shows here, as
    every session is a new process): after the first quarter of its samples (start-up), the median
    of the second half of the rest against the median of the first half."""
    series: dict[tuple[str, int], list[Sample]] = {}
    for s in samples:
        series.setdefault((s.role, s.session), []).append(s)
    out: dict[str, float] = {}
    for (role, _), found in series.items():
        rss = [s.rss_bytes for s in sorted(found, key=lambda s: s.t_s)]
        settled = rss[len(rss) // 4 :]
        if len(settled) < DRIFT_SAMPLES:
            continue
        half = len(settled) // 2
        change = growth(statistics.median(settled[:half]), statistics.median(settled[-half:]))
        out[role] = max(out.get(role, change), change)
    return out


def restarts(samples: Iterable[Sample]) -> dict[tuple[int, str], list[int]]:
    """Children started again within a session: (session, role) to its PIDs in order of
    appearance, where a PID appeared after the first sample that saw the role (processes of one
    role that start together, such as helper processes, are not restarts)."""
    pids: dict[tuple[int, str], list[int]] = {}
    first_seen: dict[tuple[int, str], float] = {}
    restarted: set[tuple[int, str]] = set()
    for s in sorted(samples, key=lambda s: (s.session, s.t_s)):
        if s.role == APP:
            continue
        key = (s.session, s.role)
        seen = pids.setdefault(key, [])
        first_seen.setdefault(key, s.t_s)
        if s.pid not in seen:
            seen.append(s.pid)
            if s.t_s > first_seen[key]:
                restarted.add(key)
    return {key: pids[key] for key in sorted(restarted)}


def format_summary(samples: Sequence[Sample], runs: Sequence[SessionRun]) -> str:
    """The soak's report: growth, restarts, trial times and unusual trials."""
    lines = [f"soak: {len(runs)} sessions, {len(samples)} process samples"]
    by_role = peaks(samples)
    numbers = [r.number for r in runs]
    within = drift(samples)
    width = max([10, *map(len, by_role)])
    lines.append(
        f"\n{'process':<{width}} "
        + " ".join(f"{'s' + str(n) + ' MB':>9} {'fds':>4}" for n in numbers)
        + f" {'growth MB':>10} {'fds':>7} {'in-session':>10}"
    )
    for role in sorted(by_role, key=lambda r: (r != APP, r)):
        per = by_role[role]
        cells = " ".join(f"{per[n][0] / 2**20:>9.1f} {per[n][1]:>4d}" if n in per else f"{'-':>9} {'-':>4}" for n in numbers)
        present = [n for n in numbers if n in per]
        rss = fds = 0.0
        if len(present) > 1:
            rss, fds = growth(per[present[0]][0], per[present[-1]][0]), growth(per[present[0]][1], per[present[-1]][1])
        inside = within.get(role, 0.0)
        verdict = "" if max(rss, fds, inside) < GROWTH_GOAL else f"  over the {GROWTH_GOAL:.0%} goal"
        cells += f" {rss:>+10.1%} {fds:>+7.1%} {inside:>+10.1%}{verdict}"
        lines.append(f"{role:<{width}} {cells}")
    lines.append(
        "(peak resident memory and open descriptors per session; growth from the first session to the last; "
        "in-session: the largest growth of memory within a session, after start-up)"
    )
    restarted = restarts(samples)
    lines.append(
        "\nchild restarts: "
        + (
            "none"
            if not restarted
            else "; ".join(f"session {n} {role}: PIDs {', '.join(map(str, found))}" for (n, role), found in sorted(restarted.items()))
        )
    )
    left = [f"session {run.number}: {', '.join(run.left_running)}" for run in runs if run.left_running]
    lines.append("children left running after their session: " + ("; ".join(left) if left else "none"))
    lines.append(f"\n{'session':<8} {'exit':>4} {'trials':>6} {'wall s':>8} {'trial s median':>15} {'p95':>6}  folder")
    for run in runs:
        times = sorted(run.trial_times_s())
        median = f"{statistics.median(times):.2f}" if times else "-"
        p95 = f"{times[min(len(times) - 1, int(0.95 * len(times)))]:.2f}" if times else "-"
        lines.append(
            f"{run.number:<8} {run.exit_code:>4} {len(run.records):>6} {run.wall_s:>8.1f} {median:>15} {p95:>6}  {run.folder or '-'}"
        )
    unusual = [(run.number, r) for run in runs for r in run.unusual()]
    lines.append(f"\ntrials neither success nor failure: {len(unusual) or 'none'}")
    lines += [f"  session {n} {r.trial}: {r.status} ({r.reason}) {r.detail}" for n, r in unusual]
    return "\n".join(lines)


def sample_tree(session: int, t_s: float, pid: int) -> list[Sample]:
    """Samples of process ``pid`` (the app) and of all its children; gone ones are left out."""
    import psutil

    try:
        app = psutil.Process(pid)
        processes = [app, *app.children(recursive=True)]
    except psutil.Error:  # the app exited between the wait and the sample
        return []
    out = []
    for process in processes:
        try:
            with process.oneshot():
                cmdline = process.cmdline()
                role = APP if process.pid == pid else role_of(cmdline, process.name())
                out.append(
                    Sample(
                        session,
                        round(t_s, 2),
                        role,
                        process.pid,
                        process.memory_info().rss,
                        process.num_fds(),
                        " ".join(cmdline)[:COMMAND_CHARS],
                    )
                )
        except psutil.Error:  # ended, or became a zombie, while sampled
            continue
    return out


def _folders(path: Path) -> set[Path]:
    return {p for p in path.iterdir() if p.is_dir()}


def run_session(number: int, command: list[str], logs: Path, sample_s: float, record: Callable[[Sample], None]) -> SessionRun:
    """Run one session to its end, sampling its processes every ``sample_s`` seconds."""
    from rtgrasp_robot.record.journal import SessionDir

    before = _folders(logs)
    children: dict[int, str] = {}
    start = time.monotonic()
    with (logs / f"soak-session-{number}.log").open("w") as log:
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
        while True:
            for s in sample_tree(number, time.monotonic() - start, process.pid):
                record(s)
                if s.role != APP:
                    children[s.pid] = s.role
            try:
                process.wait(timeout=sample_s)
                break
            except subprocess.TimeoutExpired:
                continue
    wall_s = time.monotonic() - start
    made = sorted(_folders(logs) - before)
    folder = made[-1] if made else None
    records = SessionDir.open(folder).journal.read().records if folder else []
    return SessionRun(number, folder, process.returncode, wall_s, records, _still_running(children))


def _still_running(children: dict[int, str]) -> list[str]:
    """``"role (pid)"`` of each child that outlived the app (and is not a reused PID)."""
    import psutil

    left = []
    for pid, role in sorted(children.items()):
        try:
            process = psutil.Process(pid)
            if process.status() != psutil.STATUS_ZOMBIE and role_of(process.cmdline(), process.name()) == role:
                left.append(f"{role} ({pid})")
        except psutil.Error:  # gone, as it should be
            continue
    return left


def session_command(
    objects: Path, logs: Path, *, limit: int | None = None, model: Path | None = None, predictor: str | None = None
) -> list[str]:
    """The command line of one soak session.

    Args:
        objects: The object file.
        logs: The folder the session folders go in.
        limit: Run only the first N trials of the object file.
        model: A model folder to run instead of the workcell's predictor.
        predictor: A predictor, by name, to run instead of the workcell's.

    Returns:
        The argv of ``python -m rtgrasp_robot run`` in the physics world.
    """
    command = [sys.executable, "-m", "rtgrasp_robot", "run", "--objects", str(objects), "--world", "physics", "--yes", "--out", str(logs)]
    command += ["--limit", str(limit)] if limit else []
    command += ["--model", str(model)] if model else []
    command += ["--predictor", predictor] if predictor else []
    return command


def main() -> None:
    from rtgrasp_robot.config.builtin import HOUSEHOLD_OBJECTS, builtin_file
    from rtgrasp_robot.config.outputs import check_output_folder
    from rtgrasp_robot.errors import ConfigError

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=3, help="sessions to run back to back (default 3)")
    parser.add_argument("--limit", type=int, default=None, help="trials per session: the first N of the object file (default: all)")
    parser.add_argument("--sample-s", type=float, default=60.0, help="seconds between samples (default 60)")
    parser.add_argument(
        "--objects", type=Path, default=builtin_file(HOUSEHOLD_OBJECTS), help="object file (default: the built-in household.yaml)"
    )
    chooser = parser.add_mutually_exclusive_group()
    chooser.add_argument("--model", type=Path, default=None, help="a model folder each session runs (default: the workcell's predictor)")
    chooser.add_argument("--predictor", default=None, help="a predictor each session runs, by name (default: the workcell's)")
    parser.add_argument(
        "--out", type=Path, default=None, help="folder for samples.csv, summary.txt and the sessions (default: logs/soak-<time>)"
    )
    parser.add_argument("--force", action="store_true", help="write into an --out that holds files")
    args = parser.parse_args()
    if args.sessions < 1 or (args.limit is not None and args.limit < 1) or args.sample_s <= 0:
        parser.error("--sessions and --limit must be at least 1, and --sample-s positive")
    try:
        import psutil  # noqa: F401
    except ImportError:
        parser.error("the soak samples processes with psutil: pip install -e '.[bench]'")
    out = args.out or Path("logs") / f"soak-{datetime.now():%Y%m%d-%H%M%S}"
    try:
        check_output_folder(out, force=args.force)
    except ConfigError as err:
        parser.error(str(err))
    logs = out / "sessions"
    logs.mkdir(parents=True, exist_ok=True)
    command = session_command(args.objects, logs, limit=args.limit, model=args.model, predictor=args.predictor)

    samples: list[Sample] = []
    runs: list[SessionRun] = []
    with (out / "samples.csv").open("w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(SAMPLE_FIELDS)

        def record(sample: Sample) -> None:
            samples.append(sample)
            writer.writerow([getattr(sample, f) for f in SAMPLE_FIELDS])
            file.flush()

        for number in range(1, args.sessions + 1):
            print(f"session {number}/{args.sessions}: {' '.join(command[2:])}", file=sys.stderr, flush=True)
            runs.append(run_session(number, command, logs, args.sample_s, record))
            print(
                f"session {number}: exit {runs[-1].exit_code}, {len(runs[-1].records)} trials in {runs[-1].wall_s:.0f} s",
                file=sys.stderr,
                flush=True,
            )
    summary = format_summary(samples, runs)
    (out / "summary.txt").write_text(summary + "\n")
    print(summary)
    print(f"\nsamples: {out / 'samples.csv'}  sessions: {logs}")


if __name__ == "__main__":
    main()
