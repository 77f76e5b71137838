"""Ctrl-C and SIGTERM always stop ``run``: sent at many points of start-up and model loading, and
in a trial, every run ends with the signal's exit code, an ``aborted`` record for a trial that had
started, and the hint that says how to go on (issue 32)."""

from __future__ import annotations

import os
import signal
import subprocess
import threading
from pathlib import Path

import pytest

from tests.cli.test_run import journal
from tests.conftest import HANG_GUARD_S, REPO, popen_at_a_terminal, python_cli, subprocess_env

TINY_MODEL = REPO / "models" / "rt-sim-tiny"
HANDLERS_SET = "handlers set"
"""The point where the process has taken SIGTERM over (``/proc/PID/status``)."""
IN_MOTION = "trial in motion"
"""A trial's arm motion (run with the geometric predictor, whose screwdriver grasps all move the arm)."""
SIGNALS = [(signal.SIGINT, "Ctrl-C"), (signal.SIGTERM, "SIGTERM")]


class _Run:
    """A ``run`` child whose stderr is gathered as it comes, with events for the markers."""

    def __init__(self, logs: Path, objects: Path, *, model: bool = True) -> None:
        self.logs = logs
        predictor = ["--model", str(TINY_MODEL)] if model else ["--predictor", "geometric"]  # which surely moves the arm
        self.process = popen_at_a_terminal(
            python_cli()
            + [
                "run",
                "--objects",
                str(objects),
                *predictor,
                "--world",
                "kinematic",
                "--limit",
                "2",
                "--out",
                str(logs),
                "--set",
                "driver.time_scale=0.5",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=subprocess_env(),
        )
        self.err = b""
        self.changed = threading.Condition()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while chunk := os.read(self.process.stderr.fileno(), 65536):
            with self.changed:
                self.err += chunk
                self.changed.notify_all()
        with self.changed:
            self.changed.notify_all()

    def wait_for_text(self, marker: str) -> None:
        with self.changed:
            ok = self.changed.wait_for(lambda: marker.encode() in self.err or self.process.poll() is not None, HANG_GUARD_S)
        assert ok and marker.encode() in self.err, f"{marker!r} never came: {self.err[-1500:]!r}"

    def wait_for_handlers(self) -> None:
        bit = 1 << (signal.SIGTERM - 1)
        status = Path(f"/proc/{self.process.pid}/status")
        pause = threading.Event()
        while self.process.poll() is None:
            caught = next(line for line in status.read_text().splitlines() if line.startswith("SigCgt:"))
            if int(caught.split()[1], 16) & bit:
                return
            pause.wait(0.005)  # no event says when a handler is set; the guard below bounds the wait
        pytest.fail("the run ended before it took SIGTERM over")

    def wait_for_motion(self) -> None:
        """Until a trial's log shows ``planned`` and not yet ``executed``; fails if the run ends first."""
        from rtgrasp_robot.errors import TrialLogError
        from rtgrasp_robot.record.reader import read_trial_log

        pause = threading.Event()
        while self.process.poll() is None:
            for rrd in self.logs.glob("*/*.rrd"):
                try:
                    events = read_trial_log(rrd).summary()["events"]
                except TrialLogError:  # created, and nothing flushed yet
                    continue
                if any(e.startswith("planned") for e in events) and not any(e.startswith("executed") for e in events):
                    return
            pause.wait(0.02)  # a log file gives no event; the run ending bounds the wait
        pytest.fail(f"the run ended before a trial moved: {self.err[-1500:]!r}")

    def stop(self, signum: int) -> tuple[int, str]:
        self.process.send_signal(signum)
        self.process.wait(HANG_GUARD_S)
        self._reader.join(HANG_GUARD_S)
        self.process.stdout.close()
        return self.process.returncode, self.err.decode(errors="replace")


def _reach(run: _Run, point: str) -> None:
    run.wait_for_handlers()
    if point == HANDLERS_SET:
        return
    if point.startswith("+"):  # a delay after the handlers were set, where no marker says more
        threading.Event().wait(float(point[1:]))
    elif point == IN_MOTION:
        run.wait_for_motion()
    else:
        run.wait_for_text(point)


def _check_stopped(run: _Run, signum: int, name: str, code: int, err: str) -> None:
    assert code == 128 + signum, err[-2000:]
    assert "Exception ignored" not in err and "Traceback" not in err, err[-2000:]
    assert f"Interrupted by {name}" in err, err[-2000:]
    sessions = [p for p in run.logs.iterdir() if p.is_dir()] if run.logs.is_dir() else []
    assert len(sessions) <= 1
    if not sessions:
        assert "Nothing was recorded; start it again with the same command." in err, err[-2000:]
        return
    session = sessions[0]
    assert f"rtgrasp-robot run --resume {session}" in err, err[-2000:]
    records = journal(session) if (session / "journal.jsonl").exists() else []
    started = sorted(p.stem for p in session.glob("*.rrd"))
    assert sorted(r["trial"] for r in records) == started, "every trial that started has its record"
    unfinished = [r for r in records if r["status"] not in ("success", "failure")]
    assert all(r["status"] == "aborted" and r["reason"] == "interrupted" for r in unfinished), unfinished
    assert len(records) < 2 or not unfinished or records[-1] in unfinished, "the stop ended the session"


POINTS = [HANDLERS_SET, "+0.5", "+1.5", "Loading weights", "session ", IN_MOTION]
SIGINT, SIGTERM = SIGNALS
STOPS = [
    (HANDLERS_SET, *SIGINT),
    (HANDLERS_SET, *SIGTERM),
    ("+0.5", *SIGTERM),
    ("+1.5", *SIGINT),
    ("Loading weights", *SIGINT),
    ("session ", *SIGTERM),
    (IN_MOTION, *SIGTERM),
]
"""Every point once and each signal at the earliest, with the signals taking turns: one handler
takes all of them over at once (:mod:`rtgrasp_robot.stops`), so past that point the signal changes
only its name and exit code. With the two cases below, the model's loading and the first delay
take both; a trial in motion takes Ctrl-C in tests/cli/test_run.py and SIGTERM and SIGHUP in
tests/cli/test_run_sessions.py."""


def test_the_stops_cover_every_point_and_both_signals() -> None:
    assert {point for point, _, _ in STOPS} == set(POINTS)
    assert {(signum, name) for point, signum, name in STOPS if point == HANDLERS_SET} == set(SIGNALS)


@pytest.mark.slow
@pytest.mark.parametrize(("point", "signum", "name"), STOPS, ids=[f"{p.strip()}-{n}" for p, _, n in STOPS])
def test_a_stop_signal_at_any_point_of_start_up_stops_the_run(tmp_path, point, signum, name, screwdriver_objects) -> None:
    run = _Run(tmp_path / "logs", screwdriver_objects, model=point != IN_MOTION)
    _reach(run, point)
    code, err = run.stop(signum)
    _check_stopped(run, signum, name, code, err)
    if point == IN_MOTION:
        assert journal(next((tmp_path / "logs").iterdir()))[-1]["status"] == "aborted"


@pytest.mark.parametrize(("signum", "name", "point"), [(signal.SIGTERM, "SIGTERM", "Loading weights"), (signal.SIGINT, "Ctrl-C", "+0.5")])
def test_a_stop_signal_while_the_model_loads_stops_the_run(tmp_path, signum, name, point, screwdriver_objects) -> None:
    run = _Run(tmp_path / "logs", screwdriver_objects)
    _reach(run, point)
    code, err = run.stop(signum)
    _check_stopped(run, signum, name, code, err)
