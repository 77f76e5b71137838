"""The journal line as a type: today's lines read back as records and are written back byte for byte;
older shapes still read; a line whose values do not fit is skipped with its key named.

The journals under ``tests/record/data/`` were written by ``run`` on main, before the record had a
type (named by the commit that wrote them):

- ``journal-25015a1-geometric.jsonl``: lines of ``run --objects household.yaml --predictor geometric
  --yes`` (MuJoCo world): lifted with and without a ``target_part``, ``no_grasp``, ``slipped``;
- ``journal-44c8689-attempts.jsonl``: lines of ``run --objects household.yaml --model
  models/rt-sim-tiny --attempts 3 --limit 10 --yes``: attempts, feedback and turns, and the trial a
  SIGTERM stopped (aborted, interrupted).
"""

from __future__ import annotations

import json
from pathlib import Path

import msgspec
import pytest

from rtgrasp_robot.answer.feedback import FailureKind
from rtgrasp_robot.errors import RecordContentError
from rtgrasp_robot.record.journal import Journal, decode_record, encode_line, encode_record
from rtgrasp_robot.record.outcome import GraspPose, Reason, Status
from rtgrasp_robot.record.trial_record import (
    AttemptRecord,
    HandExtent,
    PredictedGrasp,
    TrialRecord,
    TurnRole,
    record_from_mapping,
)

DATA = Path(__file__).parent / "data"
TODAYS = sorted(DATA.glob("journal-*.jsonl"))


def _lines(path: Path) -> list[bytes]:
    return path.read_bytes().splitlines(keepends=True)


@pytest.mark.parametrize("path", TODAYS, ids=[p.name for p in TODAYS])
def test_todays_lines_read_as_records_and_are_written_back_byte_for_byte(path: Path) -> None:
    readout = Journal(path).read()
    assert readout.skipped == [] and len(readout.records) == len(_lines(path))
    for line, record in zip(_lines(path), readout.records, strict=True):
        assert isinstance(record.status, Status) and isinstance(record.reason, Reason)
        assert encode_record(record) == line, "the typed record writes the line today's code wrote"


def test_todays_lines_hold_what_the_readers_take(tmp_path: Path) -> None:
    records = [r for path in TODAYS for r in Journal(path).records()]
    assert {r.reason for r in records} >= {Reason.LIFTED, Reason.NO_GRASP, Reason.SLIPPED}
    lifted = next(r for r in records if r.succeeded and r.target_part is not None)
    assert isinstance(lifted.prediction, PredictedGrasp) and isinstance(lifted.hand, HandExtent) and lifted.held_parts
    assert lifted.object_name == lifted.object and lifted.rrd_name == f"{lifted.trial}.rrd"
    no_grasp = next(r for r in records if r.reason is Reason.NO_GRASP)
    assert (no_grasp.prediction, no_grasp.grasp_base, no_grasp.gripper_width_m) == (None, None, None) and no_grasp.finished
    several = [r for r in records if r.attempts is not None]
    assert several and all(r.attempts_allowed == 3 and r.attempts_given == 3 for r in several)
    retried = next(r for r in several if len(r.attempts) > 1)
    first, last = retried.attempts[0], retried.attempts[-1]
    assert isinstance(first, AttemptRecord) and first.status is Status.FAILURE and isinstance(first.failure_kind, FailureKind)
    assert first.feedback and last.feedback is None and (last.status, last.reason) == (retried.status, retried.reason)
    assert retried.turns and retried.turns[0].role is TurnRole.USER and retried.turns[1].role is TurnRole.ASSISTANT
    assert [t.text for t in retried.turns if t.role is TurnRole.USER][1:] == [a.feedback for a in retried.attempts[:-1]]
    assert retried.first_attempt_succeeded is False
    stopped = next(r for r in records if r.status is Status.ABORTED)
    assert stopped.reason is Reason.INTERRUPTED and not stopped.finished and stopped.detail.startswith("stopped by SIGTERM")


