"""A grasping session: open or create its folder, build the workcell and run the plan's trials.

:func:`run_session` is what ``rtgrasp-robot run`` calls once its options are checked; a
script can call it too. The request says what to run, the operator answers every prompt, and
the result says how the session ended, for the caller to report.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

from rtgrasp_robot.config.loader import load_enum, to_plain
from rtgrasp_robot.config.shipped_models import workcell_model_folder
from rtgrasp_robot.errors import SessionError, UsageError
from rtgrasp_robot.objects.object_set import InstructionSource, LoadedObjects, TrialSpec, load_objects
from rtgrasp_robot.predictors.label import method_label, run_card_line
from rtgrasp_robot.record.journal import SessionDir, SessionPlan
from rtgrasp_robot.record.machine import MACHINE_KEY, machine_record
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import TrialRecord
from rtgrasp_robot.trials import loop
from rtgrasp_robot.trials.listing import all_trials
from rtgrasp_robot.trials.operator import BaseOperator, require_attended
from rtgrasp_robot.trials.signals import StopSignals, active, checkpoint
from rtgrasp_robot.workcell import build
from rtgrasp_robot.workcell.cell import Workcell
from rtgrasp_robot.workcell.schema import BUILT_IN_SOURCE, WorkcellConfig, load_workcell


class SessionEnd(StrEnum):
    """How a session ended."""

    DONE = "done"
    """Every pending trial ran (the plan may still leave trials of the object file out)."""
    DECLINED = "declined"
    """The operator did not confirm the workspace was clear; the robot did not move."""
    INTERRUPTED = "interrupted"
    """Ctrl-C or a stop signal: the arm was braked and the trial in progress recorded as aborted."""
    LOST = "lost"
    """The arm is in doubt (a lost connection, an arm that cannot go home)."""


@dataclass(frozen=True)
class NewSession:
    """A session to start.

    Attributes:
        objects_path: The object file.
        workcell_raw: The workcell's settings, before they are checked.
        workcell_source: Where they came from, for messages (a file, or :data:`BUILT_IN_SOURCE`).
        instruction_source: Where each trial's instruction comes from.
        logs_dir: Where the session's folder goes.
        limit: Plan only the first N trials of the object file.
        attempts: Grasps each trial may take (``run --attempts``; recorded, and kept on a resume).
    """

    objects_path: Path
    workcell_raw: dict[str, Any]
    workcell_source: str = BUILT_IN_SOURCE
    instruction_source: InstructionSource = InstructionSource.TASK
    logs_dir: Path = Path("logs")
    limit: int | None = None
    attempts: int = 1


@dataclass(frozen=True)
class ResumedSession:
    """A session to continue with the workcell and object file it recorded.

    Attributes:
        session_dir: The session's folder.
        objects_path: The object file, where it moved (default: the recorded path); it must not have changed.
        limit: Extend the plan to the first N trials of the object file.
    """

    session_dir: Path
    objects_path: Path | None = None
    limit: int | None = None


@dataclass(frozen=True)
class SessionResult:
    """How a session ended, and what is left of its plan.

    Attributes:
        path: The session's folder (``None``: stopped before it was created, nothing recorded).
        end: How it ended.
        planned: Trials in the plan.
        remaining: Planned trials not finished.
        object_trials: Trials the object file holds.
        summary: The success table written to ``summary.txt`` (empty when the session declined).
        chart: The chart written beside it, if any.
        interrupt: What interrupted the session (:attr:`SessionEnd.INTERRUPTED`).
        lost_detail: Why the arm is in doubt (:attr:`SessionEnd.LOST`).
    """

    path: Path | None
    end: SessionEnd
    planned: int
    remaining: int
    object_trials: int
    summary: str = ""
    chart: Path | None = None
    interrupt: KeyboardInterrupt | None = None
    lost_detail: str | None = None


@dataclass
class _Opened:
    session: SessionDir | None
    objects: LoadedObjects
    raw: dict[str, Any]
    source: str
    instruction_source: InstructionSource
    trials: list[TrialSpec]
    plan: SessionPlan
    logs_dir: Path
    attempts: int = 1


def run_session(
    request: NewSession | ResumedSession,
    operator_for: Callable[[Sequence[TrialSpec]], BaseOperator],
    *,
    review: bool = False,
    live_viewer: Callable[[], str | None] | None = None,
    say: Callable[[str], None] | None = None,
) -> SessionResult:
    """Run a session's unfinished planned trials, under :class:`StopSignals`.

    Everything is checked before the workcell is built: the object file, the workcell, the plan
    and whether the operator can answer for a real robot.

    Args:
        request: A new session or one to resume.
        operator_for: Makes the operator from every trial of the object file (a script checks
            its entries against them).
        review: Show each prediction to the operator to accept, refine or skip.
        live_viewer: Starts a live viewer and returns its URL (``None`` without one).
        say: Prints a progress line (stderr by default).

    Returns:
        How the session ended.

    Raises:
        UsageError: A real robot with nobody to answer, or a backend refusing the settings.
        SessionError: The session cannot be created or resumed.
        ConfigError: A bad object file or workcell.
    """
    tell = say or (lambda text: print(text, file=sys.stderr, flush=True))
    with _stop_signals() as stops, contextlib.ExitStack() as owned:
        made: list[SessionDir] = []
        try:
            return _start(request, operator_for, owned, stops, made, review=review, live_viewer=live_viewer, tell=tell)
        except KeyboardInterrupt as interrupt:  # before the first trial: the arm has not moved
            stops.armed = False
            kept = made[-1].path if made and made[-1].path.is_dir() else None
            return SessionResult(kept, SessionEnd.INTERRUPTED, 0, 0, 0, interrupt=interrupt)


@contextlib.contextmanager
def _stop_signals() -> Iterator[StopSignals]:
    """The installed :class:`StopSignals` (the command line installs them first), or new ones."""
    installed = active()
    if installed is not None:
        yield installed
        return
    with StopSignals() as stops:
        yield stops


def _start(
    request: NewSession | ResumedSession,
    operator_for: Callable[[Sequence[TrialSpec]], BaseOperator],
    owned: contextlib.ExitStack,
    stops: StopSignals,
    made: list[SessionDir],
    *,
    review: bool,
    live_viewer: Callable[[], str | None] | None,
    tell: Callable[[str], None],
) -> SessionResult:
    """Check and build everything, then run the trials; a stop request is raised between the steps."""
    checkpoint()
    opened = _open(request, owned, tell)
    if opened.session is not None:
        made.append(opened.session)
    checkpoint()
    operator = operator_for(opened.trials)
    config = load_workcell(opened.raw, opened.source)
    require_attended(config.driver, operator)
    checkpoint()
    try:
        cell = build.build_workcell(config, opened.source, opened.objects.objects)
    except ValueError as error:  # a backend refusing this combination of settings
        raise UsageError(str(error)) from None
    loop.check_attempts(cell, opened.attempts)
    checkpoint()
    fresh = opened.session is None
    if opened.session is None:
        session = _create(opened.logs_dir, opened, config, owned)
        made.append(session)
    else:
        session = opened.session
        if opened.plan != session.plan:
            session.save_plan(opened.plan)
    return _run_built(session, fresh, opened, config, cell, operator, stops, review=review, live_viewer=live_viewer, tell=tell)


def _open(request: NewSession | ResumedSession, owned: contextlib.ExitStack, tell: Callable[[str], None]) -> _Opened:
    """Read what the session runs; a resumed session is locked for this process."""
    if isinstance(request, NewSession):
        SessionDir.check_parent(request.logs_dir)  # before the model loads, not after
        objects = load_objects(request.objects_path)
        trials = all_trials(objects, request.instruction_source)
        plan = SessionPlan.choose([t.trial_id for t in trials], request.limit)
        return _Opened(
            None,
            objects,
            request.workcell_raw,
            request.workcell_source,
            request.instruction_source,
            trials,
            plan,
            request.logs_dir,
            request.attempts,
        )
    session = SessionDir.open(request.session_dir)
    previous_owner = owned.enter_context(session.lock())
    if previous_owner is not None:
        tell(f"note: process {previous_owner} ended without releasing {session.path}; taking the session over")
    # sessions recorded before the source was a choice gave the predictor the objects' hints
    instruction_source = load_enum(
        InstructionSource,
        session.meta.get("instruction_source", InstructionSource.OBJECT.value),
        f"{session.path}/session.json",
        "instruction_source",
    )
    objects = load_objects(request.objects_path or Path(session.meta["objects_path"]))
    if objects.sha256 != session.meta["objects_sha256"]:
        raise SessionError(f"{objects.path} has changed since the session started; resume with the same object file")
    trials = all_trials(objects, instruction_source)
    plan = resumed_plan(session, [t.trial_id for t in trials], request.limit)
    attempts = session.meta.get("attempts", 1)
    if isinstance(attempts, bool) or not isinstance(attempts, int) or attempts < 1:
        raise SessionError(
            f"{session.path}/session.json: 'attempts' must be a whole number of at least 1; this file is written by 'run' and must not be edited"
        )
    return _Opened(
        session,
        objects,
        _recorded_workcell(session.meta),
        f"{session.path}/session.json",
        instruction_source,
        trials,
        plan,
        session.path.parent,
        attempts,
    )


def _recorded_workcell(meta: dict[str, Any]) -> dict[str, Any]:
    """A session's recorded workcell; one recorded before its predictor section was (which ran
    the default of its day) gets the predictor type the session names."""
    raw = dict(meta["workcell"])
    if "predictor" not in raw and isinstance(meta.get("predictor"), str):
        raw["predictor"] = {"type": meta["predictor"]}
    return raw


def _create(logs_dir: Path, opened: _Opened, config: WorkcellConfig, owned: contextlib.ExitStack) -> SessionDir:
    """The new session's folder in ``logs_dir``, with its plan and workcell recorded, locked for this process."""
    session = SessionDir.create(
        logs_dir,
        opened.objects.path.stem,
        {
            "objects_path": str(opened.objects.path.resolve()),
            "objects_sha256": opened.objects.sha256,
            "plan": opened.plan.to_dict(),
            # the predictor's whole section, so a resume runs the same one whatever the defaults become
            "workcell": opened.raw | {"base_dir": config.base_dir, "predictor": to_plain(config.predictor)},
            "workcell_source": opened.source,
            "predictor": config.predictor.type,
            "driver": config.driver.type,
            "camera": config.camera.type,
            "instruction_source": opened.instruction_source.value,
            MACHINE_KEY: machine_record(),
        }
        | ({"attempts": opened.attempts} if opened.attempts > 1 else {}),
    )
    owned.enter_context(session.lock())
    return session


