"""``run --attempts N``: a failed grasp is told to the model in the same conversation, and every
attempt is journaled and logged; one attempt is today's trial exactly (issue 26)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rtgrasp_robot.answer.feedback import FailureKind, feedback_text
from rtgrasp_robot.llava.tiny import build_tiny_vlm
from rtgrasp_robot.predictors.rtgrasp.conversation import ConversationalPredictor
from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.reader import read_trial_log
from rtgrasp_robot.reports.comparison import compare, format_report, open_sessions
from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.trials.session import NewSession, ResumedSession, SessionEnd, run_session
from tests.conftest import one_line_error, write_objects

ONE_ATTEMPT_KEYS = {
    "trial",
    "object",
    "category",
    "placement",
    "status",
    "reason",
    "detail",
    "gripper_width_m",
    "prediction",
    "grasp_base",
    "durations_s",
    "rrd",
    "finished_at",
    "held_parts",
    "hand",
    "crc32",
}
"""The fields of a finished MuJoCo trial's record, as they were before ``--attempts``."""


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory) -> Path:
    """A randomly initialised tiny LLaVA: its grasps miss, so every trial takes its attempts."""
    return build_tiny_vlm(tmp_path_factory.mktemp("tiny") / "model")


@pytest.fixture
def cup(tmp_path: Path, household_doc: dict) -> Path:
    return write_objects(tmp_path / "cup.yaml", household_doc, ["blue_cup"])


def _workcell(model: Path) -> dict:
    return {"predictor": {"type": "rtgrasp", "model": str(model), "max_reasoning_tokens": 8}}


def _yes(trials):
    return Operator(assume_yes=True, say=lambda text: None)


def _session(objects: Path, model: Path, logs: Path, *, attempts: int, limit: int = 2):
    return run_session(NewSession(objects, _workcell(model), logs_dir=logs, limit=limit, attempts=attempts), _yes, say=lambda text: None)


def _records(session: Path) -> list[dict]:
    return [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]


def _robot_times_ns(log, entity: str) -> list[int]:
    import pyarrow as pa

    return [t for batch in log.batches[entity] for t in batch.column(E.ROBOT_TIME).cast(pa.int64()).to_pylist()]


@pytest.fixture
def prompts(monkeypatch) -> list[str]:
    """Every chat prompt the model was given, in order."""
    seen: list[str] = []
    prompt = RtGraspPredictor.prompt

    def spy(self, conversation):
        seen.append(prompt(self, conversation))
        return seen[-1]

    monkeypatch.setattr(RtGraspPredictor, "prompt", spy)
    return seen


def test_a_failed_grasp_is_told_to_the_model_which_grasps_again_and_every_attempt_is_recorded(
    tmp_path: Path, cup: Path, tiny_model: Path, prompts: list[str]
) -> None:
    result = _session(cup, tiny_model, tmp_path / "logs", attempts=3)
    assert result.end is SessionEnd.DONE
    records = _records(result.path)
    assert [r["trial"] for r in records] == ["blue_cup-1", "blue_cup-2"]
    assert json.loads((result.path / "session.json").read_text())["attempts"] == 3
    assert any(len(r["attempts"]) >= 2 for r in records), "the random model's grasps miss, so some trial takes another attempt"
    asked = iter(prompts)
    for record in records:
        attempts = record["attempts"]
        assert record["attempts_allowed"] == 3 and [a["attempt"] for a in attempts] == list(range(1, len(attempts) + 1))
        last = attempts[-1]
        assert (record["status"], record["reason"], record["prediction"]) == (last["status"], last["reason"], last["prediction"])
        assert last["status"] == "success" or len(attempts) == 3 or last["failure_kind"] is None, (
            "a failed grasp with attempts left is tried again"
        )
        turns = [{"role": "user", "text": record["turns"][0]["text"]}]
        for attempt in attempts:
            assert attempt["plan"]["steps"] > 0 and attempt["grasp_base"] is not None and "hand" in attempt and "held_parts" in attempt
            shift_m = attempt["grasp_base"]["centring_shift_m"]
            assert isinstance(shift_m, float) and abs(shift_m) <= 0.02 + 1e-9, "each grasp records how far it slid to centre"
            prompt = next(asked)
            for turn in turns:
                assert turn["text"] in prompt, "the model sees the whole conversation: the image's instruction, its answers, the feedback"
            turns.append({"role": "assistant", "text": attempt["prediction"]["text"]})
            if attempt is not last:
                assert attempt["status"] == "failure"
                assert attempt["feedback"] == feedback_text(FailureKind(attempt["failure_kind"]), (attempt["held_parts"] or [None])[0])
                turns.append({"role": "user", "text": attempt["feedback"]})
        assert record["turns"] == turns
        log = read_trial_log(result.path / record["rrd"])
        summary = log.summary()
        assert [(a["attempt"], a["status"], a["reason"]) for a in summary["attempts"]] == [
            (a["attempt"], a["status"], a["reason"]) for a in attempts
        ]
        assert [a.get("feedback") for a in summary["attempts"]] == [a.get("feedback") for a in attempts]
        assert summary["status"] == record["status"] and summary["events"].count("captured") == len(attempts)
        assert log.count(E.CROP_GRASP) == len(attempts), "each attempt's grasp is drawn on its crop"
        motion_s = sum(a["plan"]["motion_s"] for a in attempts)
        for entity in (E.EXECUTED_Q, E.PLANNED_Q):
            assert max(_robot_times_ns(log, entity)) / 1e9 >= motion_s, (
                f"a later attempt's {entity} follows the earlier ones' on robot_time"
            )
    assert next(asked, None) is None