OLDER = [
    (
        {"trial": "cup-1", "status": "success", "reason": "lifted"},
        "the fewest keys a line ever had (report's and resume's tests write them)",
    ),
    (
        {
            "trial": "cup-1",
            "object": "cup",
            "placement": 1,
            "status": "failure",
            "reason": "missed",
            "detail": "",
            "gripper_width_m": 0.0,
            "prediction": {"x": 0.5, "y": 0.5, "theta_rad": 0.1},
            "grasp_base": None,
            "durations_s": {},
            "rrd": "cup-1.rrd",
        },
        "no category, no finished_at, a prediction without its text",
    ),
    (
        {
            "trial": "cup-2",
            "status": "success",
            "reason": "lifted",
            "hand": {"max_width_m": None, "max_sink_m": 0.0},
            "held_parts": [],
            "a key of a later version": [1, 2],
        },
        "an unmeasured width, and a key this version does not know",
    ),
]


@pytest.mark.parametrize(("value", "why"), OLDER, ids=[why for _, why in OLDER])
def test_older_shapes_still_read(value: dict, why: str) -> None:
    record = decode_record(encode_line(value).rstrip(b"\n"))
    assert (record.trial, record.status, record.reason) == (value["trial"], Status(value["status"]), Reason(value["reason"]))
    assert record.object_name == "cup" and record.rrd_name == f"{value['trial']}.rrd"
    assert record.attempts_given == 1 and record.first_attempt_succeeded is record.succeeded


def _line_with(key: str, value: object) -> bytes:
    body = {
        "trial": "cup-1",
        "status": "failure",
        "reason": "slipped",
        "prediction": {"x": 0.5, "y": 0.5, "theta_rad": 0.0, "text": ""},
        "attempts_allowed": 2,
        "attempts": [{"attempt": 1, "status": "failure", "reason": "missed"}, {"attempt": 2, "status": "failure", "reason": "slipped"}],
    }
    *parents, last = key.split(".")
    node = body
    for part in parents:
        node = node[part] if not part.isdigit() else node[int(part)]  # type: ignore[index]  # dicts and lists, walked by the dotted key
    node[last] = value  # type: ignore[index]  # as above
    return encode_line(body)


@pytest.mark.parametrize(
    ("key", "value", "named", "problem"),
    [
        ("prediction.x", "a quarter", "prediction.x", "is str 'a quarter', not a number in [0, 1]"),
        ("prediction.y", 1.5, "prediction.y", "is float '1.5', not a number in [0, 1]"),
        ("prediction", [0.5, 0.5], "prediction", "is list '[0.5, 0.5]', not a mapping of x, y and theta_rad"),
        ("gripper_width_m", -0.01, "gripper_width_m", "is float '-0.01', not a width of at least 0 m"),
        ("reason", "empty_grasp", "reason", "is str 'empty_grasp', not one of"),
        ("attempts.1.reason", "dropped", "attempts[1].reason", "is str 'dropped', not one of"),
        ("attempts_allowed", 0, "attempts_allowed", "is int '0'"),
    ],
)
def test_an_intact_line_whose_values_do_not_fit_is_skipped_with_its_key_named(
    tmp_path: Path, key: str, value: object, named: str, problem: str
) -> None:
    good = encode_record(TrialRecord("cup-2", Status.SUCCESS, Reason.LIFTED))
    journal = Journal(tmp_path / "journal.jsonl")
    journal.path.write_bytes(good + _line_with(key, value) + good)
    readout = journal.read()
    assert [r.trial for r in readout.records] == ["cup-2", "cup-2"], "every record around it still counts"
    (skipped,) = readout.skipped
    assert skipped.number == 2 and skipped.content is not None
    assert (skipped.content.trial, skipped.content.key) == ("cup-1", named)
    assert skipped.content.problem.startswith(problem) and str(skipped) == f"line 2: {named} {skipped.content.problem}"
    assert readout.finished() == {"cup-2": readout.records[-1]}