def _run_built(
    session: SessionDir,
    fresh: bool,
    opened: _Opened,
    config: WorkcellConfig,
    cell: Workcell,
    operator: BaseOperator,
    stops: StopSignals,
    *,
    review: bool,
    live_viewer: Callable[[], str | None] | None,
    tell: Callable[[str], None],
) -> SessionResult:
    """Connect the built workcell, run the pending trials and write the summary."""
    if cell.world is not None:
        cell.world.log_dir = session.path
    planned, pending = _pending(session, opened, tell)
    tell(
        f"session {session.path}  ({len(planned) - len(pending)}/{len(planned)} planned trials done; running {len(pending)}; "
        f"driver {config.driver.type}, camera {config.camera.type}, predictor {method_label(config.predictor)})"
    )
    live_url = live_viewer() if live_viewer is not None else None
    runner = loop.TrialRunner(cell, session, operator, interactive=review, live_url=live_url, attempts=opened.attempts)
    devices = contextlib.ExitStack()
    try:
        devices.enter_context(cell.world or contextlib.nullcontext())
        checkpoint()
        devices.enter_context(cell.camera)
        checkpoint()
        devices.enter_context(cell.driver)
        checkpoint()
    except BaseException:
        devices.close()
        if fresh:
            session.discard_unused()
        raise
    with devices:
        if not cell.driver.simulated and pending and not operator.confirm("The robot will move. Is the workspace clear?"):
            return SessionResult(session.path, SessionEnd.DECLINED, len(planned), len(pending), len(opened.trials))
        interrupt, lost = _run_trials(runner, len(planned), pending, stops)
    summary, chart, finished = write_summary(
        session,
        method_label(config.predictor),
        opened.objects,
        model=run_card_line(config.predictor, lambda text: workcell_model_folder(text, config.resolve)),
    )
    if interrupt is None and stops.received is not None:
        interrupt = stops.received
    end = SessionEnd.INTERRUPTED if interrupt is not None else SessionEnd.LOST if lost is not None else SessionEnd.DONE
    remaining = sum(1 for t in opened.plan.trial_ids if t not in finished)
    return SessionResult(session.path, end, len(planned), remaining, len(opened.trials), summary, chart, interrupt, lost)


