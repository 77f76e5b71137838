"""What a backend is built from: the parts of the workcell its ``make`` may use, and no more."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig
    from rtgrasp_robot.objects.object_set import ObjectSpec
    from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope
    from rtgrasp_robot.robot.model import RobotModel
    from rtgrasp_robot.sim.world import World


@dataclass(frozen=True, kw_only=True)
class BuildContext:
    """Everything a backend may need to build itself.

    Attributes:
        resolve: Turns a path written in the workcell into a file path (relative ones resolve where
            they were written).
        robot: The kinematic model and limits of the arm.
        home_q_rad: Where the arm rests between trials, (7,) [rad].
        table_origin_m: Origin of the table frame in the base frame [m]; z is the table top.
        envelope: The workspace bounds and table clearance every plan must keep.
        calibration: The camera calibration the pipeline works with.
        world: The simulated world, when the driver acts in one; ``None`` on hardware.
        scene_calibration: In simulation, where the camera really is (its ground truth), when
            that differs from ``calibration``.
        objects: The objects the session will place (a world that compiles its scene once
            needs them all up front).
        crop: The workspace crop each trial captures, in full-image pixels, when there is one.
    """

    resolve: Callable[[str], Path]
    robot: RobotModel
    home_q_rad: tuple[float, ...]
    table_origin_m: tuple[float, float, float]
    envelope: SafetyEnvelope
    calibration: Calibration
    world: World | None = None
    scene_calibration: Calibration | None = None
    objects: tuple[ObjectSpec, ...] = ()
    crop: CropConfig | None = None
