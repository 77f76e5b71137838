"""Deprojection: crop grasp -> base-frame TCP pose, and its exact inverse."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rtgrasp_robot.errors import NoDepthError
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.geometry.deprojection import (
    DeprojectionSettings,
    deproject_grasp,
    project_to_crop,
    robust_depth_m,
    robust_depths_m,
)
from rtgrasp_robot.geometry.transforms import invert, transform_points, wrap_half_pi

POSITION_ATOL_M = 0.001
YAW_ATOL_DEG = 0.5

BASE_T_CAMERA = np.array(
    [
        [0.0, -0.959365502, -0.282166324, 0.75],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 0.282166324, -0.959365502, 0.85],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
FULL = Intrinsics(width_px=1280, height_px=720, fx_px=607.5, fy_px=607.5, cx_px=639.5, cy_px=365.5)
CROP = FULL.cropped(440, 165, 400, 400)


def plane_depth(height_m: float) -> np.ndarray:
    """z-depth image of the horizontal plane z = height_m seen through the crop."""
    camera_T_base = invert(BASE_T_CAMERA)
    normal_c = camera_T_base[:3, :3] @ np.array([0.0, 0.0, 1.0])
    point_c = transform_points(camera_T_base, [0.0, 0.0, height_m])
    u, v = np.meshgrid(np.arange(400.0), np.arange(400.0))
    rays = np.stack([(u - CROP.cx_px) / CROP.fx_px, (v - CROP.cy_px) / CROP.fy_px, np.ones_like(u)], axis=-1)
    return (normal_c @ point_c / (rays @ normal_c)).astype(np.float64)


def yaw_difference_deg(a: float, b: float) -> float:
    """Difference of two closing-axis yaws, which are equal modulo pi [deg]."""
    return abs(math.degrees(wrap_half_pi(a - b)))


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(0.35, 0.65),
    y=st.floats(-0.2, 0.2),
    z=st.floats(0.0, 0.25),
    yaw=st.floats(-math.pi, math.pi),
)
def test_projected_grasps_deproject_back(x: float, y: float, z: float, yaw: float) -> None:
    camera_T_base = invert(BASE_T_CAMERA)
    point = np.array([x, y, z])
    axis = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    u0, v0 = project_to_crop(camera_T_base, CROP, point)
    u1, v1 = project_to_crop(camera_T_base, CROP, point + 0.02 * axis)
    theta = wrap_half_pi(math.atan2(-(v1 - v0), u1 - u0))

    target = deproject_grasp(u0 / 400, v0 / 400, theta, plane_depth(z), CROP, BASE_T_CAMERA)

    np.testing.assert_allclose(target.base_T_grasp[:3, 3], point, atol=POSITION_ATOL_M)
    assert yaw_difference_deg(target.yaw_rad, yaw) < YAW_ATOL_DEG
    rotation = target.base_T_grasp[:3, :3]
    np.testing.assert_allclose(rotation[:, 2], [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    assert yaw_difference_deg(math.atan2(rotation[1, 1], rotation[0, 1]), yaw) < YAW_ATOL_DEG


def test_tcp_goes_below_the_surface_but_not_below_the_floor() -> None:
    target = deproject_grasp(
        0.5, 0.5, 0.0, plane_depth(0.03), CROP, BASE_T_CAMERA, DeprojectionSettings(depth_below_top_m=0.02, min_tcp_z_m=0.015)
    )
    assert target.surface_point_base_m[2] == pytest.approx(0.03, abs=1e-6)
    assert target.base_T_grasp[2, 3] == pytest.approx(0.015)
    deeper = deproject_grasp(
        0.5, 0.5, 0.0, plane_depth(0.10), CROP, BASE_T_CAMERA, DeprojectionSettings(depth_below_top_m=0.02, min_tcp_z_m=0.015)
    )
    assert deeper.base_T_grasp[2, 3] == pytest.approx(0.08, abs=1e-6)


def test_median_ignores_invalid_pixels_and_outliers() -> None:
    depth = np.full((50, 50), 0.8)
    depth[20:30, 20:30] = 0.0
    depth[25, 31] = 5.0
    assert robust_depth_m(depth, 25.0, 25.0, 7) == pytest.approx(0.8)


def test_a_hole_at_the_grasp_centre_is_no_depth() -> None:
    depth = plane_depth(0.0)
    depth[190:211, 190:211] = 0.0
    with pytest.raises(NoDepthError) as info:
        deproject_grasp(0.5, 0.5, 0.0, depth, CROP, BASE_T_CAMERA, DeprojectionSettings(depth_window_px=4))
    assert info.value.radius_px == 4


def test_the_tcp_never_closes_below_half_the_surfaces_height_above_the_table() -> None:
    settings = DeprojectionSettings(depth_below_top_m=0.05, table_z_m=0.0)
    low = deproject_grasp(0.5, 0.5, 0.0, plane_depth(0.06), CROP, BASE_T_CAMERA, settings)
    assert low.base_T_grasp[2, 3] == pytest.approx(0.03, abs=1e-6), "half of 6 cm, not 6 - 5 cm"
    tall = deproject_grasp(0.5, 0.5, 0.0, plane_depth(0.20), CROP, BASE_T_CAMERA, settings)
    assert tall.base_T_grasp[2, 3] == pytest.approx(0.15, abs=1e-6)
    assert settings.tcp_z_m(0.06) == pytest.approx(0.03)


def rim_and_floor_depth(rim_z_m: float, floor_z_m: float, step_u_px: int) -> np.ndarray:
    """A rim's top at ``rim_z_m`` left of column ``step_u_px``, and a bowl's floor at ``floor_z_m`` right of it."""
    depth = plane_depth(floor_z_m)
    depth[:, :step_u_px] = plane_depth(rim_z_m)[:, :step_u_px]
    return depth


def test_the_tcp_height_comes_from_the_highest_surface_between_the_open_fingers() -> None:
    depth = rim_and_floor_depth(0.06, 0.016, 190)
    inside = DeprojectionSettings(depth_below_top_m=0.035, table_z_m=0.0, closing_span_m=0.08)
    across_the_rim = deproject_grasp(0.5, 0.5, 0.0, depth, CROP, BASE_T_CAMERA, inside)
    assert across_the_rim.surface_point_base_m[2] == pytest.approx(0.016, abs=1e-6), "the grasp point is on the floor"
    assert across_the_rim.closing_top_z_m == pytest.approx(0.06, abs=5e-4)
    assert across_the_rim.base_T_grasp[2, 3] == pytest.approx(0.03, abs=5e-4), "half the rim's 6 cm, not the floor's"
    along_the_rim = deproject_grasp(0.5, 0.5, math.pi / 2, depth, CROP, BASE_T_CAMERA, inside)
    assert along_the_rim.base_T_grasp[2, 3] == pytest.approx(0.016 / 2, abs=5e-4), "nothing higher lies along this closing axis"
    point_only = deproject_grasp(0.5, 0.5, 0.0, depth, CROP, BASE_T_CAMERA, DeprojectionSettings(depth_below_top_m=0.035, table_z_m=0.0))
    assert point_only.base_T_grasp[2, 3] == pytest.approx(0.008, abs=1e-6)


def test_the_closing_axis_reads_only_what_the_crop_sees() -> None:
    depth = rim_and_floor_depth(0.06, 0.016, 10)
    depth[:, :10] = 0.0
    settings = DeprojectionSettings(table_z_m=0.0, closing_span_m=0.08)
    target = deproject_grasp(0.02, 0.5, 0.0, depth, CROP, BASE_T_CAMERA, settings)
    assert target.closing_top_z_m == pytest.approx(0.016, abs=5e-4), "pixels without depth and beyond the crop are skipped"


def test_robust_depths_are_the_medians_of_valid_pixels_and_nan_without_any() -> None:
    depth = np.full((50, 50), 0.8)
    depth[0:12, 0:12] = 0.0
    depth[40, 40] = 5.0
    medians = robust_depths_m(depth, np.array([40.0, 3.0, -30.0]), np.array([40.0, 3.0, 3.0]), 3)
    assert medians[0] == pytest.approx(0.8)
    assert np.isnan(medians[1]) and np.isnan(medians[2])
    assert medians[0] == robust_depth_m(depth, 40.0, 40.0, 3)


def boxes_depth(boxes: list[tuple[float, float, float, float, float]]) -> np.ndarray:
    """z-depth image of boxes standing on the table z = 0, walls included.

    Args:
        boxes: Each ``(x_lo, x_hi, y_lo, y_hi, height)`` in the base frame [m].
    """
    u, v = np.meshgrid(np.arange(400.0), np.arange(400.0))
    rays_c = np.stack([(u - CROP.cx_px) / CROP.fx_px, (v - CROP.cy_px) / CROP.fy_px, np.ones_like(u)], axis=-1)
    rays_b, origin = rays_c @ BASE_T_CAMERA[:3, :3].T, BASE_T_CAMERA[:3, 3]
    depth = plane_depth(0.0)
    for x_lo, x_hi, y_lo, y_hi, height in boxes:
        # the slab method: where each ray enters the box, if it does
        lo = np.stack([(b - origin[i]) / rays_b[..., i] for i, b in enumerate((x_lo, y_lo, 0.0))], axis=-1)
        hi = np.stack([(b - origin[i]) / rays_b[..., i] for i, b in enumerate((x_hi, y_hi, height))], axis=-1)
        enter, leave = np.minimum(lo, hi).max(axis=-1), np.maximum(lo, hi).min(axis=-1)
        depth = np.where((enter <= leave) & (enter > 0) & (enter < depth), enter, depth)
    return depth


def crop_grasp(point_base_m: list[float], yaw_rad: float) -> tuple[float, float, float]:
    """The crop grasp (x, y, theta) whose centre is ``point_base_m`` and closing axis has base yaw ``yaw_rad``."""
    camera_T_base, point = invert(BASE_T_CAMERA), np.asarray(point_base_m, dtype=float)
    u0, v0 = project_to_crop(camera_T_base, CROP, point)
    u1, v1 = project_to_crop(camera_T_base, CROP, point + 0.02 * np.array([math.cos(yaw_rad), math.sin(yaw_rad), 0.0]))
    return u0 / 400, v0 / 400, wrap_half_pi(math.atan2(-(v1 - v0), u1 - u0))


CENTRING = DeprojectionSettings(table_z_m=0.0, closing_span_m=0.08, centring_max_shift_m=0.02, depth_below_top_m=0.035)
CUP = (0.465, 0.535, -0.02, 0.02, 0.05)
"""A 70 mm block across base x, 50 mm tall, centred on (0.5, 0)."""


@pytest.mark.parametrize("offset_m", [-0.012, -0.006, 0.006, 0.015])
def test_the_grasp_slides_to_the_middle_of_what_the_fingers_close_on(offset_m: float) -> None:
    x, y, theta = crop_grasp([0.5 + offset_m, 0.0, 0.05], 0.0)
    target = deproject_grasp(x, y, theta, boxes_depth([CUP]), CROP, BASE_T_CAMERA, CENTRING)
    assert target.base_T_grasp[:2, 3] == pytest.approx([0.5, 0.0], abs=0.0015), "both fingers clear the block's walls"
    assert abs(target.centring_shift_m) == pytest.approx(abs(offset_m), abs=0.0015)
    assert target.surface_point_base_m[0] == pytest.approx(0.5 + offset_m, abs=0.001), "the predicted point is kept"
    unmoved = deproject_grasp(
        x, y, theta, boxes_depth([CUP]), CROP, BASE_T_CAMERA, DeprojectionSettings(table_z_m=0.0, closing_span_m=0.08)
    )
    assert unmoved.base_T_grasp[0, 3] == pytest.approx(0.5 + offset_m, abs=0.001) and unmoved.centring_shift_m == 0.0


@pytest.mark.parametrize("seed", range(5))
def test_centring_holds_under_a_depth_cameras_noise(seed: int) -> None:
    rng = np.random.default_rng(seed)
    depth = boxes_depth([CUP])
    noisy = depth + rng.normal(0.0, 0.0015, depth.shape)  # about an Azure Kinect's at this range
    noisy[rng.random(depth.shape) < 0.01] = 0.0  # and pixels without depth
    x, y, theta = crop_grasp([0.509, 0.0, 0.05], 0.0)
    target = deproject_grasp(x, y, theta, noisy, CROP, BASE_T_CAMERA, CENTRING)
    assert target.base_T_grasp[0, 3] == pytest.approx(0.5, abs=0.002)


def test_a_hollow_section_is_centred_on_its_outer_walls() -> None:
    walls = [(0.465, 0.471, -0.03, 0.03, 0.06), (0.529, 0.535, -0.03, 0.03, 0.06), (0.465, 0.535, -0.03, 0.03, 0.004)]
    x, y, theta = crop_grasp([0.51, 0.0, 0.004], 0.0)
    target = deproject_grasp(x, y, theta, boxes_depth(walls), CROP, BASE_T_CAMERA, CENTRING)
    assert target.base_T_grasp[0, 3] == pytest.approx(0.5, abs=0.0015), "the grasp point is on the floor, below the object threshold"


@pytest.mark.parametrize(
    "boxes, centre_x_m, why",
    [
        ([(0.461, 0.539, -0.02, 0.02, 0.05)], 0.506, "78 mm does not fit 80 mm less the clearance"),
        ([(0.49, 0.52, -0.02, 0.02, 0.05)], 0.53, "the block's middle is 25 mm from the grasp on the table, past the 20 mm allowed"),
        ([CUP, (0.455, 0.545, 0.021, 0.05, 0.05)], 0.506, "the grasp slides: what stands beside the closing axis does not count"),
    ],
)
def test_the_grasp_stays_where_centring_cannot_help(boxes, centre_x_m: float, why: str) -> None:
    x, y, theta = crop_grasp([centre_x_m, 0.0, 0.0 if "on the table" in why else 0.05], 0.0)
    target = deproject_grasp(x, y, theta, boxes_depth(boxes), CROP, BASE_T_CAMERA, CENTRING)
    assert target.surface_point_base_m[0] == pytest.approx(centre_x_m, abs=0.001)
    if why.startswith("the grasp slides"):
        assert target.base_T_grasp[0, 3] == pytest.approx(0.5, abs=0.0015), why
    else:
        assert target.centring_shift_m == 0.0, why


def test_the_grasp_does_not_slide_to_bring_a_neighbour_between_the_fingers() -> None:
    block = (0.48, 0.52, -0.025, 0.025, 0.05)
    x, y, theta = crop_grasp([0.5, 0.015, 0.05], math.pi / 2)
    alone = deproject_grasp(x, y, theta, boxes_depth([block]), CROP, BASE_T_CAMERA, CENTRING)
    assert alone.base_T_grasp[1, 3] == pytest.approx(0.0, abs=0.0015), "alone, the block is centred"
    beside = deproject_grasp(x, y, theta, boxes_depth([block, (0.48, 0.52, -0.039, -0.032, 0.02)]), CROP, BASE_T_CAMERA, CENTRING)
    assert beside.centring_shift_m == 0.0, "centred, the fingers would open over the neighbour 7 mm away"


def test_a_section_the_crop_does_not_show_whole_is_not_centred() -> None:
    x, y, theta = crop_grasp([0.506, 0.0, 0.05], 0.0)
    depth = boxes_depth([CUP])
    _, v_edge = project_to_crop(invert(BASE_T_CAMERA), CROP, [0.48, 0.0, 0.05])
    depth[math.ceil(v_edge) :, :] = 0.0  # the crop's rows run towards -x in the base frame
    depth_cut = deproject_grasp(x, y, theta, depth, CROP, BASE_T_CAMERA, CENTRING)
    assert depth_cut.centring_shift_m == 0.0, "one wall is unseen, so the section's middle is unknown"


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"depth_window_px": 0}, "depth_window_px"),
        ({"depth_below_top_m": -0.01}, "depth_below_top_m"),
        ({"closing_span_m": -0.01}, "closing_span_m"),
        ({"centring_max_shift_m": -0.01}, "centring_max_shift_m"),
        ({"centring_clearance_m": float("nan")}, "centring_clearance_m"),
    ],
)
def test_settings_a_deprojection_cannot_use_are_refused(bad, match) -> None:
    with pytest.raises(ValueError, match=match):
        DeprojectionSettings(**bad)
