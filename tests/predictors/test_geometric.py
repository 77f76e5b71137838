"""The geometric baseline closes across the narrow axis, tries the long one, or says no_grasp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.errors import NoGraspError
from rtgrasp_robot.geometry.deprojection import deproject_grasp
from rtgrasp_robot.geometry.transforms import wrap_half_pi
from rtgrasp_robot.objects.object_set import BoxPart, ObjectSpec, Placement
from rtgrasp_robot.predictors.predictor import GraspPrediction, Observation
from rtgrasp_robot.rgbd import crop_frame
from tests.conftest import five_placements, place


def box(size: tuple[float, float, float], yaw: float, x: float = 0.03, y: float = -0.05) -> tuple[ObjectSpec, Placement]:
    placement = Placement(x=x, y=y, yaw=yaw)
    obj = ObjectSpec(
        name="box",
        category="box",
        mass_kg=0.1,
        rgba=(0.2, 0.4, 0.9, 1.0),
        shape=(BoxPart(pos=(0.0, 0.0, size[2] / 2), size=size),),
        placements=five_placements(placement),
    )
    return obj, placement


def predict(cell, obj, placement) -> tuple[GraspPrediction, object]:
    place(cell, obj, placement)
    with cell.camera as camera:
        crop = crop_frame(camera.capture(), cell.config.camera.crop, cell.calibration.intrinsics)
    return cell.predictor.predict(Observation(crop, "grasp it")), crop


@pytest.mark.parametrize("yaw", [0.0, 0.7, -1.2, 2.5])
def test_it_closes_across_the_narrow_axis_at_the_centre(kinematic_cell, yaw: float) -> None:
    obj, placement = box((0.16, 0.04, 0.05), yaw)
    prediction, crop = predict(kinematic_cell, obj, placement)
    target = deproject_grasp(
        prediction.x, prediction.y, prediction.theta_rad, crop.depth_m, crop.intrinsics, kinematic_cell.calibration.base_T_camera
    )
    centre = np.array(kinematic_cell.config.table.origin_m[:2]) + [placement.x, placement.y]
    np.testing.assert_allclose(target.surface_point_base_m[:2], centre, atol=0.006)
    assert target.surface_point_base_m[2] == pytest.approx(0.05, abs=0.003)
    narrow_axis_yaw = yaw + math.pi / 2
    assert abs(math.degrees(wrap_half_pi(target.yaw_rad - narrow_axis_yaw))) < 3.0
    assert "narrow" in prediction.text


def test_when_the_narrow_axis_is_too_wide_it_tries_the_other(kinematic_cell) -> None:
    # A cross: a 7.2 x 3 cm bar along x and a thin 8.5 cm bar along y. The thin bar adds little
    # variance, so y stays the minor principal axis, yet its extent is 8.5 cm; along x, 7.2 cm.
    placement = Placement(x=0.02, y=0.0, yaw=0.3)
    obj = ObjectSpec(
        name="t_piece",
        category="toy",
        mass_kg=0.1,
        rgba=(0.2, 0.8, 0.2, 1.0),
        shape=(
            BoxPart(pos=(0.0, 0.0, 0.02), size=(0.072, 0.03, 0.04)),
            BoxPart(pos=(0.0, 0.0, 0.02), size=(0.006, 0.085, 0.04)),
        ),
        placements=five_placements(placement),
    )
    prediction, crop = predict(kinematic_cell, obj, placement)
    target = deproject_grasp(
        prediction.x, prediction.y, prediction.theta_rad, crop.depth_m, crop.intrinsics, kinematic_cell.calibration.base_T_camera
    )
    assert abs(math.degrees(wrap_half_pi(target.yaw_rad - 0.3))) < 5.0
    assert "long" in prediction.text


def test_too_wide_both_ways_is_no_grasp(kinematic_cell) -> None:
    obj, placement = box((0.12, 0.10, 0.04), 0.0)
    with pytest.raises(NoGraspError, match="exceed"):
        predict(kinematic_cell, obj, placement)


def test_an_empty_table_is_no_grasp(kinematic_cell) -> None:
    place(kinematic_cell, *box((0.02, 0.02, 0.01), 0.0, x=0.3, y=0.3))  # far outside the crop
    with kinematic_cell.camera as camera:
        crop = crop_frame(camera.capture(), kinematic_cell.config.camera.crop, kinematic_cell.calibration.intrinsics)
    with pytest.raises(NoGraspError, match="nothing"):
        kinematic_cell.predictor.predict(Observation(crop, "grasp it"))


def test_predictions_are_validated() -> None:
    with pytest.raises(ValueError, match="normalised"):
        GraspPrediction(x=1.2, y=0.5, theta_rad=0.0)
    with pytest.raises(ValueError, match="theta"):
        GraspPrediction(x=0.5, y=0.5, theta_rad=2.0)


@pytest.mark.parametrize("name", ["toothpaste_box", "screwdriver", "marker", "glasses_case", "remote_control"])
def test_on_mujoco_renders_it_grasps_inside_the_silhouette_across_the_narrow_axis(sim_cell, name: str) -> None:
    from rtgrasp_robot.geometry.deprojection import crop_points_camera
    from rtgrasp_robot.geometry.transforms import transform_points
    from rtgrasp_robot.objects.object_set import load_objects
    from tests.conftest import HOUSEHOLD

    obj = next(o for o in load_objects(HOUSEHOLD).objects if o.name == name)
    for placement in obj.placements[:3]:
        prediction, crop = predict(sim_cell, obj, placement)
        height = transform_points(sim_cell.calibration.base_T_camera, crop_points_camera(crop.depth_m, crop.intrinsics))[..., 2]
        silhouette = (crop.depth_m > 0) & (height > 0.005)
        h, w = crop.depth_m.shape
        assert silhouette[int(prediction.y * h), int(prediction.x * w)], f"{name} {placement}"
        target = deproject_grasp(
            prediction.x, prediction.y, prediction.theta_rad, crop.depth_m, crop.intrinsics, sim_cell.calibration.base_T_camera
        )
        across = placement.yaw + math.pi / 2
        assert abs(math.degrees(wrap_half_pi(target.yaw_rad - across))) < 10.0, f"{name} {placement}"