def test_a_whole_line_whose_values_do_not_fit_is_kept_by_the_repair(tmp_path: Path) -> None:
    journal = Journal(tmp_path / "journal.jsonl")
    unfit = _line_with("prediction.x", 7.0)
    journal.path.write_bytes(unfit.rstrip(b"\n"))  # it only lost its line break
    journal.repair()
    journal.append(TrialRecord("cup-2", Status.SUCCESS, Reason.LIFTED))
    assert journal.path.read_bytes().startswith(unfit), "not cut off as a torn line: it is whole, and still skipped by readers"
    assert [r.trial for r in journal.records()] == ["cup-2"]


def test_a_record_is_written_with_the_keys_a_trial_reached_and_read_back_equal() -> None:
    bare = TrialRecord("cup-1", Status.FAILURE, Reason.NO_GRASP, object="cup", detail="nothing to grasp")
    written = json.loads(encode_record(bare))
    assert {"turns", "target_part", "held_parts", "hand", "attempts_allowed", "attempts"}.isdisjoint(written)
    assert written["prediction"] is None and written["gripper_width_m"] is None, "the keys every line holds are written as null"
    attempt = AttemptRecord(1, Status.FAILURE, Reason.MISSED, failure_kind=FailureKind.MISSED)
    full = msgspec.structs.replace(bare, attempts_allowed=2, attempts=(attempt,), held_parts=("handle",), target_part="handle")
    assert set(json.loads(encode_record(full))["attempts"][0]) == {
        "attempt",
        "status",
        "reason",
        "detail",
        "failure_kind",
        "prediction",
        "plan",
        "grasp_base",
        "gripper_width_m",
    }
    assert decode_record(encode_record(full).rstrip(b"\n")) == full
    assert not full.held_by_target_part() and msgspec.structs.replace(full, status=Status.SUCCESS).held_by_target_part()


def test_the_centring_shift_is_written_where_it_was_measured_and_left_out_of_older_grasps() -> None:
    slid = GraspPose(0.5, 0.0, 0.07, 0.3, centring_shift_m=-0.012)
    attempt = AttemptRecord(1, Status.FAILURE, Reason.MISSED, grasp_base=slid)
    record = TrialRecord("cup-1", Status.SUCCESS, Reason.LIFTED, grasp_base=slid, attempts_allowed=2, attempts=(attempt,))
    written = json.loads(encode_record(record))
    assert written["grasp_base"]["centring_shift_m"] == -0.012 == written["attempts"][0]["grasp_base"]["centring_shift_m"]
    assert decode_record(encode_record(record).rstrip(b"\n")) == record
    older = msgspec.structs.replace(record, grasp_base=GraspPose(0.5, 0.0, 0.07, 0.3), attempts=None, attempts_allowed=None)
    assert set(json.loads(encode_record(older))["grasp_base"]) == {"x_m", "y_m", "z_m", "yaw_rad"}
    assert decode_record(encode_record(older).rstrip(b"\n")).grasp_base.centring_shift_m is None


def test_a_value_no_line_can_hold_is_refused_when_written() -> None:
    with pytest.raises(TypeError, match="written from a TrialRecord, not a dict"):
        Journal(Path("unused.jsonl")).append({"trial": "cup-1", "status": "success", "reason": "lifted"})  # type: ignore[arg-type]  # the wrong type, on purpose
    with pytest.raises(TypeError, match="a trial record holds a object"):
        encode_record(TrialRecord("cup-1", Status.SUCCESS, Reason.LIFTED, durations_s={"plan": object()}))  # type: ignore[dict-item]  # the wrong type, on purpose


def test_the_content_error_names_the_trial_and_the_key() -> None:
    with pytest.raises(RecordContentError) as caught:
        record_from_mapping({"trial": "cup-3", "status": "success", "reason": "lifted", "prediction": {"y": 0.5, "theta_rad": 0.0}})
    assert (caught.value.trial, caught.value.key, caught.value.problem) == ("cup-3", "prediction.x", "is missing, not a number in [0, 1]")