def _pending(session: SessionDir, opened: _Opened, tell: Callable[[str], None]) -> tuple[list[TrialSpec], list[TrialSpec]]:
    """The planned trials, and those of them the journal has not finished; repairs a torn last line."""
    journal = session.journal
    readout = journal.read()
    for skipped in readout.skipped:
        tell(f"warning: {journal.path}: {skipped}; skipped, every other record counts")
    journal.repair()
    by_id = {t.trial_id: t for t in opened.trials}
    planned = [by_id[trial_id] for trial_id in opened.plan.trial_ids]
    done = readout.finished()
    return planned, [t for t in planned if t.trial_id not in done]


def _run_trials(
    runner: loop.TrialRunner, planned: int, pending: list[TrialSpec], stops: StopSignals
) -> tuple[KeyboardInterrupt | None, str | None]:
    """Run the pending trials on the connected workcell, with a progress bar.

    Returns:
        The interruption that stopped them (Ctrl-C or a stop signal), and why the session
        stopped when the arm is in doubt (a lost connection, an arm that cannot go home).
    """
    from tqdm import tqdm

    bar = tqdm(total=planned, initial=planned - len(pending), unit="trial", desc="trials", file=sys.stderr, dynamic_ncols=True)
    in_trial = False
    try:
        for trial in pending:  # each trial readies the arm first (trials/recovery.py)
            checkpoint()
            bar.set_postfix_str(trial.trial_id)
            in_trial = True
            outcome = runner.run(trial)
            in_trial = False
            mark = "ok " if outcome.status == Status.SUCCESS else "-- "
            bar.write(f"{mark}{trial.trial_id:<24} {outcome.status:<8} {outcome.reason}: {outcome.detail}", file=sys.stderr)
            bar.update(1)
            if outcome.reason in (Reason.CONNECTION_LOST, Reason.NOT_HOME):
                return None, outcome.detail
    except KeyboardInterrupt as interrupt:
        if not in_trial:  # between trials: the trial loop has not braked
            runner.brake()
        return interrupt, None
    finally:
        stops.armed = False  # from here on a stop signal waits for the summary
        bar.close()
    return None, None


