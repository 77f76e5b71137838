"""A trial's log whose write failures stop the session, with every method's signature kept.

Rerun reports a file it cannot write (a full disk) as a ``RuntimeError`` from its writer thread;
each method of :class:`GuardedTrialLog` turns that, and an ``OSError``, into
:class:`~rtgrasp_robot.errors.SessionStorageError`, which ends the session with the command that
resumes it. The methods are :class:`~rtgrasp_robot.record.trial_log.TrialLog`'s own, wrapped one by
one with :func:`_guarded`, so a type checker sees their parameters.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Concatenate, ParamSpec, TypeVar

from rtgrasp_robot.errors import SessionStorageError
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.trial_log import TrialLog

_P = ParamSpec("_P")
_R = TypeVar("_R")


@contextmanager
def storage_errors(folder: Path, what: str) -> Iterator[None]:
    """Turn a write failure in the block into :class:`SessionStorageError` for the session ``folder``.

    Args:
        folder: The session folder.
        what: What was being written, when the error does not name it.
    """
    try:
        yield
    except OSError as err:
        raise SessionStorageError.of(folder, err, what) from None
    except RuntimeError as err:
        raise SessionStorageError(folder, f"the trial log cannot be written ({err})") from None


def _guarded(method: Callable[Concatenate[TrialLog, _P], _R]) -> Callable[Concatenate[GuardedTrialLog, _P], _R]:
    """``method`` of :class:`TrialLog`, as a method of :class:`GuardedTrialLog` that raises
    :class:`SessionStorageError` where the original failed to write."""

    @functools.wraps(method)
    def guarded(self: GuardedTrialLog, *args: _P.args, **kwargs: _P.kwargs) -> _R:
        with storage_errors(self.folder, "the trial log"):
            return method(self.log, *args, **kwargs)

    return guarded


class GuardedTrialLog:
    """A trial's :class:`TrialLog` whose write failures stop the session (see the module).

    Args:
        log: The trial's log.
        folder: The session folder, for the error's fix.
    """

    def __init__(self, log: TrialLog, folder: Path) -> None:
        self.log = log
        self.folder = folder

    @classmethod
    def open(cls, session: SessionDir, trial_id: str, live_url: str | None) -> GuardedTrialLog:
        """Start the trial's log in the session folder.

        Raises:
            SessionStorageError: The log cannot be created.
        """
        path = session.rrd_path(trial_id)
        with storage_errors(session.path, str(path)):
            log = TrialLog(path, trial_id, session.name, live_url)
        return cls(log, session.path)

    phase = _guarded(TrialLog.phase)
    attempt = _guarded(TrialLog.attempt)
    attempt_outcome = _guarded(TrialLog.attempt_outcome)
    info = _guarded(TrialLog.info)
    camera = _guarded(TrialLog.camera)
    robot = _guarded(TrialLog.robot)
    capture = _guarded(TrialLog.capture)
    prediction = _guarded(TrialLog.prediction)
    turn = _guarded(TrialLog.turn)
    predictor_text = _guarded(TrialLog.predictor_text)
    grasp = _guarded(TrialLog.grasp)
    plan = _guarded(TrialLog.plan)
    executed = _guarded(TrialLog.executed)
    object_pose = _guarded(TrialLog.object_pose)
    world_evidence = _guarded(TrialLog.world_evidence)
    outcome = _guarded(TrialLog.outcome)
    close = _guarded(TrialLog.close)
