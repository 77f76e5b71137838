import json

import pytest

from rtgrasp_robot.answer.feedback import FailureKind, feedback_text
from rtgrasp_robot.errors import AnswerParseError, ModelServerError, NoGraspError, PredictionError
from rtgrasp_robot.record.outcome import Reason, Status, TrialOutcome, failure_kind, feedback_for, judge_simulated
from rtgrasp_robot.sim.hand_rules import STROKE_M, HandContact, HandRule, broken_rule


def test_statuses_and_reasons_are_written_as_their_values():
    record = {"status": Status.FAILURE, "reason": Reason.NO_DEPTH}
    assert json.dumps(record) == '{"status": "failure", "reason": "no_depth"}'
    assert f"{Status.ABORTED} ({Reason.CONNECTION_LOST})" == "aborted (connection_lost)"
    assert json.loads(json.dumps(record))["reason"] == Reason.NO_DEPTH


@pytest.mark.parametrize(
    ("err", "reason"),
    [
        (PredictionError("none"), Reason.NO_GRASP),
        (NoGraspError("none"), Reason.NO_GRASP),
        (AnswerParseError("p = {", "no pose"), Reason.UNPARSEABLE),
        (ModelServerError("http://localhost:1", "refused"), Reason.SERVER_ERROR),
    ],
)
def test_every_prediction_error_names_a_reason(err, reason):
    assert Reason.of_prediction_error(err) is reason


def test_an_unknown_prediction_error_code_is_refused():
    class OddError(PredictionError):
        code = "odd"

    with pytest.raises(ValueError, match="odd"):
        Reason.of_prediction_error(OddError("?"))


def test_judge_simulated_gives_enums():
    status, reason, _ = judge_simulated(
        lift_at_end_m=0.15, lift_after_hold_m=0.15, width_after_close_m=0.04, collision=None, min_lift_m=0.05, min_width_m=0.003
    )
    assert (status, reason) == (Status.SUCCESS, Reason.LIFTED)
    assert isinstance(status, Status) and isinstance(reason, Reason)


@pytest.mark.parametrize(
    ("reason", "rule", "kind"),
    [
        (Reason.MISSED, None, FailureKind.MISSED),
        (Reason.SLIPPED, None, FailureKind.SLIPPED),
        (Reason.COLLISION, None, FailureKind.HIT_TABLE),
        (Reason.NO_DEPTH, None, FailureKind.OFF_OBJECT),
        (Reason.UNREACHABLE, None, FailureKind.UNREACHABLE),
        (Reason.PLAN_REJECTED, None, FailureKind.UNREACHABLE),
        (Reason.OPERATOR_REJECTED, None, FailureKind.REJECTED),
        (Reason.IMPOSSIBLE_GRASP, HandRule.STROKE, FailureKind.TOO_WIDE),
        (Reason.IMPOSSIBLE_GRASP, HandRule.CLOSING, FailureKind.TOO_WIDE),
        (Reason.IMPOSSIBLE_GRASP, HandRule.SINK, FailureKind.LANDED_ON),
    ],
)
def test_a_failed_grasp_is_named_by_its_reason_and_the_hand_rule_it_broke(reason, rule, kind) -> None:
    outcome = TrialOutcome(Status.FAILURE, reason, hand_rule=rule)
    assert failure_kind(outcome) is kind
    assert feedback_for(outcome) == feedback_text(kind)


@pytest.mark.parametrize(
    "outcome",
    [
        TrialOutcome(Status.SUCCESS, Reason.LIFTED),
        TrialOutcome(Status.ABORTED, Reason.INTERRUPTED),
        TrialOutcome(Status.FAILURE, Reason.DRIVER_ERROR),
        TrialOutcome(Status.FAILURE, Reason.BACKEND_ERROR),
        TrialOutcome(Status.FAILURE, Reason.NO_GRASP),
        TrialOutcome(Status.FAILURE, Reason.SKIPPED),
    ],
)
def test_what_is_no_failure_of_the_grasp_gets_no_feedback(outcome) -> None:
    assert failure_kind(outcome) is None and feedback_for(outcome) is None


def test_the_feedback_names_the_part_a_slipping_grasp_held() -> None:
    assert (
        feedback_for(TrialOutcome(Status.FAILURE, Reason.SLIPPED, held_parts=("body",)))
        == "The grasp slipped off the body. Grasp it again."
    )
    assert feedback_for(TrialOutcome(Status.FAILURE, Reason.SLIPPED, held_parts=())) == "The grasp slipped off the object. Grasp it again."


def test_the_judge_of_a_simulated_trial_records_the_rule_an_impossible_grasp_broke() -> None:
    assert broken_rule(HandContact(max_width_m=STROKE_M + 0.002), 0.05) is HandRule.STROKE
    assert broken_rule(HandContact(max_width_m=0.07, max_sink_m=0.003), 0.05) is HandRule.SINK
    assert broken_rule(HandContact(max_width_m=STROKE_M), STROKE_M) is HandRule.CLOSING
    assert broken_rule(HandContact(max_width_m=0.06, max_sink_m=0.0005), 0.05) is None
