"""The step executor: runs a checked pick's steps (:mod:`rtgrasp_robot.planning.pick`) on the arm.

Each kind of step has its runner in :data:`_RUNNERS`, keyed by the step's type (a gripper step by
its action); what the steps showed (finger widths, the object's lift, the fingers' hold) goes into
the :class:`Evidence` the outcome is judged on.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rtgrasp_robot.drivers.driver import Driver, ExecutionRecord, GripperEvent
from rtgrasp_robot.planning.pick import GripperAction, GripperStep, MoveStep, PickPlan, StepRole, WaitStep
from rtgrasp_robot.sim.world import GraspSnapshot, World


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
class StepExecutor:
    """Runs steps on one arm, in the world it acts in, keeping what they did.

    Args:
        driver: The connected arm.
        world: The simulated world (``None`` on hardware).
        records: Receives each motion's execution record.
        gripper: Receives each gripper action's event.
    """

    driver: Driver
    world: World | None
    records: list[ExecutionRecord] = field(default_factory=list)
    gripper: list[GripperEvent] = field(default_factory=list)

    def run(self, plan: PickPlan) -> Evidence:
        """Run the plan's steps in order; returns the widths and lifts the outcome is judged on.

        Raises:
            TypeError: A step no runner knows, before the arm gets any.
            DriverError: The arm refused a step.
            ConnectionLostError: The arm stopped answering.
        """
        evidence = Evidence()
        runners = [_runner(step) for step in plan.steps]
        for runner, step in zip(runners, plan.steps, strict=True):
            runner(self, step, evidence)
        return evidence

    def _move(self, step: MoveStep, evidence: Evidence) -> None:
        self.records.append(self.driver.execute(step.trajectory))
        if step.role is StepRole.LIFT:
            evidence.width_after_lift_m = self.driver.gripper_width_m
            evidence.lift_at_end_m = self._lift_m()

    def _wait(self, step: WaitStep, evidence: Evidence) -> None:
        self.driver.wait(step.duration_s)
        evidence.lift_after_hold_m = self._lift_m()
        if self.world is not None:
            evidence.grasp = self.world.grasp_snapshot()

    def _grasp(self, step: GripperStep, evidence: Evidence) -> None:
        self.gripper.append(self.driver.gripper_grasp(step.width_m, step.force_n))
        evidence.width_after_close_m = self.gripper[-1].width_m

    def _open(self, step: GripperStep, evidence: Evidence) -> None:
        self.gripper.append(self.driver.gripper_move(step.width_m))

    def _lift_m(self) -> float:
        """The object's height above its rest [m]; NaN without a world, or when it cannot tell."""
        value = self.world.object_lift_m() if self.world is not None else None
        return math.nan if value is None else value


_Runner = Callable[[StepExecutor, Any, Evidence], None]

_RUNNERS: dict[type | GripperAction, _Runner] = {
    MoveStep: StepExecutor._move,
    WaitStep: StepExecutor._wait,
    GripperAction.GRASP: StepExecutor._grasp,
    GripperAction.OPEN: StepExecutor._open,
}
"""Each kind of step's runner: by type, and a gripper step by its action."""


def _runner(step: object) -> _Runner:
    """The runner of ``step``'s kind.

    Raises:
        TypeError: No runner knows the step (a step type added to the plan without one here).
    """
    key = step.action if isinstance(step, GripperStep) else type(step)
    try:
        return _RUNNERS[key]
    except KeyError:
        raise TypeError(f"the step executor has no runner for {key!r}; add one to _RUNNERS") from None
