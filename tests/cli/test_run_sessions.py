"""``run``'s sessions: a session is a plan that a resume finishes, owned by one process, whose
journal never hides a record, stopped by SIGTERM and SIGHUP as by Ctrl-C, and not ended by one
trial's backend failure or hidden by a full disk."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.record.journal import Journal, SessionDir
from tests.cli.test_run import journal, only_session
from tests.conftest import HANG_GUARD_S, guard_s, python_cli, run_child, subprocess_env, wait_for_motion, write_objects


def finished(session: Path) -> list[str]:
    return [r["trial"] for r in journal(session) if r["status"] in ("success", "failure")]


@pytest.fixture
def two_objects(tmp_path: Path, household_doc: dict) -> Path:
    return write_objects(tmp_path / "two.yaml", household_doc, ["screwdriver", "toothpaste_box"])


@pytest.mark.slow
def test_a_resume_runs_exactly_the_plans_unfinished_trials_and_limit_extends_the_plan(tmp_path, two_objects, capsys) -> None:
    assert main(["run", "--predictor", "geometric", "--objects", str(two_objects), "--limit", "4", "--out", str(tmp_path / "logs")]) == 0
    session = only_session(tmp_path / "logs")
    assert json.loads((session / "session.json").read_text())["plan"] == {"trials": [f"screwdriver-{k}" for k in range(1, 5)], "limit": 4}
    lines = (session / "journal.jsonl").read_text().splitlines(keepends=True)
    (session / "journal.jsonl").write_text("".join(lines[:1]))  # as if killed after the first trial
    capsys.readouterr()

    assert main(["run", "--resume", str(session)]) == 0
    assert finished(session) == [f"screwdriver-{k}" for k in range(1, 5)], "the 3 unfinished trials of the plan, no more"
    out, err = capsys.readouterr()
    assert "(1/4 planned trials done; running 3" in err
    assert "100.00% (4/4)" in out, "the summary covers the whole plan"

    assert main(["run", "--resume", str(session)]) == 2
    assert "nothing to resume: all 4 planned trials" in capsys.readouterr().err
    assert main(["run", "--resume", str(session), "--limit", "3"]) == 2
    assert "give at least 4" in capsys.readouterr().err

    assert main(["run", "--resume", str(session), "--limit", "6"]) == 0
    assert finished(session) == [f"screwdriver-{k}" for k in range(1, 6)] + ["toothpaste_box-1"]
    assert json.loads((session / "session.json").read_text())["plan"]["limit"] == 6


def test_a_corrupt_journal_line_is_named_and_the_resume_reruns_only_that_trial(tmp_path, two_objects, capsys) -> None:
    assert main(["run", "--predictor", "geometric", "--objects", str(two_objects), "--limit", "3", "--out", str(tmp_path / "logs")]) == 0
    session = only_session(tmp_path / "logs")
    lines = (session / "journal.jsonl").read_bytes().split(b"\n")
    lines[1] = lines[1][:40] + b"\x00garbage" + lines[1][48:]
    (session / "journal.jsonl").write_bytes(b"\n".join(lines))
    capsys.readouterr()

    assert main(["run", "--resume", str(session)]) == 0
    out, err = capsys.readouterr()
    assert "journal.jsonl: line 2: " in err and "skipped, every other record counts" in err
    assert "(2/3 planned trials done; running 1" in err
    assert [r.trial for r in Journal(session / "journal.jsonl").records()] == ["screwdriver-1", "screwdriver-3", "screwdriver-2"]
    assert "100.00% (3/3)" in out


def test_a_second_run_of_a_session_exits_2_naming_the_owner(tmp_path, two_objects, capsys) -> None:
    assert main(["run", "--predictor", "geometric", "--objects", str(two_objects), "--limit", "1", "--out", str(tmp_path / "logs")]) == 0
    session = SessionDir.open(only_session(tmp_path / "logs"))
    capsys.readouterr()
    import os

    with session.lock():
        assert main(["run", "--resume", str(session.path), "--limit", "2"]) == 2
    err = capsys.readouterr().err
    assert f"is in use by process {os.getpid()}" in err and len(err.strip().splitlines()) == 1
    assert finished(session.path) == ["screwdriver-1"], "the refused run ran nothing"


def test_a_trial_whose_backend_raises_fails_with_the_reason_and_the_session_goes_on(tmp_path, two_objects, monkeypatch) -> None:
    from rtgrasp_robot.predictors.geometric.geometric_predictor import GeometricPredictor

    predict = GeometricPredictor.predict
    calls = []

    def crash_once(self, observation):
        calls.append(1)
        if len(calls) == 1:
            raise ValueError("mj_step: simulation is unstable\nsecond line")
        return predict(self, observation)

    monkeypatch.setattr(GeometricPredictor, "predict", crash_once)
    assert main(["run", "--objects", str(two_objects), "--limit", "3", "--predictor", "geometric", "--out", str(tmp_path / "logs")]) == 0
    records = journal(only_session(tmp_path / "logs"))
    assert [(r["status"], r["reason"]) for r in records] == [("failure", "backend_error"), ("success", "lifted"), ("success", "lifted")]
    assert records[0]["detail"].startswith("ValueError at test_run_sessions.py:")
    assert "mj_step: simulation is unstable" in records[0]["detail"] and "second line" not in records[0]["detail"]


def test_a_session_whose_devices_do_not_start_leaves_no_folder(tmp_path, two_objects, monkeypatch) -> None:
    from rtgrasp_robot.cameras.sim.sim_camera import SimCamera
    from rtgrasp_robot.errors import CaptureError

    def unplugged(self) -> None:
        raise CaptureError("the camera is unplugged")

    monkeypatch.setattr(SimCamera, "connect", unplugged)
    rc = main(["run", "--predictor", "geometric", "--objects", str(two_objects), "--out", str(tmp_path / "logs")])
    assert rc != 0
    assert not [p for p in (tmp_path / "logs").iterdir()], "no empty session folder is left behind"


def wait_for_journal(logs: Path, lines: int, timeout_s: float = guard_s(90.0)) -> Path:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for session in logs.glob("*/journal.jsonl"):
            if len(session.read_text().splitlines()) >= lines:
                return session.parent
        time.sleep(0.05)
    raise AssertionError("the run never journaled a trial")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("signum", "code"),
    [
        pytest.param(
            signal.SIGTERM,
            143,
            id="15-143",
            marks=pytest.mark.covered_by(
                "tests/cli/test_run_sessions.py::test_sigterm_and_sighup_stop_the_session_as_ctrl_c_does[1-129]",
                reason="one handler takes every stop signal (rtgrasp_robot/stops.py), so SIGHUP's case is this one with another name "
                "and code; tests/cli/test_stop_signals.py checks SIGTERM's in a trial's motion",
            ),
        ),
        pytest.param(signal.SIGHUP, 129, id="1-129"),
    ],
)
def test_sigterm_and_sighup_stop_the_session_as_ctrl_c_does(tmp_path, two_objects, signum, code) -> None:
    command = python_cli() + ["run", "--predictor", "geometric", "--objects", str(two_objects), "--limit", "3"]
    command += ["--out", str(tmp_path / "logs"), "--set", "driver.time_scale=0.5"]
    # As from a terminal: under nohup the child would inherit an ignored SIGHUP, which `run` keeps
    # ignored (tests/trials/test_signals.py).
    hangup = signal.signal(signal.SIGHUP, signal.SIG_DFL)
    try:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=subprocess_env())
    finally:
        signal.signal(signal.SIGHUP, hangup)
    session = wait_for_journal(tmp_path / "logs", 1)
    wait_for_motion(tmp_path / "logs")  # a trial is under way, not between trials
    process.send_signal(signum)
    _out, err = process.communicate(timeout=HANG_GUARD_S)
    name = signal.Signals(signum).name
    assert process.returncode == code, err[-2000:]
    assert f"Interrupted by {name}" in err and f"rtgrasp-robot run --resume {session}" in err
    records = journal(session)
    assert records[-1]["status"] == "aborted" and records[-1]["reason"] == "interrupted", records[-1]
    assert records[-1]["detail"] == f"stopped by {name}; the robot was brought to rest"
    done = finished(session)
    assert f"({len(done)}/{len(done)})" in (session / "summary.txt").read_text(), "the summary is the journal's"

    assert main(["run", "--resume", str(session)]) == 0
    assert sorted(finished(session)) == [f"screwdriver-{k}" for k in range(1, 4)]


@pytest.mark.slow
def test_a_full_disk_stops_the_session_with_one_line_that_says_how_to_resume(tmp_path, two_objects) -> None:
    # The child limits its own files, a trial log outgrows them, as on a full disk (no preexec_fn,
    # which is unsafe in a parent with threads).
    small_files_cli = (
        "import resource, runpy, signal; signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
        "resource.setrlimit(resource.RLIMIT_FSIZE, (100_000, 100_000)); runpy.run_module('rtgrasp_robot', run_name='__main__')"
    )
    result = run_child(
        [sys.executable, "-c", small_files_cli, "run", "--objects", str(two_objects), "--limit", "2", "--out", str(tmp_path / "logs")],
    )
    assert result.returncode == 2, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    session = only_session(tmp_path / "logs")
    (line,) = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert f"cannot write to the session folder {session}" in line and f"rtgrasp-robot run --resume {session}" in line
    assert main(["run", "--resume", str(session)]) == 0
    assert finished(session) == ["screwdriver-1", "screwdriver-2"]


@pytest.mark.slow
def test_objects_at_the_schemas_limits_run_without_crashing_the_simulator(tmp_path) -> None:
    from rtgrasp_robot.objects import object_set as schema

    edge = schema.MAX_PLACEMENT_XY_M
    placements = [
        {"x": edge * sx, "y": edge * sy, "yaw": yaw}
        for sx, sy, yaw in ((1, 1, 0.0), (-1, 1, 1.0), (1, -1, -1.0), (-1, -1, 2.0), (0, 0, schema.MAX_YAW_RAD))
    ]
    radius = schema.MIN_PART_SIZE_M * 1.02
    side = schema.MAX_FOOTPRINT_M
    doc = {
        "objects": [
            {
                "name": "bead",
                "category": "ball",
                "mass_kg": schema.MIN_MASS_KG,
                "rgba": [1, 0, 0, 1],
                "shape": [{"type": "sphere", "radius": radius, "pos": [0, 0, radius]}],
                "placements": placements,
            },
            {
                "name": "slab",
                "category": "box",
                "mass_kg": schema.MAX_MASS_KG,
                "rgba": [0, 0, 1, 1],
                "shape": [{"type": "box", "size": [side, side, schema.MAX_HEIGHT_M], "pos": [0, 0, schema.MAX_HEIGHT_M / 2]}],
                "placements": placements,
            },
        ]
    }
    objects = tmp_path / "limits.yaml"
    objects.write_text(json.dumps(doc))
    assert main(["run", "--predictor", "geometric", "--objects", str(objects), "--limit", "6", "--out", str(tmp_path / "logs")]) == 0
    records = journal(only_session(tmp_path / "logs"))
    assert len(records) == 6 and all(r["status"] in ("success", "failure") for r in records)
    assert not [r for r in records if r["reason"] == "backend_error"], [r["detail"] for r in records]
