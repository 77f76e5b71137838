"""The conversation of a trial: its turns, and the operator's review of each prediction (``run --interactive``)."""

from __future__ import annotations

from rtgrasp_robot.errors import PredictionError
from rtgrasp_robot.predictors.predictor import GraspPrediction, GraspPredictor, RefinablePredictor
from rtgrasp_robot.record.trial_record import Turn, TurnRole
from rtgrasp_robot.rgbd import CropView
from rtgrasp_robot.trials.operator import ACCEPT, SKIP, BaseOperator
from rtgrasp_robot.trials.state import TrialRun


def add_turn(run: TrialRun, role: TurnRole, text: str) -> None:
    """Add a turn to the trial's conversation, in the journal's ``turns`` and the log."""
    state = run.state
    if state.turns is None:
        state.turns = []
    state.turns.append(Turn(role, text))
    run.log.turn(len(state.turns) - 1, role, text)


def review(
    predictor: GraspPredictor, operator: BaseOperator, run: TrialRun, crop: CropView, prediction: GraspPrediction
) -> GraspPrediction | None:
    """Let the operator accept, refine or skip a prediction.

    Every turn goes into the log and, as ``turns``, into the trial's journal record (a later
    attempt's review goes on from the turns before it).

    Args:
        predictor: The workcell's predictor; refinements need one that converses.
        operator: Who reviews.
        run: The trial; its state holds the instruction and the predictor's conversation.
        crop: The captured crop, for the log of each refined prediction.
        prediction: The prediction to review.

    Returns:
        The accepted prediction, or ``None`` when the operator skipped the trial.
    """
    state = run.state
    refinable = predictor if isinstance(predictor, RefinablePredictor) and state.conversation is not None else None
    if state.turns is None:
        add_turn(run, TurnRole.USER, state.instruction)
    while True:
        add_turn(run, TurnRole.ASSISTANT, prediction.text)
        choice = _choice(predictor, operator, run, prediction, can_refine=refinable is not None)
        if choice is None:
            return None
        if choice == ACCEPT or refinable is None:  # without a conversation the only choices are accept and skip
            return prediction
        add_turn(run, TurnRole.USER, choice)
        try:
            prediction = refinable.refine(state.conversation, choice)
        except PredictionError as err:
            operator.say(f"the refinement gave no usable pose ({err}); try again, accept the last one or skip")
            continue
        run.log.prediction(prediction, crop)


def _choice(
    predictor: GraspPredictor, operator: BaseOperator, run: TrialRun, prediction: GraspPrediction, *, can_refine: bool
) -> str | None:
    """What the operator makes of a prediction: :data:`ACCEPT`, a refinement to send, or ``None`` (skip).

    A refinement is taken only when ``can_refine``; otherwise the operator is told so and asked again.
    """
    trial, instruction = run.trial, run.state.instruction
    hint = f"\n(the object's hint, to type as a refinement: {trial.hint})" if trial.hint and trial.hint != instruction else ""
    while True:
        choice = operator.review(trial, f"--- {trial.trial_id}, {predictor.name}:\n{prediction.text}{hint}")
        if choice == ACCEPT:
            return ACCEPT
        if choice.lower() in (SKIP, "skip"):
            return None
        if can_refine:
            return choice
        operator.say(f"the {predictor.name} predictor cannot take refinements; accept or skip")
