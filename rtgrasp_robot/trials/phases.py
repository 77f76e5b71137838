"""The phases of a trial: ready and place, capture, predict, deproject, plan, execute, judge.

Each phase reads what the ones before it left in the trial's :class:`~rtgrasp_robot.trials.state.TrialState`
and returns ``None`` to go on, or the :class:`~rtgrasp_robot.record.outcome.TrialOutcome` that ends
the attempt. :class:`~rtgrasp_robot.trials.loop.TrialRunner` runs them in order.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rtgrasp_robot.errors import (
    ArmNotHomeError,
    CaptureError,
    ConnectionLostError,
    DriverError,
    NoDepthError,
    PlanningError,
    PredictionError,
    TrajectoryRejectedError,
    UnreachableError,
)
from rtgrasp_robot.planning.pick import plan_pick
from rtgrasp_robot.predictors.predictor import GraspPrediction, Observation, RefinablePredictor
from rtgrasp_robot.record.outcome import Reason, Status, TrialOutcome, judge_simulated
from rtgrasp_robot.record.trial_record import TurnRole
from rtgrasp_robot.sim.hand_rules import broken_rule
from rtgrasp_robot.sim.world import World
from rtgrasp_robot.trials.executor import StepExecutor
from rtgrasp_robot.trials.operator import BaseOperator
from rtgrasp_robot.trials.recovery import ready_arm
from rtgrasp_robot.trials.review import add_turn, review
from rtgrasp_robot.trials.signals import checkpoint
from rtgrasp_robot.trials.state import TrialRun
from rtgrasp_robot.workcell.cell import Workcell

GRIPPER_GAP_S = 0.4
"""The time the plan's log leaves for each gripper action between motions [s]."""
DEATH_SEEN_S = 3.0
"""How long a lost connection waits for the world to see one of its processes dead before it
blames the connection [s]: a killed simulator can fall silent before it can be reaped."""


