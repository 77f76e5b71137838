"""The step executor runs every kind of step a pick plan holds (tests/trials/test_loop.py runs whole picks)."""

from __future__ import annotations

import typing

import numpy as np
import pytest

from rtgrasp_robot.planning.pick import GripperAction, GripperStep, PickPlan, Step, StepRole
from rtgrasp_robot.trials.executor import _RUNNERS, StepExecutor


def test_every_kind_of_step_has_a_runner() -> None:
    kinds = {kind for kind in typing.get_args(Step) if kind is not GripperStep} | set(GripperAction)
    assert kinds == set(_RUNNERS), "a step type or gripper action without a runner in executor._RUNNERS"


def _plan(*steps: object) -> PickPlan:
    pose = np.eye(4)
    return PickPlan(0.0, pose, pose, pose, {}, steps)  # type: ignore[arg-type]  # a step of no known kind, on purpose


def test_a_step_no_runner_knows_is_refused_by_name_before_the_arm_gets_any(kinematic_cell) -> None:
    class Dance:
        role = StepRole.HOME

    driver = kinematic_cell.driver
    with driver:
        closing = GripperStep(GripperAction.GRASP, 0.0, StepRole.GRASP, 20.0)
        width_m = driver.gripper_width_m
        executor = StepExecutor(driver, kinematic_cell.world)
        with pytest.raises(TypeError, match="no runner for .*Dance"):
            executor.run(_plan(closing, Dance()))
        assert executor.gripper == [] and driver.gripper_width_m == width_m, "the gripper step before it did not run"
        evidence = executor.run(_plan(closing))
        assert len(executor.gripper) == 1 and evidence.width_after_close_m == executor.gripper[0].width_m < width_m
        executor.run(_plan(GripperStep(GripperAction.OPEN, width_m, StepRole.HOME)))  # the shared cell's fingers open again
        assert len(executor.gripper) == 2 and driver.gripper_width_m == width_m
