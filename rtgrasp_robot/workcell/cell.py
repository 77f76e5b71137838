"""The built parts of a workcell, which the trial loop and the arm's readying share."""

from __future__ import annotations

from dataclasses import dataclass

from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.cameras.camera import Camera
from rtgrasp_robot.drivers.driver import Driver
from rtgrasp_robot.errors import PredictionError
from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig
from rtgrasp_robot.geometry.deprojection import DeprojectionSettings, GraspTarget, deproject_grasp
from rtgrasp_robot.planning.pick import PickSettings
from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope
from rtgrasp_robot.predictors.predictor import GraspPrediction, GraspPredictor
from rtgrasp_robot.rgbd import CropView
from rtgrasp_robot.robot.model import RobotModel
from rtgrasp_robot.sim import World
from rtgrasp_robot.workcell.build_context import safety_envelope
from rtgrasp_robot.workcell.schema import WorkcellConfig


@dataclass
class Workcell:
    """The built parts of a workcell.

    Attributes:
        predictor: The grasp predictor; ``None`` in a workcell built without one (calibration,
            which must not wait for a model to load).
    """

    config: WorkcellConfig
    calibration: Calibration
    crop: CropConfig
    robot: RobotModel
    world: World | None
    camera: Camera
    driver: Driver
    predictor: GraspPredictor | None

    def require_predictor(self) -> GraspPredictor:
        """The predictor, for the trials.

        Raises:
            PredictionError: The workcell was built without one.
        """
        if self.predictor is None:
            raise PredictionError("this workcell was built without its predictor (build_workcell(..., with_predictor=True) builds it)")
        return self.predictor

    @property
    def envelope(self) -> SafetyEnvelope:
        """The workspace bounds and table clearance."""
        return safety_envelope(self.config)

    @property
    def pick_settings(self) -> PickSettings:
        """Heights, force and speed of the pick."""
        g, m = self.config.grasp, self.config.motion
        return PickSettings(
            pregrasp_height_m=g.pregrasp_height_m,
            lift_height_m=g.lift_height_m,
            grasp_force_n=g.force_n,
            hold_s=g.hold_s,
            speed_scale=m.speed_scale,
        )

    @property
    def deprojection_settings(self) -> DeprojectionSettings:
        """The depth window, the lowest TCP height, the span of the closing axis whose highest surface
        sets the TCP height (the hand's full opening) and how far the grasp may slide along it to
        centre the fingers, from the ``grasp`` and ``table`` sections."""
        g, table_z_m = self.config.grasp, self.config.table.origin_m[2]
        return DeprojectionSettings(
            depth_window_px=g.depth_window_px,
            depth_below_top_m=g.depth_below_top_m,
            min_tcp_z_m=table_z_m + g.min_tcp_height_m,
            table_z_m=table_z_m,
            closing_span_m=FRANKA_HAND.max_width_m,
            centring_max_shift_m=g.centring_max_shift_m,
        )

    def deproject(self, prediction: GraspPrediction, crop: CropView) -> GraspTarget:
        """A predicted grasp in the robot's base frame, from the crop's depth and this cell's calibration.

        Args:
            prediction: The grasp in the crop (fractions of its width and height, the angle [rad]).
            crop: The crop it was predicted on, with its depth [m] and intrinsics.

        Returns:
            The grasp target in the base frame.

        Raises:
            NoDepthError: No valid depth around the grasp centre.
        """
        return deproject_grasp(
            prediction.x,
            prediction.y,
            prediction.theta_rad,
            crop.depth_m,
            crop.intrinsics,
            self.calibration.base_T_camera,
            self.deprojection_settings,
        )