class Phases:
    """The phases of a trial on one workcell.

    Args:
        cell: The workcell, connected.
        operator: Who places objects and confirms lifts without a world, and reviews predictions.
        interactive: The operator reviews each prediction (``run --interactive``).
        attempts: Grasps a trial may take (``run --attempts``).
    """

    def __init__(self, cell: Workcell, operator: BaseOperator, *, interactive: bool, attempts: int) -> None:
        self.cell = cell
        self.operator = operator
        self.interactive = interactive
        self.attempts = attempts

    def prepare(self, run: TrialRun) -> TrialOutcome | None:
        """Ready the arm (release, retreat up, home) and place the object."""
        cell, trial = self.cell, run.trial
        with run.watch.stage("home"):
            try:
                ready_arm(cell)
            except ArmNotHomeError as err:
                return TrialOutcome(Status.ABORTED, Reason.NOT_HOME, f"before the trial: {err}")
        if cell.world is not None:
            cell.world.place(trial.obj, trial.placement, cell.robot.fk(cell.driver.q_rad), cell.driver.gripper_width_m)
        else:
            self.operator.place(trial)
        return None

    def capture(self, run: TrialRun) -> TrialOutcome | None:
        """Capture the crop; the first attempt also logs the camera and the robot."""
        cell, log, state = self.cell, run.log, run.state
        with run.watch.stage("capture"):
            cell.camera.prepare(run.trial)
            try:
                state.crop = crop = cell.camera.capture_crop(cell.crop, cell.calibration.intrinsics)
            except CaptureError as err:
                return TrialOutcome(Status.FAILURE, Reason.CAPTURE_FAILED, str(err))
        with run.watch.stage("log"):
            if state.attempt == 1:
                log.camera(cell.calibration, crop)
                log.robot(cell.robot, cell.driver.q_rad, cell.driver.gripper_width_m)
            if cell.world is not None:
                log.object_pose(cell.world.object_pose(), run.trial.obj.name)
            log.capture(crop)
            log.phase("captured")
        return None

    def predict(self, run: TrialRun) -> TrialOutcome | None:
        """Predict a grasp (starting a conversation where a review or later attempts need one)."""
        predictor, state = self.cell.require_predictor(), run.state
        observation = Observation(state.require_crop(), state.instruction)

        def ask() -> GraspPrediction:
            if (self.interactive or self.attempts > 1) and isinstance(predictor, RefinablePredictor):
                state.conversation, prediction = predictor.start(observation)
                return prediction
            return predictor.predict(observation)

        return self._answer(run, ask)

    def again(self, run: TrialRun, feedback: str) -> TrialOutcome | None:
        """Start the next attempt: log it, ready the arm, judge the object afresh, capture again,
        tell the model what happened and take its new answer."""
        cell, log, state = self.cell, run.log, run.state
        log.attempt(state.attempt)
        log.phase(f"attempt {state.attempt}", feedback)
        with run.watch.stage("home"):
            try:
                readiness = ready_arm(cell)
            except ArmNotHomeError as err:
                return state.outcome(Status.ABORTED, Reason.NOT_HOME, f"before attempt {state.attempt}: {err}")
        with run.watch.stage("log"):
            if readiness.records or readiness.gripper:
                log.executed(readiness.records, readiness.gripper)
        if cell.world is not None:
            cell.world.begin_attempt()
        checkpoint()
        failed = self.capture(run)
        if failed is not None:
            return failed
        checkpoint()
        return self._refine(run, feedback)

    def deproject(self, run: TrialRun) -> TrialOutcome | None:
        """The prediction's grasp in the base frame, from the crop's depth."""
        state, cell = run.state, self.cell
        crop, prediction = state.require_crop(), state.require_prediction()
        with run.watch.stage("deproject"):
            try:
                state.target = cell.deproject(prediction, crop)
            except NoDepthError as err:
                return state.outcome(Status.FAILURE, Reason.NO_DEPTH, str(err))
        return None

    def plan(self, run: TrialRun) -> TrialOutcome | None:
        """Plan and check the pick from where the arm is."""
        cell, state, log = self.cell, run.state, run.log
        target = state.require_target()
        with run.watch.stage("plan"):
            try:
                plan = plan_pick(
                    cell.robot, target, cell.driver.q_rad, np.array(cell.config.robot.home_q_rad), cell.envelope, cell.pick_settings
                )
            except UnreachableError as err:
                return state.outcome(Status.FAILURE, Reason.UNREACHABLE, str(err))
            except (TrajectoryRejectedError, PlanningError) as err:
                return state.outcome(Status.FAILURE, Reason.PLAN_REJECTED, str(err))
        state.plan = plan
        with run.watch.stage("log"):
            log.grasp(target, plan.base_T_grasp)
            log.plan(plan, cell.robot, GRIPPER_GAP_S)
            log.phase("planned", f"{plan.motion_duration_s:.2f} s of motion")
        return None

    def execute(self, run: TrialRun) -> TrialOutcome | None:
        """Run the plan; a step that fails ends the trial with the arm readied from where it is."""
        cell, state, log = self.cell, run.state, run.log
        executor = StepExecutor(cell.driver, cell.world, state.records, state.gripper)
        with run.watch.stage("execute"):
            try:
                state.evidence = executor.run(state.require_plan())
            except ConnectionLostError as err:
                return state.outcome(Status.ABORTED, Reason.CONNECTION_LOST, connection_lost_detail(cell, err))
            except (DriverError, TrajectoryRejectedError) as err:
                failed: str | None = str(err)
            else:
                failed = None
        if failed is not None:
            with run.watch.stage("recover"):
                return self._recover_after(run, failed)
        with run.watch.stage("log"):
            log.executed(state.records, state.gripper)
            state.executed_logged = True
            if cell.world is not None:
                log.world_evidence(cell.world.evidence)
            log.phase("executed")
        return None

    def judge(self, run: TrialRun) -> TrialOutcome:
        """Success or failure from the world's evidence, or from the fingers and the operator."""
        world = self.cell.world
        return self._judge_simulated(run, world) if world is not None else self._judge_by_operator(run)

    # ------------------------------------------------------------------ parts of phases
    def _take(self, run: TrialRun, prediction: GraspPrediction) -> TrialOutcome | None:
        """Log a prediction, then let the operator review it (interactive) or record the answer's turn."""
        state = run.state
        crop = state.require_crop()
        state.prediction = prediction
        with run.watch.stage("log"):
            run.log.prediction(prediction, crop)
            run.log.phase("predicted")
        if self.interactive:
            reviewed = review(self.cell.require_predictor(), self.operator, run, crop, prediction)
            if reviewed is None:
                return state.outcome(Status.FAILURE, Reason.SKIPPED, "the operator skipped the trial")
            state.prediction = reviewed
        elif state.conversation is not None:
            if state.turns is None:
                add_turn(run, TurnRole.USER, state.instruction)
            add_turn(run, TurnRole.ASSISTANT, prediction.text)
        return None

    def _refine(self, run: TrialRun, feedback: str) -> TrialOutcome | None:
        """Tell the model how the attempt went, and take its new answer."""
        predictor = self.cell.require_predictor()
        if not isinstance(predictor, RefinablePredictor):  # check_attempts refused the session already
            raise TypeError(f"the {predictor.name} predictor cannot take feedback")

        def ask() -> GraspPrediction:
            add_turn(run, TurnRole.USER, feedback)
            return predictor.refine(run.state.conversation, feedback)

        return self._answer(run, ask)

    def _answer(self, run: TrialRun, ask: Callable[[], GraspPrediction]) -> TrialOutcome | None:
        """Time the predictor's answer (``ask``); an answer with no grasp ends the attempt, a grasp is taken."""
        with run.watch.stage("predict"):
            try:
                prediction = ask()
            except PredictionError as err:
                failed: TrialOutcome | None = TrialOutcome(Status.FAILURE, Reason.of_prediction_error(err), err.reason)
            else:
                failed = None
        if failed is not None:
            return _no_grasp(run, failed)
        return self._take(run, prediction)

    def _recover_after(self, run: TrialRun, failed: str) -> TrialOutcome:
        """End a trial whose step failed: ready the arm from where it is, and say what happened.

        Raises:
            ConnectionLostError: The arm stopped answering during the recovery.
        """
        state, log = run.state, run.log
        log.phase("step failed", failed)
        try:
            readiness = ready_arm(self.cell)
        except ArmNotHomeError as err:
            log.phase("recovery failed", str(err))
            return state.outcome(Status.ABORTED, Reason.NOT_HOME, f"{failed}; then {err}")
        state.records.extend(readiness.records)
        state.gripper.extend(readiness.gripper)
        log.phase("recovered", readiness.summary())
        return state.outcome(Status.FAILURE, Reason.DRIVER_ERROR, f"{failed}; recovery: {readiness.summary()}")

    def _judge_simulated(self, run: TrialRun, world: World) -> TrialOutcome:
        """The world's verdict from the lift, the hold, the fingers and the contacts."""
        grasp, state = self.cell.config.grasp, run.state
        evidence = state.require_evidence()
        snapshot = evidence.grasp
        status, reason, detail = judge_simulated(
            lift_at_end_m=evidence.lift_at_end_m,
            lift_after_hold_m=evidence.lift_after_hold_m,
            width_after_close_m=evidence.width_after_close_m,
            collision=world.evidence.collision,
            min_lift_m=grasp.min_lift_m,
            min_width_m=grasp.success_min_width_m,
            hand=snapshot.hand if snapshot is not None else None,
        )
        outcome = state.outcome(status, reason, detail, evidence.width_after_lift_m)
        if snapshot is not None:
            outcome.held_parts, outcome.hand = snapshot.held_parts, snapshot.hand
            if reason == Reason.IMPOSSIBLE_GRASP:
                outcome.hand_rule = broken_rule(snapshot.hand, evidence.width_after_close_m)
        return outcome

    def _judge_by_operator(self, run: TrialRun) -> TrialOutcome:
        """Without a world: nothing between the fingers is a miss; else the operator says whether it was lifted."""
        grasp, state = self.cell.config.grasp, run.state
        width = state.require_evidence().width_after_lift_m
        if width <= grasp.success_min_width_m:
            detail = f"gripper width after the lift is {width * 1000:.1f} mm: nothing between the fingers"
            return state.outcome(Status.FAILURE, Reason.MISSED, detail, width)
        if not self.operator.confirm(f"Was '{run.trial.obj.name}' lifted?"):
            return state.outcome(Status.FAILURE, Reason.OPERATOR_REJECTED, "the operator saw no lift", width)
        return state.outcome(Status.SUCCESS, Reason.LIFTED, f"held at {width * 1000:.1f} mm after the lift", width)


def _no_grasp(run: TrialRun, failed: TrialOutcome) -> TrialOutcome:
    """Log a prediction that gave no grasp, and end the attempt with its outcome."""
    with run.watch.stage("log"):
        run.log.predictor_text(f"{failed.reason}: {failed.detail}")
        run.log.phase("predicted", "no grasp")
    return failed


def connection_lost_detail(cell: Workcell, err: ConnectionLostError) -> str:
    """Why the arm is out of reach: the world's dead child when there is one (waiting up to
    :data:`DEATH_SEEN_S` for it to be seen dead), else the error."""
    fault = cell.world.fault(DEATH_SEEN_S) if cell.world is not None else None
    if fault is not None:
        return fault
    return f"{err}; {err.on_its_own}" if err.on_its_own else str(err)
