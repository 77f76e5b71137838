"""Every way a trial ends, through the real trial loop: one row per outcome reason, with the status,
reason and detail the journal must record (and the trial's ``.rrd`` with it).

Each row runs one trial of ``household.yaml`` on the simulated workcell (the mock arm in the
kinematic world, or MuJoCo's where the reason is the physics' verdict) and makes it end its way
through a backend: a camera that fails or gives no depth, a predictor that answers nothing usable,
raises or is interrupted, an arm that refuses a motion or loses its link, a plan the workspace
refuses, an operator who skips the prediction or sees no lift. A reason of :class:`Reason` with no
row fails :func:`test_every_reason_the_loop_records_has_a_row`.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rtgrasp_robot.errors import (
    AnswerParseError,
    CaptureError,
    ConnectionLostError,
    DriverError,
    ModelServerError,
)
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.predictors.predictor import GraspPrediction
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.reader import read_trial_log
from rtgrasp_robot.trials.listing import all_trials
from rtgrasp_robot.trials.loop import TrialRunner
from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.workcell.build import build_workcell
from rtgrasp_robot.workcell.cell import Workcell
from rtgrasp_robot.workcell.schema import load_workcell
from tests.conftest import HOUSEHOLD

PUSH_RAD = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.17, 0.0])
"""A push on joint 6 that the mock arm holds until it is recovered (tests/trials/test_recovery.py)."""
BARE_TABLE = GraspPrediction(0.04, 0.04, 0.0, "Grasp: [x=0.040, y=0.040, theta=0.000]")
"""A grasp at the crop's corner: on the table, beside the object."""
HOLE_RADIUS_PX = 10
"""A depth hole wider than the deprojection's window (``grasp.depth_window_px``, 4 px)."""
TABLE_ERROR_M = 0.02


def _raises(error: BaseException) -> Callable[..., Any]:
    def backend(*args: Any, **kwargs: Any) -> Any:
        raise error

    return backend


