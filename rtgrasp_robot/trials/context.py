"""What the parts of a workcell are built from, and what identifies a trial."""

from __future__ import annotations

import enum
import random
from dataclasses import dataclass
from typing import TYPE_CHECKING

from rtgrasp_robot.answer import instruction

if TYPE_CHECKING:
    from rtgrasp_robot.config.calibration import Calibration
    from rtgrasp_robot.config.objects import ObjectSpec, Placement
    from rtgrasp_robot.config.workcell import WorkcellConfig
    from rtgrasp_robot.robot.model import RobotModel
    from rtgrasp_robot.sim import World


@dataclass(frozen=True)
class BuildContext:
    """Everything a backend may need to build itself.

    Attributes:
        workcell: The validated workcell.
        calibration: The camera calibration it names.
        robot: The kinematic model and limits of the arm.
        world: The simulated world, when the driver acts in one; ``None`` on hardware.
        scene_calibration: In simulation, where the camera really is (its ground truth), when
            that differs from ``calibration``, the estimate the pipeline works with.
        objects: The objects the session will place (a world that compiles its scene once
            needs them all up front).
    """

    workcell: WorkcellConfig
    calibration: Calibration
    robot: RobotModel
    world: World | None
    scene_calibration: Calibration | None = None
    objects: tuple[ObjectSpec, ...] = ()


class InstructionSource(str, enum.Enum):
    """Where a trial's instruction comes from."""

    TASK = "task"
    """One of the training instruction phrasings, drawn per trial (the paper's real-world test:
    the task's instruction, no hints)."""
    OBJECT = "object"
    """The object's own ``instruction`` hint from the object file, where it has one."""


@dataclass(frozen=True)
class TrialSpec:
    """One object in one of its placements.

    Attributes:
        obj: The object.
        placement_index: 1-based placement number.
        instruction_source: Where :attr:`instruction` comes from.
    """

    obj: ObjectSpec
    placement_index: int
    instruction_source: InstructionSource = InstructionSource.TASK

    @property
    def placement(self) -> Placement:
        """The placement in the table frame."""
        return self.obj.placements[self.placement_index - 1]

    @property
    def trial_id(self) -> str:
        """``<object>-<placement>``, the stem of the trial's log file."""
        return f"{self.obj.name}-{self.placement_index}"

    @property
    def instruction(self) -> str:
        """The instruction the predictor gets: with ``TASK`` a training phrasing drawn with the
        trial's id as seed (the same on every run and resume), with ``OBJECT`` the object's hint
        (the drawn phrasing where it has none)."""
        if self.instruction_source is InstructionSource.OBJECT and self.obj.instruction:
            return self.obj.instruction
        return instruction(random.Random(f"instruction/{self.trial_id}"))

    @property
    def hint(self) -> str | None:
        """The object's instruction hint, which the operator may give as a refinement."""
        return self.obj.instruction
