"""A trial log's write failures stop the session with the command that resumes it, through typed methods."""

from __future__ import annotations

import inspect

import pytest

from rtgrasp_robot.errors import SessionStorageError
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.trial_log import TrialLog
from rtgrasp_robot.trials.guarded_log import GuardedTrialLog


def _public_methods(cls: type) -> set[str]:
    return {name for name, value in vars(cls).items() if inspect.isfunction(value) and not name.startswith("_")}


def test_every_method_of_the_trial_log_is_guarded_with_its_own_signature() -> None:
    missing = _public_methods(TrialLog) - set(vars(GuardedTrialLog))
    assert not missing, f"TrialLog methods without a guard in GuardedTrialLog: {sorted(missing)}"
    for name in _public_methods(TrialLog):
        guarded = vars(GuardedTrialLog)[name]
        assert guarded.__wrapped__ is vars(TrialLog)[name], name
        assert inspect.signature(guarded) == inspect.signature(vars(TrialLog)[name]), name


def test_a_trial_log_that_cannot_be_created_stops_the_session_with_the_fix(tmp_path) -> None:
    session = SessionDir.create(tmp_path, "guard", {"workcell": {}})
    session.rrd_path("screwdriver-1").mkdir(parents=True)  # a folder where the trial's file belongs
    with pytest.raises(SessionStorageError) as raised:
        GuardedTrialLog.open(session, "screwdriver-1", None)
    assert raised.value.path == session.path
    assert f"rtgrasp-robot run --resume {session.path}" in str(raised.value)


def test_a_write_the_recorder_reports_failing_stops_the_session(tmp_path, monkeypatch) -> None:
    session = SessionDir.create(tmp_path, "guard", {"workcell": {}})
    log = GuardedTrialLog.open(session, "screwdriver-1", None)
    log.phase("started")

    def full_disk(**kwargs: object) -> None:  # how Rerun's writer thread reports a file it cannot write
        raise RuntimeError("No space left on device (os error 28)")

    monkeypatch.setattr(log.log.rec, "flush", full_disk)
    with pytest.raises(SessionStorageError, match="the trial log cannot be written .No space left on device"):
        log.phase("captured")
    monkeypatch.undo()
    log.close()
