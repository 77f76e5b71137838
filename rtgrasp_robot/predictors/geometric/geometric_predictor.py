"""A classical top-down grasp baseline that needs no weights.

From the depth crop and the table plane it segments the object, takes the principal axes of
its top surface in the base frame, and grasps at the centroid across the narrow axis; if that
axis is wider than the gripper can take, it tries the other one.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.answer import Pose, format_answer
from rtgrasp_robot.errors import NoGraspError
from rtgrasp_robot.geometry.deprojection import project_to_crop
from rtgrasp_robot.geometry.transforms import invert, wrap_half_pi
from rtgrasp_robot.predictors.geometric.config_geometric import GeometricPredictorConfig
from rtgrasp_robot.predictors.predictor import GraspPrediction, GraspPredictor, Observation
from rtgrasp_robot.predictors.segmentation import largest_blob


class GeometricPredictor(GraspPredictor):
    """Principal-axis grasps on the segmented top surface.

    Args:
        config: Thresholds.
        base_T_camera: Camera pose in the base frame.
        table_z_m: Height of the table top in the base frame [m].
    """

    name = "geometric"
    needs_depth = True

    def __init__(self, config: GeometricPredictorConfig, *, base_T_camera: NDArray, table_z_m: float) -> None:
        self.config = config
        self.base_T_camera = np.asarray(base_T_camera, dtype=float)
        self.camera_T_base = invert(self.base_T_camera)
        self.table_z_m = table_z_m

    def predict(self, observation: Observation) -> GraspPrediction:
        """Predict a grasp from the depth crop.

        Raises:
            NoGraspError: Nothing stands on the table, or the object is too wide both ways.
        """
        cfg = self.config
        crop = observation.crop
        found = largest_blob(crop, self.base_T_camera, self.table_z_m, min_height_m=cfg.min_height_m, min_pixels=cfg.min_pixels)
        points_base, height = found.points_base, found.height_m
        top_h = float(height[found.mask].max())
        top = found.mask & (height >= top_h - cfg.top_band_m)
        xy = points_base[top][:, :2]
        centre_xy = xy.mean(axis=0)
        _, eigvecs = np.linalg.eigh(np.cov((xy - centre_xy).T))
        minor, major = eigvecs[:, 0], eigvecs[:, 1]
        extent = {name: float(np.ptp((xy - centre_xy) @ axis)) for name, axis in (("minor", minor), ("major", major))}
        usable = cfg.gripper_opening_m - cfg.clearance_m
        if extent["minor"] <= usable:
            closing, chosen = minor, "narrow"
        elif extent["major"] <= usable:
            closing, chosen = major, "long"
        else:
            raise NoGraspError(
                f"the top surface is {extent['minor']:.3f} m x {extent['major']:.3f} m; both axes exceed "
                f"the usable gripper opening of {usable:.3f} m"
            )
        centre_base = np.array([centre_xy[0], centre_xy[1], self.table_z_m + top_h])
        u0, v0 = project_to_crop(self.camera_T_base, crop.intrinsics, centre_base)
        u1, v1 = project_to_crop(self.camera_T_base, crop.intrinsics, centre_base + 0.02 * np.append(closing, 0.0))
        theta = wrap_half_pi(math.atan2(-(v1 - v0), u1 - u0))
        h, w = crop.depth_m.shape
        x = min(max(u0 / w, 0.0), 1.0)
        y = min(max(v0 / h, 0.0), 1.0)
        reasoning = (
            f"The object's top surface is {extent['minor'] * 100:.1f} cm x {extent['major'] * 100:.1f} cm and "
            f"stands {top_h * 100:.1f} cm above the table. Strategy: close across its {chosen} axis at the "
            f"centroid of the top surface."
        )
        text = format_answer(reasoning, Pose(x, y, theta))
        return GraspPrediction(x=x, y=y, theta_rad=theta, text=text)
