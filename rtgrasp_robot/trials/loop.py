"""The trial loop behind ``rtgrasp-robot run``.

For each object and placement: place the object, capture, predict, deproject, plan, execute,
judge the outcome and log it, phase by phase, to the trial's ``.rrd``; then journal the trial.

With ``run --attempts N`` a grasp that failed (:func:`~rtgrasp_robot.record.outcome.failure_kind`:
missed, slipped, impossible for a real hand, into the table, off the object, out of reach) is not
the trial's end while attempts are left: in the same conversation the model is told what happened
(:mod:`rtgrasp_robot.answer.feedback`) and asked to grasp again; the arm is readied
(:mod:`rtgrasp_robot.trials.recovery`), the world judges the object afresh where it now lies, the
camera captures again (the new depth is deprojected; the conversation keeps its first image), and
the new answer is deprojected, planned, checked and executed like the first. Every attempt goes
into the trial's journal record (``attempts``) and its ``.rrd`` (the ``attempt`` timeline and
``trial/attempts``); the trial ends as its last attempt did.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from rtgrasp_robot.rgbd import CropView
from rtgrasp_robot.geometry.calibration_file import check_crop_fits, load_calibration
from rtgrasp_robot.objects.object_set import InstructionSource, LoadedObjects, ObjectSpec, TrialSpec
from rtgrasp_robot.workcell.schema import WorkcellConfig
from rtgrasp_robot.drivers.driver import ExecutionRecord, GripperEvent
from rtgrasp_robot.errors import (
    ArmNotHomeError,
    CaptureError,
    ConnectionLostError,
    DriverError,
    NoDepthError,
    PlanningError,
    PredictionError,
    SessionError,
    SessionStorageError,
    TrajectoryRejectedError,
    UnreachableError,
)
from rtgrasp_robot.geometry.deprojection import GraspTarget, deproject_grasp
from rtgrasp_robot.planning.pick import GripperAction, MoveStep, PickPlan, StepRole, WaitStep, plan_pick
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.planning.plan_checker import plan_checker
from rtgrasp_robot.predictors.predictor import GraspPrediction, Observation, RefinablePredictor
from rtgrasp_robot.record.trial_log import TrialLog
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.sim.hand_rules import broken_rule
from rtgrasp_robot.sim.world import GraspSnapshot
from rtgrasp_robot.workcell.build_context import build_context
from rtgrasp_robot.trials.recovery import Readiness, ready_arm
from rtgrasp_robot.workcell.cell import Workcell
from rtgrasp_robot.record.outcome import Reason, Status, TrialOutcome, failure_kind, feedback_for, judge_simulated
from rtgrasp_robot.record.journal import SessionDir, now_iso
from rtgrasp_robot.record.trial_record import AttemptRecord, GraspPose, HandExtent, PlanExtent, PredictedGrasp, TrialRecord, Turn, TurnRole
from rtgrasp_robot.trials.operator import ACCEPT, SKIP, BaseOperator
from rtgrasp_robot.trials.signals import checkpoint, interrupt_name

HOME_TOLERANCE_RAD = 1e-3
GRIPPER_GAP_S = 0.4
CRASH_MESSAGE_CHARS = 200

_T = TypeVar("_T")


def build_workcell(config: WorkcellConfig, source: str, objects: Sequence[ObjectSpec] = ()) -> Workcell:
    """Load the calibration and robot model, and build camera, driver and predictor.

    Args:
        config: The workcell.
        source: Where it came from, for error messages.
        objects: The objects the session will place.

    Raises:
        ConfigError: The calibration is missing or malformed, or the crop leaves the image.
    """
    calibration = load_calibration(config.resolve(config.camera.calibration), source)
    checkpoint()
    crop = config.camera.crop
    if config.camera.crop_source == "calibration" and calibration.crop is not None:
        crop = calibration.crop
        check_crop_fits(calibration.intrinsics, crop, str(calibration.path), "crop")
    else:
        check_crop_fits(calibration.intrinsics, crop, source)
    truth = config.camera.scene_calibration()
    scene = load_calibration(config.resolve(truth), source, "camera.truth") if truth else None
    robot = load_robot(config.robot.model)
    checkpoint()
    world = config.driver.make_world(build_context(config, calibration, robot, scene_calibration=scene, objects=objects))
    checkpoint()
    context = build_context(config, calibration, robot, world=world, scene_calibration=scene, objects=objects)
    camera = config.camera.make(context)
    checkpoint()
    driver = config.driver.make(context)
    checkpoint()
    predictor = config.predictor.make(context)
    checkpoint()
    return Workcell(config=config, calibration=calibration, crop=crop, robot=robot, world=world, camera=camera, driver=driver, predictor=predictor)


def all_trials(objects: LoadedObjects, instruction_source: InstructionSource = InstructionSource.TASK) -> list[TrialSpec]:
    """Every object in every placement, in file order, with instructions from ``instruction_source``."""
    return [TrialSpec(obj, k + 1, instruction_source) for obj in objects.objects for k in range(len(obj.placements))]


class _Stopwatch:
    def __init__(self) -> None:
        self.durations: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        start = time.perf_counter()
        try:
            yield
        finally:
            self.durations[name] = self.durations.get(name, 0.0) + time.perf_counter() - start


def go_home(cell: Workcell) -> None:
    """Move to the home configuration if the arm is not there (planned and checked)."""
    home = np.array(cell.config.robot.home_q_rad)
    q = cell.driver.q_rad
    if np.max(np.abs(q - home)) <= HOME_TOLERANCE_RAD:
        return
    limits = cell.robot.limits.scaled(cell.config.motion.speed_scale)
    trajectory = plan_joint_motion(q, home, limits, name="current->home")
    plan_checker(cell.robot, cell.envelope).check(trajectory, q).raise_for_failure()
    cell.driver.execute(trajectory)


@dataclass
class Evidence:
    """What the executed pick showed; NaN where the pick did not get that far.

    Attributes:
        width_after_close_m: Finger width when the gripper stopped closing [m].
        width_after_lift_m: Finger width at the end of the lift [m].
        lift_at_end_m: Object height above rest at the end of the lift [m] (NaN without a world).
        lift_after_hold_m: The same after the hold [m].
        grasp: The fingers' record and the parts they held at the end of the hold (``None``
            without a world, or when the pick did not get that far).
    """

    width_after_close_m: float = math.nan
    width_after_lift_m: float = math.nan
    lift_at_end_m: float = math.nan
    lift_after_hold_m: float = math.nan
    grasp: GraspSnapshot | None = None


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
        conversation: The predictor's own conversation, when it converses (review or attempts).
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
            self.attempt, outcome.status, outcome.reason, outcome.detail, failure_kind(outcome), self.predicted(), plan,
            self.grasp_base(), outcome.gripper_width_m, _held_parts(outcome), _hand_extent(outcome), feedback,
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
        return GraspPose(float(p[0]), float(p[1]), float(p[2]), self.plan.yaw_rad)

    def require_crop(self) -> CropView:
        return _present(self.crop, "crop")

    def require_prediction(self) -> GraspPrediction:
        return _present(self.prediction, "prediction")

    def require_target(self) -> GraspTarget:
        return _present(self.target, "target")

    def require_plan(self) -> PickPlan:
        return _present(self.plan, "plan")

    def require_evidence(self) -> Evidence:
        return _present(self.evidence, "evidence")


def _present(value: _T | None, name: str) -> _T:
    if value is None:
        raise RuntimeError(f"the trial's {name} is read before the phase that makes it ran")
    return value


class TrialRunner:
    """Runs single trials on a connected workcell.

    Args:
        cell: The workcell, connected.
        session: The session folder.
        operator: Who places objects, confirms lifts on real hardware, gives each trial's
            instruction and, with ``interactive``, reviews each prediction.
        attempts: Grasps a trial may take (``run --attempts``); more than one needs a predictor
            that converses and a world that judges each grasp afresh.

    Raises:
        UsageError: ``attempts`` is below 1, or above 1 with a predictor or world that cannot take it.
    """

    def __init__(
        self, cell: Workcell, session: SessionDir, operator: BaseOperator, *, interactive: bool = False, live_url: str | None = None,
        attempts: int = 1,
    ) -> None:
        check_attempts(cell, attempts)
        self.cell = cell
        self.session = session
        self.operator = operator
        self.interactive = interactive
        self.live_url = live_url
        self.attempts = attempts

    def run(self, trial: TrialSpec) -> TrialOutcome:
        """Run one trial and journal it.

        A backend that raises ends the trial as a ``backend_error`` failure and the session goes
        on. A lost bridge connection, or a dead child of the simulated world, ends it as
        ``aborted`` (``connection_lost``): the arm's state is in doubt.

        Raises:
            KeyboardInterrupt: Ctrl-C, or a stop signal (:mod:`rtgrasp_robot.trials.signals`),
                after braking the arm and journaling the trial as aborted.
            SessionStorageError: The trial's log or the journal cannot be written.
        """
        cell = self.cell
        log = _StorageGuard.open(self.session, trial.trial_id, self.live_url)
        p = trial.placement
        instruction = self.operator.instruction(trial)
        log.info(
            trial_id=trial.trial_id, object_name=trial.obj.name, category=trial.obj.category,
            placement=trial.placement_index, x_m=p.x, y_m=p.y, yaw_rad=p.yaw, instruction=instruction,
            predictor=cell.predictor.name, driver=cell.driver.name,
        )
        log.phase("started")
        if self.attempts > 1:
            log.attempt(1)
        watch = _Stopwatch()
        state = TrialState(instruction)
        try:
            outcome = self._run(trial, log, watch, state)
        except KeyboardInterrupt as interrupt:
            rest = self.brake(state)
            outcome = TrialOutcome(Status.ABORTED, Reason.INTERRUPTED, f"stopped by {interrupt_name(interrupt)}; {rest}")
            self._finish(trial, log, watch, state, outcome)
            raise
        except ConnectionLostError as err:
            outcome = TrialOutcome(Status.ABORTED, Reason.CONNECTION_LOST, self._connection_lost(err))
        except SessionError:
            raise
        except Exception as err:  # a backend's bug or a value it cannot handle: this trial fails, the session goes on
            log.phase("error", "".join(traceback.format_exception(err)))
            try:
                rest = self.brake(state, lost_is_fatal=True)
            except ConnectionLostError as lost:
                outcome = TrialOutcome(Status.ABORTED, Reason.CONNECTION_LOST, self._connection_lost(lost))
            else:
                outcome = TrialOutcome(Status.FAILURE, Reason.BACKEND_ERROR, f"{crash_detail(err)}; {rest}")
        if outcome.status != Status.SUCCESS and outcome.reason != Reason.CONNECTION_LOST:
            fault = cell.world.fault() if cell.world is not None else None
            if fault is not None:  # the failure was a child of the world dying
                outcome = TrialOutcome(Status.ABORTED, Reason.CONNECTION_LOST, fault, prediction=outcome.prediction, grasp_base=outcome.grasp_base)
        self._finish(trial, log, watch, state, outcome)
        return outcome

    def brake(self, state: TrialState | None = None, *, lost_is_fatal: bool = False) -> str:
        """Bring the arm to rest after an interruption; what happened, in words.

        Args:
            state: The trial's records, which get the braking motion (a mock arm's).
            lost_is_fatal: Raise when the arm does not answer, instead of saying so.

        Raises:
            ConnectionLostError: With ``lost_is_fatal``, the arm did not answer the stop.
        """
        try:
            stopped = self.cell.driver.stop()
        except ConnectionLostError as err:
            if lost_is_fatal:
                raise
            return f"{err.peer} did not answer the stop; {err.on_its_own or 'its state is in doubt'}"
        except DriverError as err:
            return f"braking failed ({err})"
        if stopped is not None and state is not None:
            state.records.append(stopped)
        return "the robot was brought to rest"

    def _connection_lost(self, err: ConnectionLostError) -> str:
        """Why the arm is out of reach: the world's dead child when there is one, else the error."""
        fault = self.cell.world.fault() if self.cell.world is not None else None
        if fault is not None:
            return fault
        return f"{err}; {err.on_its_own}" if err.on_its_own else str(err)

    def _finish(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState, outcome: TrialOutcome) -> None:
        with watch.stage("log"):
            if (state.records or state.gripper) and not state.executed_logged:
                log.executed(state.records, state.gripper)
            if self.attempts > 1:
                log.attempt_outcome(state.attempt, outcome.status, outcome.reason, outcome.detail)
            log.outcome(status=outcome.status, reason=outcome.reason, detail=outcome.detail, gripper_width_m=outcome.gripper_width_m,
                        held_parts=outcome.held_parts, target_part=trial.obj.target_part)
            log.phase("outcome", f"{outcome.status} ({outcome.reason})")
            log.close()
        outcome.durations_s = {k: round(v, 6) for k, v in watch.durations.items()}
        self.session.journal.append(self._record(trial, state, outcome))

    def _record(self, trial: TrialSpec, state: TrialState, outcome: TrialOutcome) -> TrialRecord:
        """The trial's journal record."""
        several = self.attempts > 1
        return TrialRecord(
            trial=trial.trial_id, status=outcome.status, reason=outcome.reason, object=trial.obj.name, category=trial.obj.category,
            placement=trial.placement_index, detail=outcome.detail, gripper_width_m=outcome.gripper_width_m,
            prediction=outcome.prediction, grasp_base=outcome.grasp_base, durations_s=outcome.durations_s,
            rrd=self.session.rrd_path(trial.trial_id).name, finished_at=now_iso(),
            turns=tuple(state.turns) if state.turns is not None else None, target_part=trial.obj.target_part,
            held_parts=_held_parts(outcome), hand=_hand_extent(outcome), attempts_allowed=self.attempts if several else None,
            attempts=(*state.attempts, state.attempt_record(outcome)) if several else None,
        )

    def _run(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState) -> TrialOutcome:
        for phase in (self._prepare, self._capture, self._predict):
            checkpoint()
            failed = phase(trial, log, watch, state)
            if failed is not None:
                return failed
        while True:
            outcome = self._attempt(trial, log, watch, state)
            feedback = feedback_for(outcome) if state.attempt < self.attempts and state.conversation is not None else None
            if feedback is None:
                return outcome
            with watch.stage("log"):
                log.attempt_outcome(state.attempt, outcome.status, outcome.reason, outcome.detail, feedback)
            state.next_attempt(outcome, feedback)
            checkpoint()
            failed = self._again(trial, log, watch, state, feedback)
            if failed is not None:
                return failed

    def _attempt(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState) -> TrialOutcome:
        """Deproject, plan, execute and judge the current prediction."""
        for phase in (self._deproject, self._plan, self._execute):
            checkpoint()
            failed = phase(trial, log, watch, state)
            if failed is not None:
                return failed
        checkpoint()
        return self._judge(trial, state)

    def _again(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState, feedback: str) -> TrialOutcome | None:
        """Start the next attempt: log it, ready the arm, judge the object afresh, capture again,
        tell the model what happened and take its new answer."""
        cell = self.cell
        log.attempt(state.attempt)
        log.phase(f"attempt {state.attempt}", feedback)
        with watch.stage("home"):
            try:
                readiness = self._ready_arm()
            except ArmNotHomeError as err:
                return state.outcome(Status.ABORTED, Reason.NOT_HOME, f"before attempt {state.attempt}: {err}")
        with watch.stage("log"):
            if readiness.records or readiness.gripper:
                log.executed(readiness.records, readiness.gripper)
        if cell.world is not None:
            cell.world.begin_attempt()
        checkpoint()
        failed = self._capture(trial, log, watch, state)
        if failed is not None:
            return failed
        checkpoint()
        predictor = cell.predictor
        with watch.stage("predict"):
            self._turn(log, state, TurnRole.USER, feedback)
            try:
                prediction = predictor.refine(state.conversation, feedback)  # type: ignore[attr-defined]
            except PredictionError as err:
                failed = TrialOutcome(Status.FAILURE, Reason.of_prediction_error(err), err.reason)
        if failed is not None:
            return self._no_grasp(log, watch, failed)
        return self._take(trial, log, watch, state, prediction)

    def _prepare(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState) -> TrialOutcome | None:
        """Ready the arm (release, retreat up, home) and place the object."""
        cell = self.cell
        with watch.stage("home"):
            try:
                self._ready_arm()
            except ArmNotHomeError as err:
                return TrialOutcome(Status.ABORTED, Reason.NOT_HOME, f"before the trial: {err}")
        if cell.world is not None:
            cell.world.place(trial.obj, trial.placement, cell.robot.fk(cell.driver.q_rad), cell.driver.gripper_width_m)
        else:
            self.operator.place(trial)
        return None

    def _capture(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState) -> TrialOutcome | None:
        cell = self.cell
        with watch.stage("capture"):
            cell.camera.prepare(trial)
            try:
                state.crop = crop = cell.camera.capture_crop(cell.crop, cell.calibration.intrinsics)
            except CaptureError as err:
                return TrialOutcome(Status.FAILURE, Reason.CAPTURE_FAILED, str(err))
        with watch.stage("log"):
            if state.attempt == 1:
                log.camera(cell.calibration, crop)
                log.robot(cell.robot, cell.driver.q_rad, cell.driver.gripper_width_m)
            if cell.world is not None:
                log.object_pose(cell.world.object_pose(), trial.obj.name)
            log.capture(crop)
            log.phase("captured")
        return None

    def _predict(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState) -> TrialOutcome | None:
        """Predict a grasp, and let the operator review it in an interactive session."""
        predictor = self.cell.predictor
        crop = state.require_crop()
        observation = Observation(crop, state.instruction)
        with watch.stage("predict"):
            try:
                if (self.interactive or self.attempts > 1) and isinstance(predictor, RefinablePredictor):
                    state.conversation, prediction = predictor.start(observation)
                else:
                    prediction = predictor.predict(observation)
            except PredictionError as err:
                failed: TrialOutcome | None = TrialOutcome(Status.FAILURE, Reason.of_prediction_error(err), err.reason)
            else:
                failed = None
        if failed is not None:
            return self._no_grasp(log, watch, failed)
        return self._take(trial, log, watch, state, prediction)

    @staticmethod
    def _no_grasp(log: _StorageGuard, watch: _Stopwatch, failed: TrialOutcome) -> TrialOutcome:
        """Log a prediction that gave no grasp, and end the attempt with its outcome."""
        with watch.stage("log"):
            log.predictor_text(f"{failed.reason}: {failed.detail}")
            log.phase("predicted", "no grasp")
        return failed

    def _take(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState, prediction: GraspPrediction) -> TrialOutcome | None:
        """Log a prediction, then let the operator review it (interactive) or record the answer's turn."""
        crop = state.require_crop()
        state.prediction = prediction
        with watch.stage("log"):
            log.prediction(prediction, crop)
            log.phase("predicted")
        if self.interactive:
            reviewed = self._review(trial, state, crop, prediction, state.conversation, log)
            if reviewed is None:
                return state.outcome(Status.FAILURE, Reason.SKIPPED, "the operator skipped the trial")
            state.prediction = reviewed
        elif state.conversation is not None:
            if state.turns is None:
                self._turn(log, state, TurnRole.USER, state.instruction)
            self._turn(log, state, TurnRole.ASSISTANT, prediction.text)
        return None

    @staticmethod
    def _turn(log: _StorageGuard, state: TrialState, role: TurnRole, text: str) -> None:
        """Add a turn to the trial's conversation, in the journal's ``turns`` and the log."""
        if state.turns is None:
            state.turns = []
        state.turns.append(Turn(role, text))
        log.turn(len(state.turns) - 1, role, text)

    def _deproject(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState) -> TrialOutcome | None:
        crop, prediction = state.require_crop(), state.require_prediction()
        with watch.stage("deproject"):
            try:
                state.target = deproject_grasp(
                    prediction.x, prediction.y, prediction.theta_rad, crop.depth_m, crop.intrinsics,
                    self.cell.calibration.base_T_camera, self.cell.deprojection_settings,
                )
            except NoDepthError as err:
                return state.outcome(Status.FAILURE, Reason.NO_DEPTH, str(err))
        return None

    def _plan(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState) -> TrialOutcome | None:
        cell = self.cell
        target = state.require_target()
        with watch.stage("plan"):
            try:
                plan = plan_pick(cell.robot, target, cell.driver.q_rad, np.array(cell.config.robot.home_q_rad), cell.envelope, cell.pick_settings)
            except UnreachableError as err:
                return state.outcome(Status.FAILURE, Reason.UNREACHABLE, str(err))
            except (TrajectoryRejectedError, PlanningError) as err:
                return state.outcome(Status.FAILURE, Reason.PLAN_REJECTED, str(err))
        state.plan = plan
        with watch.stage("log"):
            log.grasp(target, plan.base_T_grasp)
            log.plan(plan, cell.robot, GRIPPER_GAP_S)
            log.phase("planned", f"{plan.motion_duration_s:.2f} s of motion")
        return None

    def _execute(self, trial: TrialSpec, log: _StorageGuard, watch: _Stopwatch, state: TrialState) -> TrialOutcome | None:
        """Run the plan; a step that fails ends the trial with the arm readied from where it is."""
        world = self.cell.world
        with watch.stage("execute"):
            try:
                state.evidence = self._run_steps(state.require_plan(), state)
            except ConnectionLostError as err:
                return state.outcome(Status.ABORTED, Reason.CONNECTION_LOST, self._connection_lost(err))
            except (DriverError, TrajectoryRejectedError) as err:
                failed = str(err)
            else:
                failed = None
        if failed is not None:
            with watch.stage("recover"):
                return self._recover_after(failed, log, state)
        with watch.stage("log"):
            log.executed(state.records, state.gripper)
            state.executed_logged = True
            if world is not None:
                log.world_evidence(world.evidence)
            log.phase("executed")
        return None

    def _recover_after(self, failed: str, log: _StorageGuard, state: TrialState) -> TrialOutcome:
        """End a trial whose step failed: ready the arm from where it is, and say what happened.

        Raises:
            ConnectionLostError: The arm stopped answering during the recovery.
        """
        log.phase("step failed", failed)
        try:
            readiness = self._ready_arm()
        except ArmNotHomeError as err:
            log.phase("recovery failed", str(err))
            return state.outcome(Status.ABORTED, Reason.NOT_HOME, f"{failed}; then {err}")
        state.records.extend(readiness.records)
        state.gripper.extend(readiness.gripper)
        log.phase("recovered", readiness.summary())
        return state.outcome(Status.FAILURE, Reason.DRIVER_ERROR, f"{failed}; recovery: {readiness.summary()}")

    def _judge(self, trial: TrialSpec, state: TrialState) -> TrialOutcome:
        """Success or failure from the world's evidence, or from the fingers and the operator."""
        cell, grasp = self.cell, self.cell.config.grasp
        evidence = state.require_evidence()
        width = evidence.width_after_lift_m
        if cell.world is not None:
            snapshot = evidence.grasp
            status, reason, detail = judge_simulated(
                lift_at_end_m=evidence.lift_at_end_m,
                lift_after_hold_m=evidence.lift_after_hold_m,
                width_after_close_m=evidence.width_after_close_m,
                collision=cell.world.evidence.collision,
                min_lift_m=grasp.min_lift_m,
                min_width_m=grasp.success_min_width_m,
                hand=snapshot.hand if snapshot is not None else None,
            )
            outcome = state.outcome(status, reason, detail, width)
            if snapshot is not None:
                outcome.held_parts, outcome.hand = snapshot.held_parts, snapshot.hand
                if reason == Reason.IMPOSSIBLE_GRASP:
                    outcome.hand_rule = broken_rule(snapshot.hand, evidence.width_after_close_m)
            return outcome
        if width <= grasp.success_min_width_m:
            detail = f"gripper width after the lift is {width * 1000:.1f} mm: nothing between the fingers"
            return state.outcome(Status.FAILURE, Reason.MISSED, detail, width)
        if not self.operator.confirm(f"Was '{trial.obj.name}' lifted?"):
            return state.outcome(Status.FAILURE, Reason.OPERATOR_REJECTED, "the operator saw no lift", width)
        return state.outcome(Status.SUCCESS, Reason.LIFTED, f"held at {width * 1000:.1f} mm after the lift", width)

    def _ready_arm(self) -> Readiness:
        """Release, retreat up, home (:mod:`rtgrasp_robot.trials.recovery`): before every trial,
        and after every failed step, the hand may hold or press on something.

        Raises:
            ArmNotHomeError: The arm is not home after the recovery.
            ConnectionLostError: The arm stopped answering.
        """
        return ready_arm(self.cell)

    def _review(self, trial: TrialSpec, state: TrialState, crop: Any, prediction: Any, conversation: Any, log: _StorageGuard) -> Any:
        """Let the operator accept, refine or skip a prediction; every turn goes into the log and,
        as ``turns``, into the trial's journal record (a later attempt's review goes on from the
        turns before it)."""
        predictor = self.cell.predictor
        instruction = state.instruction
        if state.turns is None:
            self._turn(log, state, TurnRole.USER, instruction)
        while True:
            self._turn(log, state, TurnRole.ASSISTANT, prediction.text)
            hint = f"\n(the object's hint, to type as a refinement: {trial.hint})" if trial.hint and trial.hint != instruction else ""
            while True:
                choice = self.operator.review(trial, f"--- {trial.trial_id}, {predictor.name}:\n{prediction.text}{hint}")
                if choice == ACCEPT:
                    return prediction
                if choice.lower() in (SKIP, "skip"):
                    return None
                if conversation is not None and isinstance(predictor, RefinablePredictor):
                    break
                self.operator.say(f"the {predictor.name} predictor cannot take refinements; accept or skip")
            self._turn(log, state, TurnRole.USER, choice)
            try:
                prediction = predictor.refine(conversation, choice)
            except PredictionError as err:
                self.operator.say(f"the refinement gave no usable pose ({err}); try again, accept the last one or skip")
                continue
            log.prediction(prediction, crop)

    def _run_steps(self, plan: PickPlan, state: TrialState) -> Evidence:
        """Run the plan's steps; returns the widths and lifts the outcome is judged on."""
        driver = self.cell.driver
        world = self.cell.world
        evidence = Evidence()

        def lift() -> float:
            value = world.object_lift_m() if world is not None else None
            return math.nan if value is None else value

        for step in plan.steps:
            if isinstance(step, MoveStep):
                state.records.append(driver.execute(step.trajectory))
                if step.role is StepRole.LIFT:
                    evidence.width_after_lift_m = driver.gripper_width_m
                    evidence.lift_at_end_m = lift()
            elif isinstance(step, WaitStep):
                driver.wait(step.duration_s)
                evidence.lift_after_hold_m = lift()
                if world is not None:
                    evidence.grasp = world.grasp_snapshot()
            elif step.action is GripperAction.GRASP:
                state.gripper.append(driver.gripper_grasp(step.width_m, step.force_n))
                evidence.width_after_close_m = state.gripper[-1].width_m
            else:
                state.gripper.append(driver.gripper_move(step.width_m))
        return evidence