def _camera_fails(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    patch.setattr(cell.camera, "capture_crop", _raises(CaptureError("no frame from the camera within 2.0 s; is it plugged in?")))


def _no_depth(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    """The camera's depth has a hole where the predictor grasps."""
    capture = cell.camera.capture_crop

    def with_hole(*args: Any) -> Any:
        crop = capture(*args)
        h, w = crop.depth_m.shape
        v, u = np.ogrid[:h, :w]
        depth_m = crop.depth_m.copy()
        depth_m[(u - BARE_TABLE.x * w) ** 2 + (v - BARE_TABLE.y * h) ** 2 <= HOLE_RADIUS_PX**2] = 0.0
        return dataclasses.replace(crop, depth_m=depth_m)

    patch.setattr(cell.camera, "capture_crop", with_hole)
    _predicts(BARE_TABLE)(cell, patch)


def _predictor_raises(error: BaseException) -> Callable[[Workcell, pytest.MonkeyPatch], None]:
    def arrange(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
        patch.setattr(cell.predictor, "predict", _raises(error))

    return arrange


def _predicts(prediction: GraspPrediction) -> Callable[[Workcell, pytest.MonkeyPatch], None]:
    def arrange(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
        patch.setattr(cell.predictor, "predict", lambda observation: prediction)

    return arrange


def _turned_across(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    """The predictor closes across the object's long axis, a quarter turn off its own grasp."""
    predict = cell.predictor.predict

    def across(observation: Any) -> GraspPrediction:
        p = predict(observation)
        theta_rad = (p.theta_rad + math.pi) % math.pi - math.pi / 2  # p's angle plus a quarter turn, in [-pi/2, pi/2)
        return GraspPrediction(p.x, p.y, theta_rad, p.text)

    patch.setattr(cell.predictor, "predict", across)


def _table_higher_than_configured(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    """The real table stands 2 cm above where the workcell says: the checked plan takes the pads into it."""
    place = cell.world.place

    def place_on_the_higher_table(*args: Any) -> None:
        place(*args)
        cell.world.model.geom_pos[cell.world._table_geom][2] += TABLE_ERROR_M

    patch.setattr(cell.world, "place", place_on_the_higher_table)


def _hidden_world(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    """The loop is not told of the world, as on hardware: an operator places and judges (see :class:`_Hands`)."""
    patch.setattr(cell, "world", None)


def _hidden_world_bare_table(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    _hidden_world(cell, patch)
    _predicts(BARE_TABLE)(cell, patch)


def _camera_far_away(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    """The calibration says the camera hangs 1 m further out than it does: the grasp lands out of reach."""
    base_T_camera = cell.calibration.base_T_camera.copy()
    base_T_camera[0, 3] += 1.0
    patch.setattr(cell, "calibration", dataclasses.replace(cell.calibration, base_T_camera=base_T_camera))


def _execute_fails(*names: str, error: Exception | None = None) -> Callable[[Workcell, pytest.MonkeyPatch], None]:
    """The arm refuses the named motions (every motion from the first named on, with ``"..."`` last)."""

    def arrange(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
        execute, failing = cell.driver.execute, list(names)
        started = []

        def refuse(trajectory: Any) -> Any:
            if trajectory.name in failing or (started and failing[-1] == "..."):
                started.append(trajectory.name)
                raise error or DriverError(f"the robot failed '{trajectory.name}': ControlException: joint_velocity_violation")
            return execute(trajectory)

        patch.setattr(cell.driver, "execute", refuse)

    return arrange


def _pushed_and_not_recoverable(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    cell.driver.deflect(PUSH_RAD)
    patch.setattr(cell.driver, "recover", _raises(DriverError("bridge error READ_ONLY: automatic error recovery is disabled")))


def _nothing(cell: Workcell, patch: pytest.MonkeyPatch) -> None:
    pass


@dataclass(frozen=True)
class Row:
    """One way a trial ends.

    Attributes:
        name: The row's test id.
        trial: The trial of ``household.yaml`` it runs.
        arrange: Makes a backend fail the trial its way.
        status: The status the journal must record.
        reason: The reason it must record.
        detail: A regular expression the whole detail must match.
        world: The simulated world (``mujoco`` for the physics' verdicts).
        workcell: Workcell keys over the defaults.
        answers: What the operator types, in order (``None``: ``--yes``).
        interactive: The operator reviews the prediction (``run --interactive``).
        hardware: The loop is not told of the world (``arrange`` hides it), as on a real robot: the
            operator places the object, by hand, in the world the mock arm acts in, and says
            whether it was lifted.
        raises: The exception the trial ends the session with.
    """

    name: str
    trial: str
    arrange: Callable[[Workcell, pytest.MonkeyPatch], None]
    status: Status
    reason: Reason
    detail: str
    world: str = "kinematic"
    workcell: dict[str, Any] = field(default_factory=dict)
    answers: tuple[str, ...] | None = None
    interactive: bool = False
    hardware: bool = False
    raises: type[BaseException] | None = None


S, F, A = Status.SUCCESS, Status.FAILURE, Status.ABORTED
NUMBER = r"-?\d+(\.\d+)?"

ROWS = [
    Row("lifted", "screwdriver-1", _nothing, S, Reason.LIFTED, rf"lifted 15\.0 cm, 15\.0 cm after the hold; fingers at {NUMBER} mm"),
    Row(
        "capture_failed",
        "screwdriver-1",
        _camera_fails,
        F,
        Reason.CAPTURE_FAILED,
        r"no frame from the camera within 2\.0 s; is it plugged in\?",
    ),
    Row(
        "no_grasp",
        "red_mug-1",
        _nothing,
        F,
        Reason.NO_GRASP,
        rf"the top surface is {NUMBER} m x {NUMBER} m; both axes exceed the usable gripper opening of 0\.076 m",
    ),
    Row(
        "unparseable",
        "screwdriver-1",
        _predictor_raises(AnswerParseError("Grasp: [x=left]", "no pose in the answer")),
        F,
        Reason.UNPARSEABLE,
        r"no pose in the answer: 'Grasp: \[x=left\]'",
    ),
    Row(
        "server_error",
        "screwdriver-1",
        _predictor_raises(ModelServerError("http://127.0.0.1:9/v1", "no answer within 30 s")),
        F,
        Reason.SERVER_ERROR,
        r"model server http://127\.0\.0\.1:9/v1: no answer within 30 s",
    ),
    Row(
        "no_depth",
        "screwdriver-1",
        _no_depth,
        F,
        Reason.NO_DEPTH,
        rf"no valid depth within 4 px of the grasp centre \({NUMBER}, {NUMBER}\)",
    ),
    Row(
        "unreachable",
        "screwdriver-1",
        _camera_far_away,
        F,
        Reason.UNREACHABLE,
        rf"pregrasp is unreachable \(out_of_reach\): best residual {NUMBER} mm, {NUMBER} deg",
    ),
    Row("plan_rejected", "screwdriver-1", _nothing, F, Reason.PLAN_REJECTED, r".*workspace.*", workcell={"workspace": {"z_m": [0.0, 0.3]}}),
    Row(
        "driver_error",
        "screwdriver-1",
        _execute_fails("start->pregrasp"),
        F,
        Reason.DRIVER_ERROR,
        r"the robot failed 'start->pregrasp': ControlException: joint_velocity_violation; recovery: .+",
    ),
    Row(
        "not_home before the trial",
        "screwdriver-1",
        _pushed_and_not_recoverable,
        A,
        Reason.NOT_HOME,
        rf"before the trial: .*joint 6 is {NUMBER} rad from home.*",
    ),
    Row(
        "not_home after a failed step",
        "screwdriver-1",
        _execute_fails("grasp->lift", "..."),
        A,
        Reason.NOT_HOME,
        rf"the robot failed 'grasp->lift': ControlException: joint_velocity_violation; then .*joint \d is {NUMBER} rad from home.*",
    ),
    Row("missed", "screwdriver-1", _predicts(BARE_TABLE), F, Reason.MISSED, rf"the fingers closed on nothing \({NUMBER} mm\)"),
    Row(
        "slipped",
        "scissors-4",
        _nothing,
        F,
        Reason.SLIPPED,
        rf"the fingers closed at {NUMBER} mm but the object was {NUMBER} cm up after the lift and {NUMBER} cm after the hold \(needs 5\.0 cm\)",
        world="mujoco",
    ),
    Row(
        "collision",
        "screwdriver-1",
        _table_higher_than_configured,
        F,
        Reason.COLLISION,
        rf"the hand hit the table \(pad_(left|right)/table at t={NUMBER} s\); lift {NUMBER} cm",
        world="mujoco",
    ),
    Row(
        "impossible_grasp",
        "toothpaste_box-1",
        _turned_across,
        F,
        Reason.IMPOSSIBLE_GRASP,
        rf"the fingers closed only to {NUMBER} mm of the 80 mm opening: the object filled it, so the hand could not have come down "
        rf"around it; lift {NUMBER} cm",
        world="mujoco",
    ),
    Row(
        "lifted on hardware",
        "screwdriver-1",
        _hidden_world,
        S,
        Reason.LIFTED,
        rf"held at {NUMBER} mm after the lift",
        answers=("y",),
        hardware=True,
    ),
    Row(
        "operator_rejected",
        "screwdriver-1",
        _hidden_world,
        F,
        Reason.OPERATOR_REJECTED,
        r"the operator saw no lift",
        answers=("n",),
        hardware=True,
    ),
    Row(
        "missed on hardware",
        "screwdriver-1",
        _hidden_world_bare_table,
        F,
        Reason.MISSED,
        rf"gripper width after the lift is {NUMBER} mm: nothing between the fingers",
        answers=(),
        hardware=True,
    ),
    Row("skipped", "screwdriver-1", _nothing, F, Reason.SKIPPED, r"the operator skipped the trial", answers=("s",), interactive=True),
    Row(
        "interrupted",
        "screwdriver-1",
        _predictor_raises(KeyboardInterrupt()),
        A,
        Reason.INTERRUPTED,
        r"stopped by Ctrl-C; the robot was brought to rest",
        raises=KeyboardInterrupt,
    ),
    Row(
        "connection_lost",
        "screwdriver-1",
        _execute_fails("pregrasp->grasp", error=ConnectionLostError("the arm stopped answering")),
        A,
        Reason.CONNECTION_LOST,
        r"the arm stopped answering",
    ),
    Row(
        "backend_error",
        "screwdriver-1",
        _predictor_raises(ValueError("the model's tensor has the wrong shape")),
        F,
        Reason.BACKEND_ERROR,
        r"ValueError at test_loop\.py:\d+: the model's tensor has the wrong shape; the robot was brought to rest",
    ),
]


@pytest.fixture(scope="module")
def trials() -> dict[str, Any]:
    return {t.trial_id: t for t in all_trials(load_objects(HOUSEHOLD))}


class _Hands(Operator):
    """An operator at a robot whose world the loop does not see: places each object, by hand, where
    its trial says, in the world the mock arm acts in; answers the rest from ``answers``."""

    def __init__(self, cell: Workcell, answers: tuple[str, ...]) -> None:
        typed = iter(answers)
        super().__init__(assume_yes=False, ask=lambda prompt: next(typed), say=lambda text: None)
        self.cell = cell
        self.world = cell.world

    def place(self, trial: Any) -> None:
        driver = self.cell.driver
        self.world.place(trial.obj, trial.placement, self.cell.robot.fk(driver.q_rad), driver.gripper_width_m)


def _operator(row: Row, cell: Workcell) -> Operator:
    if row.hardware:
        return _Hands(cell, row.answers or ())
    if row.answers is None:
        return Operator(assume_yes=True, say=lambda text: None)
    typed = iter(row.answers)
    return Operator(assume_yes=False, ask=lambda prompt: next(typed), say=lambda text: None)


@pytest.mark.parametrize("row", ROWS, ids=[r.name for r in ROWS])
def test_each_way_a_trial_ends_is_journaled_with_its_status_reason_and_detail(
    row: Row, trials: dict[str, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    raw = {"driver": {"world": {"type": row.world}}, "predictor": {"type": "geometric"}, **row.workcell}
    cell = build_workcell(load_workcell(raw, "<test>"), "<test>")
    session = SessionDir.create(tmp_path, "loop", {"workcell": {}})
    trial = trials[row.trial]
    with cell.camera, cell.driver:
        operator = _operator(row, cell)
        row.arrange(cell, monkeypatch)
        runner = TrialRunner(cell, session, operator, interactive=row.interactive)
        if row.raises is not None:
            with pytest.raises(row.raises):
                runner.run(trial)
            outcome = None
        else:
            outcome = runner.run(trial)
    (record,) = session.journal.records()
    assert (record.trial, record.status, record.reason) == (row.trial, row.status, row.reason), record.detail
    assert re.fullmatch(row.detail, record.detail), record.detail
    if outcome is not None:
        assert (outcome.status, outcome.reason, outcome.detail) == (record.status, record.reason, record.detail)
    logged = read_trial_log(session.path / record.rrd_name).summary()
    assert (logged["status"], logged["reason"], logged["detail"]) == (record.status, record.reason, record.detail), "the .rrd agrees"


def test_every_reason_the_loop_records_has_a_row() -> None:
    assert {row.reason for row in ROWS} == set(Reason)
