"""The session summary table, in the paper's format."""

from __future__ import annotations

from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import TrialRecord
from rtgrasp_robot.reports.summary import format_summary


def test_the_summary_is_in_the_papers_format() -> None:
    records = [
        TrialRecord("mug-1", Status.SUCCESS, Reason.LIFTED),
        TrialRecord("mug-2", Status.FAILURE, Reason.NO_GRASP),
        TrialRecord("mug-3", Status.ABORTED, Reason.INTERRUPTED),
        TrialRecord("mug-3", Status.SUCCESS, Reason.LIFTED),
        TrialRecord("cup-1", Status.FAILURE, Reason.MISSED),
    ]
    text = format_summary("geometric", records, ["mug", "cup", "pen"])
    lines = text.splitlines()
    assert lines[1].split() == ["geometric", "50.00%", "(2/4)"]
    mug = next(line for line in lines if line.startswith("mug"))
    assert mug.endswith("2/3")
    assert not any(line.startswith("pen") for line in lines)
    assert "no_grasp 1" in text and "missed 1" in text
