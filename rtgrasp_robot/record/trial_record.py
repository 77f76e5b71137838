"""A journal line as a type: :class:`TrialRecord`, with the attempts, grasps and turns it holds.

The trial loop builds one record per finished or aborted trial; :mod:`rtgrasp_robot.record.journal`
writes it as one JSON line and reads it back through :func:`record_from_mapping`, and every
reader (resume, the summary, ``report``, ``reevaluate``, ``dataset from-trials``) takes the
record's fields, never the line's keys. The line's keys are the fields' names, as every journal
has written them; the keys a trial did not reach (its turns, the parts it held, its attempts) are
left out, as they always were, and read back as ``None``.

Older journals read as records too: every field but ``trial``, ``status`` and ``reason`` has a
default, for the lines written before it existed (no ``category``, no ``held_parts``, no
``attempts``), and keys this version does not know are ignored.
"""

from __future__ import annotations

import re
from enum import StrEnum
from typing import Annotated, Any

import msgspec
from msgspec import Meta, Struct

from rtgrasp_robot.answer.feedback import FailureKind
from rtgrasp_robot.errors import RecordContentError
from rtgrasp_robot.record.outcome import THETA_BOUND_RAD, GraspPose, PredictedGrasp, Reason, Status

FINISHED = (Status.SUCCESS, Status.FAILURE)
"""The statuses of a trial that is done with: a resume does not run it again."""
Width = Annotated[float, Meta(ge=0.0)]
"""A finger opening [m]; the bound also refuses NaN."""


class TurnRole(StrEnum):
    """Who said a turn of a trial's conversation; journals hold the value."""

    USER = "user"
    ASSISTANT = "assistant"


class HandExtent(Struct, frozen=True):
    """How far the simulated fingers went up to the end of the hold.

    Attributes:
        max_width_m: Widest opening [m] (``None``: not measured).
        max_sink_m: Deepest sink of a pad into the object [m].
    """

    max_width_m: float | None
    max_sink_m: float


class PlanExtent(Struct, frozen=True):
    """The checked pick of an attempt, in brief.

    Attributes:
        motion_s: Planned motion time [s].
        steps: Its steps (motions, gripper actions, waits).
    """

    motion_s: float
    steps: int


class Turn(Struct, frozen=True):
    """One turn of a trial's conversation with the predictor.

    Attributes:
        role: Who said it.
        text: What was said.
    """

    role: TurnRole
    text: str


class AttemptRecord(Struct, frozen=True):
    """One grasp of a trial of several attempts (``run --attempts``).

    Attributes:
        attempt: Which attempt, from 1.
        status: How it ended.
        reason: Why.
        detail: Why, in words.
        failure_kind: What the model was told went wrong (``None``: nothing it can be told).
        prediction: The grasp it executed, when the predictor gave one.
        plan: Its checked pick, when it got that far.
        grasp_base: Its planned grasp in the base frame, when it got that far.
        gripper_width_m: Finger width after the lift [m], when it got that far.
        held_parts: The parts a pad touched at the end of the hold, where a world tells them.
        hand: The fingers' widest opening and deepest sink, in a simulated world.
        feedback: What the model was told about it (``None``: the trial's last attempt).
    """

    attempt: Annotated[int, Meta(ge=1)]
    status: Status
    reason: Reason
    detail: str = ""
    failure_kind: FailureKind | None = None
    prediction: PredictedGrasp | None = None
    plan: PlanExtent | None = None
    grasp_base: GraspPose | None = None
    gripper_width_m: Width | None = None
    held_parts: tuple[str, ...] | None = None
    hand: HandExtent | None = None
    feedback: str | None = None


class TrialRecord(Struct, frozen=True):
    """One journal line: how a trial ended, and what it did on the way.

    Attributes:
        trial: ``<object>-<placement>``.
        status: How it ended.
        reason: Why.
        object: The object's name (``None`` in the oldest lines: see :attr:`object_name`).
        category: The object file's category of the object.
        placement: Which placement, from 1.
        detail: Why, in words.
        gripper_width_m: Finger width after the lift [m], when the trial got that far.
        prediction: The grasp executed (after any refinement; of the last attempt).
        grasp_base: The planned grasp in the base frame, when the trial got that far.
        durations_s: Time spent per stage [s].
        rrd: The trial's log file, in the session folder (``None``: see :attr:`rrd_name`).
        finished_at: When it was journaled, ISO 8601 in UTC.
        turns: The conversation, in an interactive session or one of several attempts.
        target_part: The part the object is to be held by, where the object file names one.
        held_parts: The parts a pad touched at the end of the hold, where a world tells them.
        hand: The fingers' widest opening and deepest sink, in a simulated world.
        attempts_allowed: ``run --attempts``, where it was above 1.
        attempts: Every attempt, in order, where more than one was allowed.
    """

    trial: str
    status: Status
    reason: Reason
    object: str | None = None
    category: str | None = None
    placement: int | None = None
    detail: str = ""
    gripper_width_m: Width | None = None
    prediction: PredictedGrasp | None = None
    grasp_base: GraspPose | None = None
    durations_s: dict[str, float] = {}
    rrd: str | None = None
    finished_at: str | None = None
    turns: tuple[Turn, ...] | None = None
    target_part: str | None = None
    held_parts: tuple[str, ...] | None = None
    hand: HandExtent | None = None
    attempts_allowed: Annotated[int, Meta(ge=1)] | None = None
    attempts: tuple[AttemptRecord, ...] | None = None

    @property
    def object_name(self) -> str:
        """The object's name: :attr:`object`, or the trial id's stem in lines without it."""
        return self.object or self.trial.rsplit("-", 1)[0]

    @property
    def rrd_name(self) -> str:
        """The trial's log file's name: :attr:`rrd`, or the one ``run`` gives it."""
        return self.rrd or f"{self.trial}.rrd"

    @property
    def finished(self) -> bool:
        """Whether the trial is done with (a success or a failure, not aborted)."""
        return self.status in FINISHED

    @property
    def succeeded(self) -> bool:
        """Whether the trial lifted the object."""
        return self.status is Status.SUCCESS

    @property
    def first_attempt_succeeded(self) -> bool:
        """Whether the first attempt lifted the object (a record of one attempt: its status)."""
        return self.attempts[0].status is Status.SUCCESS if self.attempts else self.succeeded

    @property
    def attempts_given(self) -> int:
        """The attempts the trial was allowed (1 where the line says none)."""
        return self.attempts_allowed or 1

    def held_by_target_part(self) -> bool:
        """Whether the trial lifted the object held by its ``target_part``."""
        return self.succeeded and self.target_part is not None and self.target_part in (self.held_parts or ())


