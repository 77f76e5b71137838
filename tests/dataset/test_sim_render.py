"""``dataset sim`` images are what ``run`` feeds the model, and their rectangles deproject to the grasp."""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np
import pytest

from rtgrasp_robot.dataset.augment import CROP_PX, affine
from rtgrasp_robot.dataset.cornell import IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX
from rtgrasp_robot.dataset.sim_catalogue import make_object
from rtgrasp_robot.dataset.sim_grasps import OPENING_M, GraspChecker, grasp_rect
from rtgrasp_robot.dataset.sim_render import SceneRenderer, image_window, table_depth_m
from rtgrasp_robot.geometry.deprojection import DeprojectionSettings, deproject_grasp
from rtgrasp_robot.geometry.transforms import invert, make_transform, wrap_half_pi
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.rgbd import crop_frame
from tests.conftest import HOUSEHOLD, place

LEVELS = 12
"""Colour difference allowed at a pixel: silhouettes rasterise a little differently in a smaller viewport."""


@pytest.fixture(scope="module")
def renderer(sim_cell):
    window = image_window(sim_cell.calibration, sim_cell.crop)
    home = sim_cell.robot.fk(np.array(sim_cell.config.robot.home_q_rad))
    scene = SceneRenderer(window.calibration, make_transform(np.eye(3), sim_cell.config.table.origin_m), home)
    yield window, scene
    scene.close()


def centre_crop(image: np.ndarray) -> np.ndarray:
    """``dataset build``'s crop without rotation, zoom or shift."""
    m = affine(0.0, 1.0, (0.0, 0.0), (IMAGE_WIDTH_PX, IMAGE_HEIGHT_PX))
    return cv2.warpAffine(image, m, (CROP_PX, CROP_PX), flags=cv2.INTER_LINEAR)


def test_the_window_is_centred_on_the_workcell_crop(sim_cell, renderer) -> None:
    window, _ = renderer
    crop = sim_cell.crop
    assert (window.u0_px + IMAGE_WIDTH_PX // 2, window.v0_px + IMAGE_HEIGHT_PX // 2) == (
        crop.u0_px + crop.width_px // 2,
        crop.v0_px + crop.height_px // 2,
    )
    k, full = window.calibration.intrinsics, sim_cell.calibration.intrinsics
    assert (k.width_px, k.height_px, k.fx_px) == (IMAGE_WIDTH_PX, IMAGE_HEIGHT_PX, full.fx_px)


@pytest.mark.parametrize("name", ["red_mug", "screwdriver", "small_bowl", "water_bottle"])
def test_the_unaugmented_centre_crop_is_the_crop_run_sees(sim_cell, renderer, name: str) -> None:
    _window, scene = renderer
    obj = next(o for o in load_objects(HOUSEHOLD).objects if o.name == name)
    placement = obj.placements[3]
    place(sim_cell, obj, placement)
    seen = crop_frame(sim_cell.world.render(sim_cell.calibration), sim_cell.crop, sim_cell.calibration.intrinsics)
    scene.load(obj)
    frame, _ = scene.render(placement)
    colour = centre_crop(frame.color_rgb).astype(int) - seen.color_rgb.astype(int)
    depth = centre_crop(frame.depth_m) - seen.depth_m
    assert np.mean(np.abs(colour).max(axis=2) <= LEVELS) > 0.995
    assert np.abs(colour).mean() < 0.5
    assert np.mean(np.abs(depth) <= 0.002) > 0.995, "the object settles a fraction of a millimetre in the session's world"


def test_the_table_depth_is_the_rendered_empty_table(sim_cell, renderer) -> None:
    window, scene = renderer
    obj = load_objects(HOUSEHOLD).objects[0]
    scene.load(obj)
    frame, _ = scene.render(obj.placements[0])
    table = table_depth_m(window.calibration, 0.0)
    far_corner = (slice(0, 60), slice(580, 640))
    np.testing.assert_allclose(frame.depth_m[far_corner], table[far_corner], atol=0.0006)


def deprojected(window, scene, obj, g, placement):
    """Render ``obj`` at ``placement``, draw ``g``'s rectangle and deproject it as ``run`` would."""
    scene.load(obj)
    frame, base_T_object = scene.render(placement)
    k = window.calibration.intrinsics
    rect = grasp_rect(g, base_T_object, invert(window.calibration.base_T_camera), k)
    target = deproject_grasp(
        rect.x / k.width_px,
        rect.y / k.height_px,
        rect.theta_rad,
        frame.depth_m,
        k,
        window.calibration.base_T_camera,
        DeprojectionSettings(depth_below_top_m=0.035, min_tcp_z_m=0.012, table_z_m=0.0, closing_span_m=OPENING_M),
    )
    return target, base_T_object, rect


@pytest.mark.parametrize(
    "name, centre, yaw",
    [("red_mug", (0.049, 0.0), math.pi / 2), ("soda_can", (0.0, 0.0), 0.7), ("wooden_spatula", (-0.06, 0.0), math.pi / 2)],
)
def test_a_rectangle_deprojects_to_its_grasp_as_run_would(sim_cell, renderer, name, centre, yaw) -> None:
    window, scene = renderer
    obj = next(o for o in load_objects(HOUSEHOLD).objects if o.name == name)
    g = GraspChecker(obj).check(centre, yaw)
    assert g.valid
    target, base_T_object, rect = deprojected(window, scene, obj, g, obj.placements[1])
    expected = base_T_object @ np.array([*centre, g.top_z_m, 1.0])
    np.testing.assert_allclose(target.base_T_grasp[:2, 3], expected[:2], atol=0.003)
    assert target.base_T_grasp[2, 3] == pytest.approx(g.tcp_z_m, abs=0.003)
    yaw_base = yaw + obj.placements[1].yaw
    assert abs(wrap_half_pi(target.yaw_rad - yaw_base)) < math.radians(2)
    pad_px = rect.h
    assert 10.0 < pad_px < 16.0, "an 18 mm pad is 12-13 px on the table"


def test_a_grasp_at_a_bowls_inner_rim_closes_on_the_rim_in_the_labels_and_in_run(sim_cell, renderer) -> None:
    window, scene = renderer
    bowl = make_object("bowl", "bowl_test", np.random.default_rng(5)).spec
    bowl = dataclasses.replace(bowl, placements=load_objects(HOUSEHOLD).objects[0].placements)
    rim = bowl.shape[0]
    rim_top_m = rim.pos[2] + rim.height / 2
    g = GraspChecker(bowl).check((rim.inner_radius_m + 0.001, 0.0), 0.0)
    assert g.valid, "one pad inside the wall, one outside, at the rim's height"
    assert g.tcp_z_m == pytest.approx(max(rim_top_m - 0.035, rim_top_m / 2))
    target, _, _ = deprojected(window, scene, bowl, g, bowl.placements[1])
    assert target.closing_top_z_m == pytest.approx(rim_top_m, abs=0.003)
    assert target.base_T_grasp[2, 3] == pytest.approx(g.tcp_z_m, abs=0.003)
