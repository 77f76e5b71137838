"""What a workcell hands its backends: the :class:`BuildContext` cut from a whole :class:`WorkcellConfig`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from rtgrasp_robot.backend_context import BuildContext
from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig
    from rtgrasp_robot.objects.object_set import ObjectSpec
    from rtgrasp_robot.robot.model import RobotModel
    from rtgrasp_robot.sim.world import World
    from rtgrasp_robot.workcell.schema import WorkcellConfig


def safety_envelope(config: WorkcellConfig) -> SafetyEnvelope:
    """The envelope a workcell's ``workspace`` and ``table`` sections describe."""
    ws, table = config.workspace, config.table
    return SafetyEnvelope(
        x_m=(ws.x_m[0], ws.x_m[1]),
        y_m=(ws.y_m[0], ws.y_m[1]),
        z_m=(ws.z_m[0], ws.z_m[1]),
        table_z_m=table.origin_m[2],
        table_clearance_m=ws.table_clearance_m,
        table_center_xy_m=(table.origin_m[0], table.origin_m[1]),
        table_size_xy_m=(table.size_m[0], table.size_m[1]),
        collision_margin_m=ws.collision_margin_m,
    )


def build_context(
    config: WorkcellConfig,
    calibration: Calibration,
    robot: RobotModel,
    *,
    world: World | None = None,
    scene_calibration: Calibration | None = None,
    objects: Sequence[ObjectSpec] = (),
    crop: CropConfig | None = None,
) -> BuildContext:
    """The context the workcell's backends are built from.

    Args:
        config: The workcell.
        calibration: The camera calibration it names.
        robot: The arm's model.
        world: The simulated world, once built; ``None`` on hardware or before it exists.
        scene_calibration: Where a simulated camera really is, when that differs from ``calibration``.
        objects: The objects the session will place.
        crop: The workspace crop each trial captures, when there is one.
    """
    return BuildContext(
        resolve=config.resolve,
        robot=robot,
        home_q_rad=tuple(config.robot.home_q_rad),
        table_origin_m=(config.table.origin_m[0], config.table.origin_m[1], config.table.origin_m[2]),
        envelope=safety_envelope(config),
        calibration=calibration,
        world=world,
        scene_calibration=scene_calibration,
        objects=tuple(objects),
        crop=crop,
    )
