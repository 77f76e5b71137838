"""What a trial gathers as it runs (:class:`TrialState`), and what its phases share (:class:`TrialRun`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, TypeVar

from rtgrasp_robot.drivers.driver import ExecutionRecord, GripperEvent
from rtgrasp_robot.geometry.deprojection import GraspTarget
from rtgrasp_robot.objects.object_set import TrialSpec
from rtgrasp_robot.planning.pick import PickPlan
from rtgrasp_robot.predictors.predictor import GraspPrediction
from rtgrasp_robot.record.outcome import Reason, Status, TrialOutcome, failure_kind
from rtgrasp_robot.record.trial_record import AttemptRecord, GraspPose, HandExtent, PlanExtent, PredictedGrasp, Turn
from rtgrasp_robot.rgbd import CropView
from rtgrasp_robot.trials.executor import Evidence
from rtgrasp_robot.trials.guarded_log import GuardedTrialLog
from rtgrasp_robot.trials.stopwatch import Stopwatch

_T = TypeVar("_T")


@dataclass
class TrialState:
    """What a trial has gathered, phase by phase; each phase reads what the ones before it left.

    Attributes:
        instruction: What the predictor is asked (the operator's pick for the trial).
        records: The executed motions, the braking one included.
        gripper: The gripper's actions.
        executed_logged: The execution is in the trial's log already.
        crop: The captured crop.
        prediction: The grasp to execute (after the operator's review, in an interactive session).
        target: The deprojected grasp.
        plan: The checked pick.
        evidence: What the executed pick showed.
        turns: The conversation with the predictor, in an interactive session or one of several
            attempts.
        conversation: The predictor's own conversation, when it converses (review or attempts);
            opaque to the loop.
        attempt: Which attempt the fields above belong to, from 1.
        attempts: The records of the attempts before this one.
    """

    instruction: str
    records: list[ExecutionRecord] = field(default_factory=list)
    gripper: list[GripperEvent] = field(default_factory=list)
    executed_logged: bool = False
    crop: CropView | None = None
    prediction: GraspPrediction | None = None
    target: GraspTarget | None = None
    plan: PickPlan | None = None
    evidence: Evidence | None = None
    turns: list[Turn] | None = None
    conversation: Any = None
    attempt: int = 1
    attempts: list[AttemptRecord] = field(default_factory=list)

    def attempt_record(self, outcome: TrialOutcome, feedback: str | None = None) -> AttemptRecord:
        """The current attempt's record, with the feedback it drew (``None``: the trial's last)."""
        plan = None if self.plan is None else PlanExtent(round(self.plan.motion_duration_s, 6), len(self.plan.steps))
        return AttemptRecord(
            self.attempt,
            outcome.status,
            outcome.reason,
            outcome.detail,
            failure_kind(outcome),
            self.predicted(),
            plan,
            self.grasp_base(),
            outcome.gripper_width_m,
            held_parts(outcome),
            hand_extent(outcome),
            feedback,
        )

    def next_attempt(self, outcome: TrialOutcome, feedback: str) -> None:
        """Close the current attempt with its outcome and the feedback it drew; clear what the next one makes."""
        self.attempts.append(self.attempt_record(outcome, feedback))
        self.attempt += 1
        self.records, self.gripper, self.executed_logged = [], [], False
        self.prediction = self.target = self.plan = self.evidence = None

    def outcome(self, status: Status, reason: Reason, detail: str, width_m: float | None = None) -> TrialOutcome:
        """How the trial ended, with the predicted and the planned grasp when it got that far."""
        return TrialOutcome(status, reason, detail, width_m, self.predicted(), self.grasp_base())

    def predicted(self) -> PredictedGrasp | None:
        """The prediction as the trial's record holds it."""
        p = self.prediction
        return None if p is None else PredictedGrasp(p.x, p.y, p.theta_rad, p.text)

    def grasp_base(self) -> GraspPose | None:
        """The planned grasp in the base frame as the trial's record holds it [m, rad]."""
        if self.plan is None:
            return None
        p = self.plan.base_T_grasp[:3, 3]
        shift_m = None if self.target is None else float(self.target.centring_shift_m)
        return GraspPose(float(p[0]), float(p[1]), float(p[2]), self.plan.yaw_rad, shift_m)

    def require_crop(self) -> CropView:
        """The captured crop (a phase after the capture reads it)."""
        return _present(self.crop, "crop")

    def require_prediction(self) -> GraspPrediction:
        """The prediction (a phase after the prediction reads it)."""
        return _present(self.prediction, "prediction")

    def require_target(self) -> GraspTarget:
        """The deprojected grasp (a phase after the deprojection reads it)."""
        return _present(self.target, "target")

    def require_plan(self) -> PickPlan:
        """The checked pick (a phase after the planning reads it)."""
        return _present(self.plan, "plan")

    def require_evidence(self) -> Evidence:
        """What the pick showed (the judgement reads it)."""
        return _present(self.evidence, "evidence")


@dataclass
class TrialRun:
    """One trial under way: what its phases share.

    Attributes:
        trial: The trial.
        log: Its ``.rrd``.
        watch: The time each stage took.
        state: What the phases gathered so far.
    """

    trial: TrialSpec
    log: GuardedTrialLog
    watch: Stopwatch
    state: TrialState


def _present(value: _T | None, name: str) -> _T:
    if value is None:
        raise RuntimeError(f"the trial's {name} is read before the phase that makes it ran")
    return value


def held_parts(outcome: TrialOutcome) -> tuple[str, ...] | None:
    """The parts a pad touched at the end of the hold, where the world's contacts tell them."""
    return None if outcome.held_parts is None else tuple(outcome.held_parts)


def hand_extent(outcome: TrialOutcome) -> HandExtent | None:
    """The fingers' widest opening and deepest sink, rounded to the micrometre, in a simulated world."""
    if outcome.hand is None:
        return None
    width = outcome.hand.max_width_m
    return HandExtent(None if math.isnan(width) else round(width, 6), round(outcome.hand.max_sink_m, 6))