def test_one_attempt_is_the_trial_as_before_and_the_same_as_the_first_of_several(tmp_path: Path, cup: Path, tiny_model: Path) -> None:
    single = _session(cup, tiny_model, tmp_path / "one", attempts=1)
    several = _session(cup, tiny_model, tmp_path / "three", attempts=3)
    assert "attempts" not in json.loads((single.path / "session.json").read_text())
    for one, three in zip(_records(single.path), _records(several.path), strict=True):
        assert set(one) == ONE_ATTEMPT_KEYS, "one attempt adds nothing to the journal"
        first = three["attempts"][0]
        assert (one["prediction"], one["grasp_base"]) == (first["prediction"], first["grasp_base"])
        assert (one["status"], one["reason"], one["detail"]) == (first["status"], first["reason"], first["detail"])
        assert E.ATTEMPTS not in read_trial_log(single.path / one["rrd"]).entities
    text = format_report(compare(open_sessions([single.path])))
    assert "Attempts" not in text, "the report of sessions of one attempt is as it was"


def test_a_trial_stopped_in_its_second_attempt_is_journaled_as_aborted_and_runs_again_on_resume(
    tmp_path: Path, cup: Path, tiny_model: Path, monkeypatch
) -> None:
    refine = ConversationalPredictor.refine
    calls: list[str] = []

    def stop_once(self, conversation, text):
        calls.append(text)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return refine(self, conversation, text)

    monkeypatch.setattr(ConversationalPredictor, "refine", stop_once)
    stopped = _session(cup, tiny_model, tmp_path / "logs", attempts=2, limit=1)
    assert stopped.end is SessionEnd.INTERRUPTED
    (aborted,) = _records(stopped.path)
    assert (aborted["status"], aborted["reason"]) == ("aborted", "interrupted") and "brought to rest" in aborted["detail"]
    first, second = aborted["attempts"]
    assert first["status"] == "failure" and first["feedback"] == calls[0]
    assert (second["attempt"], second["status"], second["prediction"]) == (2, "aborted", None)
    assert aborted["turns"][-1] == {"role": "user", "text": calls[0]}, "the feedback was given before the stop"
    again = run_session(ResumedSession(stopped.path), _yes, say=lambda text: None)
    assert again.end is SessionEnd.DONE and again.remaining == 0
    finished = _records(stopped.path)[-1]
    assert finished["trial"] == "blue_cup-1" and finished["status"] == "failure" and len(finished["attempts"]) == 2
    assert finished["attempts"][0]["prediction"] == first["prediction"], "the resumed trial starts again from its first attempt"


@pytest.mark.parametrize("predictor", ["geometric", "grconvnet"])
def test_a_predictor_that_cannot_converse_refuses_attempts_in_one_line(tmp_path: Path, cup: Path, capsys, predictor: str) -> None:
    err = one_line_error(capsys, "run", "--objects", str(cup), "--predictor", predictor, "--attempts", "2", "--out", str(tmp_path / "logs"))
    assert f"the {predictor} predictor cannot take feedback" in err and "--model" in err
    assert not (tmp_path / "logs").exists() or not any((tmp_path / "logs").iterdir()), "nothing was recorded"


def test_attempts_below_one_and_attempts_on_a_resume_are_refused(tmp_path: Path, cup: Path, capsys) -> None:
    assert "--attempts" in one_line_error(capsys, "run", "--objects", str(cup), "--attempts", "0")
    err = one_line_error(capsys, "run", "--resume", str(tmp_path), "--attempts", "3")
    assert "--resume continues a session" in err and "--attempts" in err


def test_the_physics_world_which_judges_one_grasp_per_placement_refuses_attempts(tiny_model: Path) -> None:
    from types import SimpleNamespace

    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.sim.mujoco_world import MujocoWorld
    from rtgrasp_robot.sim.physics.world import PhysicsWorld
    from rtgrasp_robot.trials.loop import check_attempts

    model = RtGraspPredictor(RtGraspPredictorConfig(model=str(tiny_model)), model_dir=tiny_model)
    for world, refused in ((PhysicsWorld, True), (MujocoWorld, False)):
        cell = SimpleNamespace(predictor=model, world=SimpleNamespace(name=world.name, judges_attempts=world.judges_attempts))
        check_attempts(cell, 1)
        if refused:
            with pytest.raises(UsageError, match="judges one grasp per placement"):
                check_attempts(cell, 2)
        else:
            check_attempts(cell, 2)


def test_a_reviewed_session_reviews_each_attempt_in_the_one_conversation(tmp_path: Path, cup: Path, tiny_model: Path) -> None:
    reviews: list[str] = []

    class Reviewer(Operator):
        def review(self, trial, text):
            reviews.append(text)
            return super().review(trial, text)

    result = run_session(
        NewSession(cup, _workcell(tiny_model), logs_dir=tmp_path, limit=1, attempts=2),
        lambda trials: Reviewer(assume_yes=True, say=lambda text: None),
        review=True,
        say=lambda text: None,
    )
    (record,) = _records(result.path)
    first, second = record["attempts"]
    assert [t["text"] for t in record["turns"]] == [
        record["turns"][0]["text"],
        first["prediction"]["text"],
        first["feedback"],
        second["prediction"]["text"],
    ]
    assert [t["role"] for t in record["turns"]] == ["user", "assistant", "user", "assistant"]
    assert len(reviews) == 2 and second["prediction"]["text"] in reviews[1], "the operator reviews the new answer too"