_LEFT_OUT_WHEN_NONE = {
    TrialRecord: frozenset({"turns", "target_part", "held_parts", "hand", "attempts_allowed", "attempts"}),
    AttemptRecord: frozenset({"held_parts", "hand", "feedback"}),
    GraspPose: frozenset({"centring_shift_m"}),
}
"""The keys a line holds only where the trial reached them (every journal has left them out so)."""


def record_to_mapping(record: TrialRecord) -> dict[str, Any]:
    """The record as its journal line's JSON object (before the checksum)."""
    body = msgspec.to_builtins(record, enc_hook=_plain_number)
    for part, kind in ((body, TrialRecord), *((a, AttemptRecord) for a in body.get("attempts") or ())):
        _leave_out(part, _LEFT_OUT_WHEN_NONE[kind])
        if part.get("grasp_base"):
            _leave_out(part["grasp_base"], _LEFT_OUT_WHEN_NONE[GraspPose])
    return body


def _plain_number(value: Any) -> Any:
    """A NumPy scalar (a width, an angle) as the Python number of the same value, written alike.

    Raises:
        TypeError: ``value`` is no NumPy scalar.
    """
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"a trial record holds a {type(value).__name__}, which a journal line cannot hold")


def _leave_out(body: dict[str, Any], keys: frozenset[str]) -> None:
    for key in keys:
        if body.get(key, 0) is None:
            del body[key]


_EXPECTED = {
    "prediction": "a mapping of x, y and theta_rad",
    "prediction.x": "a number in [0, 1]",
    "prediction.y": "a number in [0, 1]",
    "prediction.theta_rad": f"a number in [{-THETA_BOUND_RAD:g}, {THETA_BOUND_RAD:g}]",
    "gripper_width_m": "a width of at least 0 m",
    "status": f"one of {', '.join(Status)}",
    "reason": f"one of {', '.join(Reason)}",
}
"""What a value must be, said for people, by its key (inside an attempt too); others say msgspec's words."""
_AT = re.compile(r"^(?P<what>.*?)(?: - at `\$(?P<path>[^`]*)`)?$")
_MISSING = re.compile(r"^Object missing required field `(?P<field>[^`]+)`$")


def record_from_mapping(value: dict[str, Any]) -> TrialRecord:
    """The record a journal line's JSON object (without its checksum) holds.

    Raises:
        RecordContentError: A value is missing or not what ``run`` writes, naming its key.
    """
    try:
        return msgspec.convert(value, TrialRecord)
    except msgspec.ValidationError as err:
        trial = value.get("trial") if isinstance(value.get("trial"), str) else None
        raise _content_error(trial, value, str(err)) from None


def _content_error(trial: str | None, value: dict[str, Any], message: str) -> RecordContentError:
    """Say msgspec's complaint about ``value`` by key: what the value is, and what it must be."""
    match = _AT.match(message)
    what, path = (match.group("what"), match.group("path") or "") if match else (message, "")
    missing = _MISSING.match(what)
    if missing:
        path = f"{path}.{missing.group('field')}"
    key = path.lstrip(".")
    found = _lookup(value, key)
    general = re.sub(r"\[\d+\]", "", key).removeprefix("attempts.")
    if general in _EXPECTED:
        return RecordContentError(trial, key, f"is {_kind(found)}, not {_EXPECTED[general]}")
    return RecordContentError(trial, key, f"is {_kind(found)}: {what[:1].lower()}{what[1:]}")


_NOTHING = object()


def _lookup(value: Any, key: str) -> Any:
    """The value at a dotted key with list indices (``attempts[0].prediction.x``), or nothing."""
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", key):
        if part.startswith("["):
            index = int(part[1:-1])
            value = value[index] if isinstance(value, list) and index < len(value) else _NOTHING
        else:
            value = value.get(part, _NOTHING) if isinstance(value, dict) else _NOTHING
        if value is _NOTHING:
            return _NOTHING
    return value


def _kind(value: Any) -> str:
    if value is _NOTHING or value is None:
        return "missing"
    return f"{type(value).__name__} {str(value)[:40]!r}"
