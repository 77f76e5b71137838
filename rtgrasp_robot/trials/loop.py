"""The trial loop behind ``rtgrasp-robot run``.

For each object and placement: place the object, capture, predict, deproject, plan, execute,
judge the outcome and log it, phase by phase (:mod:`rtgrasp_robot.trials.phases`), to the trial's
``.rrd``; then journal the trial. The workcell is built by
:func:`~rtgrasp_robot.workcell.build.build_workcell`, the arm readied by
:func:`~rtgrasp_robot.trials.recovery.ready_arm`, and the plan's steps run by
:class:`~rtgrasp_robot.trials.executor.StepExecutor`.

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

import traceback
from pathlib import Path

from rtgrasp_robot.errors import ConnectionLostError, DriverError, SessionError, UsageError
from rtgrasp_robot.objects.object_set import TrialSpec
from rtgrasp_robot.predictors.predictor import RefinablePredictor
from rtgrasp_robot.record.journal import SessionDir, now_iso
from rtgrasp_robot.record.outcome import Reason, Status, TrialOutcome, feedback_for
from rtgrasp_robot.record.trial_record import TrialRecord
from rtgrasp_robot.trials.guarded_log import GuardedTrialLog
from rtgrasp_robot.trials.operator import BaseOperator
from rtgrasp_robot.trials.phases import Phases, connection_lost_detail
from rtgrasp_robot.trials.signals import checkpoint, interrupt_name
from rtgrasp_robot.trials.state import TrialRun, TrialState, hand_extent, held_parts
from rtgrasp_robot.trials.stopwatch import Stopwatch
from rtgrasp_robot.workcell.cell import Workcell

CRASH_MESSAGE_CHARS = 200


class TrialRunner:
    """Runs single trials on a connected workcell.

    Args:
        cell: The workcell, connected.
        session: The session folder.
        operator: Who places objects, confirms lifts on real hardware, gives each trial's
            instruction and, with ``interactive``, reviews each prediction.
        interactive: The operator reviews each prediction (``run --interactive``).
        live_url: Also stream each trial's log to the Rerun viewer listening there.
        attempts: Grasps a trial may take (``run --attempts``); more than one needs a predictor
            that converses and a world that judges each grasp afresh.

    Raises:
        UsageError: ``attempts`` is below 1, or above 1 with a predictor or world that cannot take it.
    """

    def __init__(
        self,
        cell: Workcell,
        session: SessionDir,
        operator: BaseOperator,
        *,
        interactive: bool = False,
        live_url: str | None = None,
        attempts: int = 1,
    ) -> None:
        check_attempts(cell, attempts)
        self.cell = cell
        self.session = session
        self.operator = operator
        self.interactive = interactive
        self.live_url = live_url
        self.attempts = attempts
        self.phases = Phases(cell, operator, interactive=interactive, attempts=attempts)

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
        run = self._start(trial)
        try:
            outcome = self._run(run)
        except KeyboardInterrupt as interrupt:
            rest = self.brake(run.state)
            self._finish(run, TrialOutcome(Status.ABORTED, Reason.INTERRUPTED, f"stopped by {interrupt_name(interrupt)}; {rest}"))
            raise
        except ConnectionLostError as err:
            outcome = TrialOutcome(Status.ABORTED, Reason.CONNECTION_LOST, connection_lost_detail(self.cell, err))
        except SessionError:
            raise
        except Exception as err:  # noqa: BLE001 - a backend's bug or a value it cannot handle: this trial fails, the session goes on
            outcome = self._crashed(run, err)
        outcome = self._world_fault(outcome)
        self._finish(run, outcome)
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

    def _start(self, trial: TrialSpec) -> TrialRun:
        """Open the trial's log and log what the trial is."""
        cell = self.cell
        log = GuardedTrialLog.open(self.session, trial.trial_id, self.live_url)
        p = trial.placement
        instruction = self.operator.instruction(trial)
        log.info(
            trial_id=trial.trial_id,
            object_name=trial.obj.name,
            category=trial.obj.category,
            placement=trial.placement_index,
            x_m=p.x,
            y_m=p.y,
            yaw_rad=p.yaw,
            instruction=instruction,
            predictor=cell.require_predictor().name,
            driver=cell.driver.name,
        )
        log.phase("started")
        if self.attempts > 1:
            log.attempt(1)
        return TrialRun(trial, log, Stopwatch(), TrialState(instruction))

    def _run(self, run: TrialRun) -> TrialOutcome:
        """The phases up to the first prediction, then attempts while they fail and feedback is left."""
        phases, state = self.phases, run.state
        for phase in (phases.prepare, phases.capture, phases.predict):
            checkpoint()
            failed = phase(run)
            if failed is not None:
                return failed
        while True:
            outcome = self._attempt(run)
            feedback = feedback_for(outcome) if state.attempt < self.attempts and state.conversation is not None else None
            if feedback is None:
                return outcome
            with run.watch.stage("log"):
                run.log.attempt_outcome(state.attempt, outcome.status, outcome.reason, outcome.detail, feedback)
            state.next_attempt(outcome, feedback)
            checkpoint()
            failed = phases.again(run, feedback)
            if failed is not None:
                return failed

    def _attempt(self, run: TrialRun) -> TrialOutcome:
        """Deproject, plan, execute and judge the current prediction."""
        phases = self.phases
        for phase in (phases.deproject, phases.plan, phases.execute):
            checkpoint()
            failed = phase(run)
            if failed is not None:
                return failed
        checkpoint()
        return phases.judge(run)

    def _crashed(self, run: TrialRun, err: Exception) -> TrialOutcome:
        """A backend raised: log its traceback and brake; the trial fails (or aborts, when the arm is lost)."""
        run.log.phase("error", "".join(traceback.format_exception(err)))
        try:
            rest = self.brake(run.state, lost_is_fatal=True)
        except ConnectionLostError as lost:
            return TrialOutcome(Status.ABORTED, Reason.CONNECTION_LOST, connection_lost_detail(self.cell, lost))
        return TrialOutcome(Status.FAILURE, Reason.BACKEND_ERROR, f"{crash_detail(err)}; {rest}")

    def _world_fault(self, outcome: TrialOutcome) -> TrialOutcome:
        """A failure that was a child of the simulated world dying is an abort (``connection_lost``)."""
        if outcome.status == Status.SUCCESS or outcome.reason == Reason.CONNECTION_LOST:
            return outcome
        fault = self.cell.world.fault() if self.cell.world is not None else None
        if fault is None:
            return outcome
        return TrialOutcome(Status.ABORTED, Reason.CONNECTION_LOST, fault, prediction=outcome.prediction, grasp_base=outcome.grasp_base)

    def _finish(self, run: TrialRun, outcome: TrialOutcome) -> None:
        """Log the outcome, close the trial's log and journal the trial."""
        log, state, trial = run.log, run.state, run.trial
        with run.watch.stage("log"):
            if (state.records or state.gripper) and not state.executed_logged:
                log.executed(state.records, state.gripper)
            if self.attempts > 1:
                log.attempt_outcome(state.attempt, outcome.status, outcome.reason, outcome.detail)
            log.outcome(
                status=outcome.status,
                reason=outcome.reason,
                detail=outcome.detail,
                gripper_width_m=outcome.gripper_width_m,
                held_parts=outcome.held_parts,
                target_part=trial.obj.target_part,
            )
            log.phase("outcome", f"{outcome.status} ({outcome.reason})")
            log.close()
        outcome.durations_s = {k: round(v, 6) for k, v in run.watch.durations.items()}
        self.session.journal.append(self._record(trial, state, outcome))

    def _record(self, trial: TrialSpec, state: TrialState, outcome: TrialOutcome) -> TrialRecord:
        """The trial's journal record."""
        several = self.attempts > 1
        return TrialRecord(
            trial=trial.trial_id,
            status=outcome.status,
            reason=outcome.reason,
            object=trial.obj.name,
            category=trial.obj.category,
            placement=trial.placement_index,
            detail=outcome.detail,
            gripper_width_m=outcome.gripper_width_m,
            prediction=outcome.prediction,
            grasp_base=outcome.grasp_base,
            durations_s=outcome.durations_s,
            rrd=self.session.rrd_path(trial.trial_id).name,
            finished_at=now_iso(),
            turns=tuple(state.turns) if state.turns is not None else None,
            target_part=trial.obj.target_part,
            held_parts=held_parts(outcome),
            hand=hand_extent(outcome),
            attempts_allowed=self.attempts if several else None,
            attempts=(*state.attempts, state.attempt_record(outcome)) if several else None,
        )


