"""Why a trial's verdict differs between the MuJoCo world and the physics world (benchmarks/worlds.py)."""

from __future__ import annotations

import math

import pytest

from benchmarks.worlds import Cause, cause_of, differing
from rtgrasp_robot.record.outcome import GraspPose, PredictedGrasp, Reason, Status
from rtgrasp_robot.record.trial_record import TrialRecord

GRASP = PredictedGrasp(0.5, 0.5, 0.3)
POSE = GraspPose(0.5, 0.0, 0.02, 0.3)


def lifted(trial: str = "cup-1", prediction: PredictedGrasp | None = GRASP, pose: GraspPose | None = POSE) -> TrialRecord:
    return TrialRecord(trial, Status.SUCCESS, Reason.LIFTED, prediction=prediction, grasp_base=pose)


def failed(reason: Reason, trial: str = "cup-1", prediction: PredictedGrasp | None = GRASP, pose: GraspPose | None = POSE) -> TrialRecord:
    return TrialRecord(trial, Status.FAILURE, reason, prediction=prediction, grasp_base=pose)


@pytest.mark.parametrize(
    ("mujoco", "physics", "cause"),
    [
        (lifted(), failed(Reason.DRIVER_ERROR), Cause.DRIVER),
        (lifted(), failed(Reason.SLIPPED, prediction=PredictedGrasp(0.53, 0.5, 0.3)), Cause.PREDICTION),
        (lifted(), failed(Reason.MISSED, prediction=PredictedGrasp(0.5, 0.5, 0.3 + math.radians(20))), Cause.PREDICTION),
        (lifted(), failed(Reason.NO_GRASP, prediction=None, pose=None), Cause.PREDICTION),
        (lifted(), failed(Reason.SLIPPED, pose=GraspPose(0.5, 0.0, 0.03, 0.3)), Cause.PLACEMENT),
        (lifted(), failed(Reason.SLIPPED, prediction=PredictedGrasp(0.51, 0.49, 0.3 + math.pi - 0.05)), Cause.HAND),
        (failed(Reason.SLIPPED), lifted(), Cause.HAND),
    ],
    ids=["bridge-refused", "centre-moved", "angle-turned", "no-grasp", "depth-moved", "same-grasp-modulo-pi", "held-in-physics-only"],
)
def test_the_first_cause_the_journals_show_names_the_difference(mujoco: TrialRecord, physics: TrialRecord, cause: Cause) -> None:
    assert cause_of(mujoco, physics) is cause


def test_only_trials_lifted_in_one_world_only_are_listed_in_the_physics_order() -> None:
    mujoco = {"a-1": lifted("a-1"), "b-1": lifted("b-1"), "c-1": failed(Reason.MISSED, "c-1"), "d-1": lifted("d-1")}
    physics = {"c-1": lifted("c-1"), "b-1": lifted("b-1"), "a-1": failed(Reason.DRIVER_ERROR, "a-1"), "e-1": lifted("e-1")}
    assert differing(mujoco, physics) == [("c-1", Cause.HAND), ("a-1", Cause.DRIVER)]
