"""``run_session``: the domain function behind ``rtgrasp-robot run``, called without a command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rtgrasp_robot.errors import SessionError, UsageError
from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.trials.session import NewSession, ResumedSession, SessionEnd, run_session

KINEMATIC = {"driver": {"world": {"type": "kinematic"}}, "predictor": {"type": "geometric"}}


def _yes(trials):
    return Operator(assume_yes=True, say=lambda text: None)


def _records(session: Path) -> list[dict]:
    return [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]


def test_a_new_session_runs_its_plan_and_says_how_it_ended(tmp_path: Path, screwdriver_objects: Path) -> None:
    said: list[str] = []
    result = run_session(NewSession(screwdriver_objects, KINEMATIC, logs_dir=tmp_path, limit=2), _yes, say=said.append)
    assert result.end is SessionEnd.DONE
    assert (result.planned, result.remaining, result.object_trials) == (2, 0, 5)
    assert [r["trial"] for r in _records(result.path)] == ["screwdriver-1", "screwdriver-2"]
    assert "screwdriver" in result.summary and (result.path / "summary.txt").read_text().strip() == result.summary.strip()
    assert result.chart == result.path / "summary.png" and result.chart.is_file()
    assert any("running 2" in line for line in said)


def test_a_resume_extends_the_plan_and_runs_only_the_new_trials(tmp_path: Path, screwdriver_objects: Path) -> None:
    first = run_session(NewSession(screwdriver_objects, KINEMATIC, logs_dir=tmp_path, limit=1), _yes, say=lambda text: None)
    again = run_session(ResumedSession(first.path, limit=3), _yes, say=lambda text: None)
    assert again.path == first.path and again.end is SessionEnd.DONE
    assert (again.planned, again.remaining) == (3, 0)
    assert [r["trial"] for r in _records(first.path)] == ["screwdriver-1", "screwdriver-2", "screwdriver-3"]
    with pytest.raises(SessionError, match="nothing to resume"):
        run_session(ResumedSession(first.path), _yes, say=lambda text: None)


def test_a_real_robot_with_nobody_to_answer_is_refused_before_anything_is_built(
    tmp_path: Path, screwdriver_objects: Path, monkeypatch
) -> None:
    from rtgrasp_robot.workcell import build

    def build_workcell(*args, **kwargs):
        raise AssertionError("the workcell was built before the operator was checked")

    monkeypatch.setattr(build, "build_workcell", build_workcell)
    monkeypatch.setattr("sys.stdin.isatty", lambda: False)
    nobody = lambda trials: Operator(assume_yes=False)  # noqa: E731 - a one-line operator factory
    with pytest.raises(UsageError, match="needs an operator at a terminal"):
        run_session(NewSession(screwdriver_objects, {"driver": {"type": "bridge"}}, logs_dir=tmp_path / "logs"), nobody)
    assert not (tmp_path / "logs").exists()


def test_the_operator_is_made_from_every_trial_of_the_object_file(tmp_path: Path, screwdriver_objects: Path) -> None:
    seen: list[list[str]] = []

    def operator_for(trials):
        seen.append([t.trial_id for t in trials])
        return _yes(trials)

    run_session(NewSession(screwdriver_objects, KINEMATIC, logs_dir=tmp_path, limit=1), operator_for, say=lambda text: None)
    assert seen == [[f"screwdriver-{k}" for k in range(1, 6)]]


def test_a_simulated_trial_records_the_parts_held_and_hardware_like_worlds_leave_them_out(tmp_path: Path, household_doc: dict) -> None:
    from rtgrasp_robot.record.reader import read_trial_log
    from tests.conftest import write_objects

    block = write_objects(tmp_path / "block.yaml", household_doc, ["toy_block"])
    result = run_session(
        NewSession(block, {"predictor": {"type": "geometric"}}, logs_dir=tmp_path / "mujoco", limit=1), _yes, say=lambda text: None
    )
    (record,) = _records(result.path)
    assert (record["status"], record["held_parts"]) == ("success", ["body"]), record
    assert "target_part" not in record
    assert record["hand"]["max_width_m"] <= 0.0805 and 0.0 <= record["hand"]["max_sink_m"] <= 0.002
    summary = read_trial_log(result.path / record["rrd"]).summary()
    assert summary["held_parts"] == ["body"] and summary["target_part"] is None
    mug = write_objects(tmp_path / "mug.yaml", household_doc, ["red_mug"])
    kinematic = run_session(NewSession(mug, KINEMATIC, logs_dir=tmp_path / "kinematic", limit=1), _yes, say=lambda text: None)
    (record,) = _records(kinematic.path)
    assert "held_parts" not in record and record["target_part"] == "handle"
    assert read_trial_log(kinematic.path / record["rrd"]).summary()["held_parts"] is None