def check_attempts(cell: Workcell, attempts: int) -> None:
    """Refuse ``run --attempts`` that the workcell cannot honour.

    A grasp is tried again only in the conversation it failed in, so more than one attempt needs a
    predictor that converses (``rtgrasp``, ``rtgrasp_server``); the geometric and GR-ConvNet
    predictors would only repeat their grasp. The world must judge each grasp afresh.

    Raises:
        UsageError: One line naming what cannot take the attempts, and what to do.
    """
    if isinstance(attempts, bool) or not isinstance(attempts, int) or attempts < 1:
        raise UsageError(f"--attempts must be a whole number of at least 1, got {attempts!r}")
    if attempts == 1:
        return
    predictor = cell.predictor
    if not isinstance(predictor, RefinablePredictor):
        raise UsageError(
            f"--attempts {attempts}: the {'missing' if predictor is None else predictor.name} predictor cannot take feedback on a failed grasp (it would repeat it); "
            "use a model (--model DIR, or --model-server) or leave --attempts out"
        )
    if cell.world is not None and not cell.world.judges_attempts:
        raise UsageError(
            f"--attempts {attempts}: the {cell.world.name} world judges one grasp per placement; use --world mujoco or leave --attempts out"
        )


def crash_detail(err: BaseException) -> str:
    """A backend exception in one line: its type, where it was raised and its message's start."""
    frames = traceback.extract_tb(err.__traceback__)
    where = f" at {Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else ""
    lines = str(err).strip().splitlines()
    message = lines[0][:CRASH_MESSAGE_CHARS] if lines else "(no message)"
    return f"{type(err).__name__}{where}: {message}"