def check_attempts(cell: Workcell, attempts: int) -> None:
    """Refuse ``run --attempts`` that the workcell cannot honour.

    A grasp is tried again only in the conversation it failed in, so more than one attempt needs a
    predictor that converses (``rtgrasp``, ``rtgrasp_server``); the geometric and GR-ConvNet
    predictors would only repeat their grasp. The world must judge each grasp afresh.

    Raises:
        UsageError: One line naming what cannot take the attempts, and what to do.
    """
    from rtgrasp_robot.errors import UsageError

    if isinstance(attempts, bool) or not isinstance(attempts, int) or attempts < 1:
        raise UsageError(f"--attempts must be a whole number of at least 1, got {attempts!r}")
    if attempts == 1:
        return
    if not isinstance(cell.predictor, RefinablePredictor):
        raise UsageError(
            f"--attempts {attempts}: the {cell.predictor.name} predictor cannot take feedback on a failed grasp (it would repeat it); "
            "use a model (--model DIR, or --model-server) or leave --attempts out"
        )
    if cell.world is not None and not cell.world.judges_attempts:
        raise UsageError(f"--attempts {attempts}: the {cell.world.name} world judges one grasp per placement; use --world mujoco or leave --attempts out")


def _held_parts(outcome: TrialOutcome) -> tuple[str, ...] | None:
    """The parts a pad touched at the end of the hold, where the world's contacts tell them."""
    return None if outcome.held_parts is None else tuple(outcome.held_parts)


