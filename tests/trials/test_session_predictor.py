"""A session runs one predictor from start to end: it records the predictor's whole section, so a
resume runs the same one whatever the built-in default has become since."""

from __future__ import annotations

import json
from pathlib import Path

from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.trials.session import NewSession, ResumedSession, run_session

GEOMETRIC = {"driver": {"world": {"type": "kinematic"}}, "predictor": {"type": "geometric", "clearance_m": 0.005}}
GEOMETRIC_REASONING = "The object's top surface is"


def _yes(trials):
    return Operator(assume_yes=True, say=lambda text: None)


def _answers(session: Path) -> list[str]:
    return [json.loads(line)["prediction"]["text"] for line in (session / "journal.jsonl").read_text().splitlines()]


def test_a_session_records_its_predictors_whole_section(tmp_path: Path, screwdriver_objects: Path) -> None:
    first = run_session(NewSession(screwdriver_objects, GEOMETRIC, logs_dir=tmp_path, limit=1), _yes, say=lambda text: None)
    recorded = json.loads((first.path / "session.json").read_text())["workcell"]["predictor"]
    assert recorded["type"] == "geometric" and recorded["clearance_m"] == 0.005
    assert recorded["min_pixels"] == 30, "the defaults of the day are recorded too"


def test_a_session_recorded_before_its_predictor_section_resumes_with_the_predictor_it_names(
    tmp_path: Path, screwdriver_objects: Path
) -> None:
    first = run_session(NewSession(screwdriver_objects, GEOMETRIC, logs_dir=tmp_path, limit=1), _yes, say=lambda text: None)
    meta_path = first.path / "session.json"
    meta = json.loads(meta_path.read_text())
    del meta["workcell"]["predictor"]  # as written before the section was recorded, when geometric was the default
    assert meta["predictor"] == "geometric"
    meta_path.write_text(json.dumps(meta))
    run_session(ResumedSession(first.path, limit=2), _yes, say=lambda text: None)
    assert all(text.startswith(GEOMETRIC_REASONING) for text in _answers(first.path)), "not today's default, the reasoning model"
