"""Config of the ``physics`` world (imports nothing heavy: the world loads on ``make``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.geometry.transforms import make_transform
from rtgrasp_robot.sim.world import WorldConfig

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.sim.physics.world import PhysicsWorld


@WorldConfig.register("physics")
@dataclass(frozen=True, kw_only=True)
class PhysicsWorldConfig(WorldConfig):
    """franky-sim's MuJoCo FR3 with the workcell, driven through the real bridge (``run --world physics``)."""

    settle_s: float = setting(0.4, help="longest an object is left to settle before the capture [s]", gt=0.0, le=5.0)
    start_timeout_s: float = setting(90.0, help="how long the simulator and the bridge may take to start [s]", gt=0.0, le=600.0)
    request_timeout_s: float = setting(10.0, help="how long a request to the simulator process may take [s]", gt=0.0, le=120.0)
    speed: float = setting(
        2.0,
        help="simulated seconds per wall-clock second (1: real time); the simulator runs as fast as it can up to this",
        gt=0.0,
        le=4.0,
    )

    def make(self, context: BuildContext) -> PhysicsWorld:
        """The world for this session's objects; its processes start on ``open()``."""
        from rtgrasp_robot.sim.physics.world import PhysicsWorld

        if context.robot.name != "fr3":
            raise ValueError(f"the physics world simulates an FR3 (franky-sim); set robot.model=fr3, not {context.robot.name}")
        return PhysicsWorld(
            make_transform(np.eye(3), context.table_origin_m),
            context.scene_calibration or context.calibration,
            list(context.objects),
            self,
            home_q_rad=tuple(context.home_q_rad),
            window_sizes_px=[] if context.crop is None else [(context.crop.width_px, context.crop.height_px)],
        )