def _hand_extent(outcome: TrialOutcome) -> HandExtent | None:
    """The fingers' widest opening and deepest sink, rounded to the micrometre, in a simulated world."""
    if outcome.hand is None:
        return None
    width = outcome.hand.max_width_m
    return HandExtent(None if math.isnan(width) else round(width, 6), round(outcome.hand.max_sink_m, 6))


def crash_detail(err: BaseException) -> str:
    """A backend exception in one line: its type, where it was raised and its message's start."""
    frames = traceback.extract_tb(err.__traceback__)
    where = f" at {Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else ""
    lines = str(err).strip().splitlines()
    message = lines[0][:CRASH_MESSAGE_CHARS] if lines else "(no message)"
    return f"{type(err).__name__}{where}: {message}"


class _StorageGuard:
    """A trial's :class:`TrialLog` whose write failures stop the session.

    Rerun reports a file it cannot write (a full disk) as a ``RuntimeError`` from its writer
    thread; every call through the guard turns that, and an ``OSError``, into
    :class:`SessionStorageError`, which ends the session with the command that resumes it.
    """

    def __init__(self, log: TrialLog, folder: Path) -> None:
        self._log = log
        self._folder = folder

    @classmethod
    def open(cls, session: SessionDir, trial_id: str, live_url: str | None) -> _StorageGuard:
        """Start the trial's log in the session folder."""
        try:
            log = TrialLog(session.rrd_path(trial_id), trial_id, session.name, live_url)
        except OSError as err:
            raise SessionStorageError.of(session.path, err, str(session.rrd_path(trial_id))) from None
        except RuntimeError as err:
            raise SessionStorageError(session.path, f"the trial log cannot be written ({err})") from None
        return cls(log, session.path)

    def __getattr__(self, name: str) -> Callable[..., Any]:
        method = getattr(self._log, name)

        def guarded(*args: Any, **kwargs: Any) -> Any:
            try:
                return method(*args, **kwargs)
            except OSError as err:
                raise SessionStorageError.of(self._folder, err, "the trial log") from None
            except RuntimeError as err:
                raise SessionStorageError(self._folder, f"the trial log cannot be written ({err})") from None

        return guarded
