"""Config of the ``geometric`` predictor."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.predictors.predictor import PredictorConfig
from rtgrasp_robot.predictors.segmentation import MIN_HEIGHT_M, MIN_PIXELS

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.predictors.geometric.geometric_predictor import GeometricPredictor


@PredictorConfig.register("geometric")
@dataclass(frozen=True, kw_only=True)
class GeometricPredictorConfig(PredictorConfig):
    """Segment what stands above the table and close across its narrow axis."""

    min_height_m: float = setting(MIN_HEIGHT_M, help="pixels this far above the table belong to objects [m]", gt=0.0, le=0.05)
    top_band_m: float = setting(0.03, help="depth of the top surface below the highest point [m]", gt=0.0, le=0.3)
    gripper_opening_m: float = setting(FRANKA_HAND.max_width_m, help="largest width the gripper can close on [m]", gt=0.0, le=0.2)
    clearance_m: float = setting(0.004, help="free space wanted beside the object at full opening [m]", ge=0.0, le=0.05)
    min_pixels: int = setting(MIN_PIXELS, help="smallest object blob that counts [px]", ge=1)

    def make(self, context: BuildContext) -> GeometricPredictor:
        """Build the predictor; it uses the calibration and the table height."""
        from rtgrasp_robot.predictors.geometric.geometric_predictor import GeometricPredictor

        return GeometricPredictor(self, base_T_camera=context.calibration.base_T_camera, table_z_m=context.table_origin_m[2])