def resumed_plan(session: SessionDir, all_ids: list[str], limit: int | None) -> SessionPlan:
    """The plan a resume runs: the recorded one, extended by ``limit``.

    Raises:
        SessionError: The plan names trials the object file lacks, ``limit`` would shrink it,
            or every planned trial is finished already.
    """
    plan = session.plan
    unknown = [t for t in plan.trial_ids if t not in set(all_ids)]
    if unknown:
        raise SessionError(f"{session.path}/session.json plans trials the object file does not hold: {', '.join(unknown[:3])}")
    if limit is not None:
        plan = plan.extended(all_ids, limit, session.path)
    finished = session.journal.read().finished()
    if all(t in finished for t in plan.trial_ids):
        more = f"; run more with --limit N (up to {len(all_ids)})" if len(plan.trial_ids) < len(all_ids) else ""
        raise SessionError(f"nothing to resume: all {len(plan.trial_ids)} planned trials of {session.path} are finished{more}")
    return plan


def write_summary(
    session: SessionDir, method: str, objects: LoadedObjects, model: str | None = None
) -> tuple[str, Path, dict[str, TrialRecord]]:
    """Write ``summary.txt`` and ``summary.png`` from the journal.

    Args:
        session: The session folder.
        method: The predictor's label (:func:`~rtgrasp_robot.predictors.label.method_label`), e.g. ``rtgrasp rt-sim-tiny``.
        objects: The object file, for the order of the rows.
        model: A line naming the model's folder and run card, put under the table (``None``: no model).

    Returns:
        The success table, the chart's path, and the journal's finished records by trial id.

    Raises:
        SessionStorageError: The files cannot be written.
    """
    from rtgrasp_robot.errors import SessionStorageError
    from rtgrasp_robot.reports.success_plot import plot_success
    from rtgrasp_robot.reports.summary import format_summary

    readout = session.journal.read()
    names = [o.name for o in objects.objects]
    summary = format_summary(method, readout.records, names, placements=5) + (f"\n\n{model}" if model else "")
    try:
        (session.path / "summary.txt").write_text(summary + "\n", encoding="utf-8")
        chart = plot_success(method, readout.records, names, session.path / "summary.png")
    except OSError as err:
        raise SessionStorageError.of(session.path, err) from None
    return summary, chart, readout.finished()
