"""The sim camera sees the world where the calibration says; files replay it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.cameras.files.files_camera import COLOR_NAME, DEPTH_NAME, FilesCamera, check_frame_folder, write_frame
from rtgrasp_robot.cameras.sim.config_sim import SimCameraConfig
from rtgrasp_robot.cameras.sim.sim_camera import SimCamera
from rtgrasp_robot.errors import CaptureError, ConfigError
from rtgrasp_robot.geometry.deprojection import pixel_ray_camera, project_to_crop
from rtgrasp_robot.geometry.transforms import invert, transform_points
from rtgrasp_robot.objects.object_set import BoxPart, ObjectSpec, Placement, SpherePart, TrialSpec, load_objects
from rtgrasp_robot.rgbd import Frame, crop_frame
from tests.conftest import HOUSEHOLD, five_placements, place

PIXEL_ATOL = 2.0
DEPTH_ATOL_M = 0.002


@pytest.fixture(scope="module")
def soda_can():
    return next(o for o in load_objects(HOUSEHOLD).objects if o.name == "soda_can")


def marker(x: float, y: float) -> tuple[ObjectSpec, Placement]:
    """A small red sphere on the table: its top is a world point we know exactly."""
    placement = Placement(x=x, y=y, yaw=0.0)
    obj = ObjectSpec(
        name="marker",
        category="toy",
        mass_kg=0.05,
        rgba=(1.0, 0.0, 0.0, 1.0),
        shape=(SpherePart(pos=(0.0, 0.0, 0.015), radius=0.015),),
        placements=five_placements(placement),
    )
    return obj, placement


@pytest.mark.parametrize("cell_name", ["sim_cell", "kinematic_cell"])
@pytest.mark.parametrize(("x", "y"), [(0.0, 0.0), (0.12, -0.1), (-0.1, 0.11)])
def test_a_world_point_lands_on_its_projected_pixel_at_its_depth(request, cell_name: str, x: float, y: float) -> None:
    cell = request.getfixturevalue(cell_name)
    obj, placement = marker(x, y)
    place(cell, obj, placement)
    with cell.camera as camera:
        frame = camera.capture()
    red = (frame.color_rgb[..., 0] > 120) & (frame.color_rgb[..., 1] < 60) & (frame.color_rgb[..., 2] < 60)
    v, u = np.nonzero(red)
    assert len(u) > 20
    centre_base = np.array(cell.config.table.origin_m) + [x, y, 0.015]
    camera_T_base = invert(cell.calibration.base_T_camera)
    u_expected, v_expected = project_to_crop(camera_T_base, cell.calibration.intrinsics, centre_base)
    assert abs(u.mean() - u_expected) < PIXEL_ATOL and abs(v.mean() - v_expected) < PIXEL_ATOL
    # The sphere's surface point seen at the projected centre is the one nearest the camera.
    centre_camera = transform_points(camera_T_base, centre_base)
    ray = pixel_ray_camera(cell.calibration.intrinsics, u_expected, v_expected)
    direction = ray / np.linalg.norm(ray)
    b = direction @ centre_camera
    distance = b - np.sqrt(b * b - (centre_camera @ centre_camera - 0.015**2))
    expected_depth = distance * direction[2]
    measured = frame.depth_m[int(round(v_expected)), int(round(u_expected))]
    assert measured == pytest.approx(expected_depth, abs=DEPTH_ATOL_M)


@pytest.mark.parametrize("cell_name", ["sim_cell", "kinematic_cell"])
def test_the_empty_table_deprojects_onto_the_table_plane(request, cell_name: str) -> None:
    cell = request.getfixturevalue(cell_name)
    obj, placement = marker(0.25, 0.25)  # off the crop, out of the way
    place(cell, obj, placement)
    with cell.camera as camera:
        frame = camera.capture()
    assert frame.color_rgb.shape == (720, 1280, 3) and frame.depth_m.dtype == np.float32
    k = cell.calibration.intrinsics
    for u, v in [(300, 200), (640, 365), (1000, 600)]:
        point = transform_points(cell.calibration.base_T_camera, frame.depth_m[v, u] * pixel_ray_camera(k, u, v))
        assert point[2] == pytest.approx(0.0, abs=DEPTH_ATOL_M)


def test_an_object_appears_at_its_placement_with_its_height(sim_cell, soda_can) -> None:
    trial = TrialSpec(soda_can, 1)
    place(sim_cell, soda_can, trial.placement)
    with sim_cell.camera as camera:
        frame = camera.capture()
    crop = crop_frame(frame, sim_cell.config.camera.crop, sim_cell.calibration.intrinsics)
    k = crop.intrinsics
    v, u = np.nonzero(crop.depth_m > 0)
    points = np.stack([(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, np.ones_like(u, dtype=float)], 1) * crop.depth_m[v, u][:, None]
    base = transform_points(sim_cell.calibration.base_T_camera, points)
    assert base[:, 2].max() == pytest.approx(0.122, abs=0.003)
    expected_xy = np.array(sim_cell.config.table.origin_m[:2]) + [trial.placement.x, trial.placement.y]
    np.testing.assert_allclose(base[base[:, 2] > 0.115][:, :2].mean(axis=0), expected_xy, atol=0.005)


def test_realism_options_are_seeded_and_off_by_default(sim_cell, soda_can) -> None:
    place(sim_cell, soda_can, soda_can.placements[0])
    noisy = SimCameraConfig(depth_noise_m=0.002, edge_holes=True, light_variation=0.2, texture_variation=5.0, seed=3)
    frames = []
    for config in (SimCameraConfig(), SimCameraConfig(), noisy, noisy):
        with SimCamera(sim_cell.world, sim_cell.calibration, config) as camera:
            frames.append(camera.capture())
    clean, clean_again, noisy_a, noisy_b = frames
    np.testing.assert_array_equal(clean.depth_m, clean_again.depth_m)
    np.testing.assert_array_equal(clean.color_rgb, clean_again.color_rgb)
    np.testing.assert_array_equal(noisy_a.depth_m, noisy_b.depth_m)
    np.testing.assert_array_equal(noisy_a.color_rgb, noisy_b.color_rgb)
    assert not np.array_equal(noisy_a.depth_m, clean.depth_m)
    holes = (noisy_a.depth_m == 0) & (clean.depth_m > 0)
    assert holes.sum() > 50, "edges of the can lose their depth"


def test_rendering_only_the_objects_window_equals_a_full_render(kinematic_cell) -> None:
    world = kinematic_cell.world
    for obj in load_objects(HOUSEHOLD).objects[::4]:
        place(kinematic_cell, obj, obj.placements[2])
        windowed = world.render(kinematic_cell.calibration)
        full = world.render_full(kinematic_cell.calibration)
        np.testing.assert_array_equal(windowed.depth_m, full.depth_m, err_msg=obj.name)
        np.testing.assert_array_equal(windowed.color_rgb, full.color_rgb, err_msg=obj.name)


def test_files_camera_replays_what_was_written(tmp_path: Path, sim_cell, soda_can) -> None:
    place(sim_cell, soda_can, soda_can.placements[0])
    with sim_cell.camera as camera:
        frame = camera.capture()
    write_frame(tmp_path / "soda_can-1", frame)
    with FilesCamera(tmp_path) as files:
        files.prepare(TrialSpec(soda_can, 1))
        replayed = files.capture()
        np.testing.assert_array_equal(replayed.color_rgb, frame.color_rgb)
        np.testing.assert_allclose(replayed.depth_m, frame.depth_m, atol=0.0006)
        files.prepare(TrialSpec(soda_can, 2))
        with pytest.raises(CaptureError, match="no recorded frame"):
            files.capture()


def test_files_camera_needs_its_folder(tmp_path: Path) -> None:
    with pytest.raises(CaptureError, match="does not exist"):
        FilesCamera(tmp_path / "missing").connect()


def _tiny_frame(folder: Path) -> None:
    write_frame(folder, Frame(color_rgb=np.zeros((4, 6, 3), np.uint8), depth_m=np.ones((4, 6), np.float32)))


@pytest.mark.parametrize(
    ("layout", "words"),
    [
        ("missing", "does not exist; set camera.folder to a folder of recorded frames"),
        ("a file", "is a file, not a folder"),
        ("empty", "holds no recorded frame"),
        ("other trials", "holds no frame for this session's trials (e.g. 'soda_can-1/') and no 'default/'"),
    ],
)
def test_a_frame_folder_without_frames_for_the_session_is_a_config_error(tmp_path: Path, layout: str, words: str) -> None:
    folder = tmp_path / "frames"
    if layout == "a file":
        folder.write_text("not frames\n")
    elif layout != "missing":
        folder.mkdir()
        (folder / "soda_can-1").mkdir()  # a trial folder without its images is not a frame
    if layout == "other trials":
        _tiny_frame(folder / "blue_cup-1")
    with pytest.raises(ConfigError, match="camera.folder") as raised:
        check_frame_folder(folder, ["soda_can-1", "soda_can-2"])
    assert words in str(raised.value)


def test_a_frame_folder_with_a_default_or_a_trial_frame_passes(tmp_path: Path) -> None:
    _tiny_frame(tmp_path / "default")
    check_frame_folder(tmp_path, ["soda_can-1"])
    (tmp_path / "default" / COLOR_NAME).rename(tmp_path / "default" / "moved.png")
    _tiny_frame(tmp_path / "soda_can-2")
    check_frame_folder(tmp_path, ["soda_can-1", "soda_can-2"])


@pytest.mark.parametrize(
    ("damage", "words"),
    [
        ("truncated colour", f"{COLOR_NAME} is missing or not a readable image"),
        ("8-bit depth", f"{DEPTH_NAME} must be a 16-bit single-channel PNG"),
        ("misaligned depth", "depth must be aligned to colour"),
    ],
)
def test_an_unreadable_recorded_frame_fails_its_capture_naming_the_file(tmp_path: Path, soda_can, damage: str, words: str) -> None:
    import cv2

    trial = tmp_path / "soda_can-1"
    _tiny_frame(trial)
    if damage == "truncated colour":
        (trial / COLOR_NAME).write_bytes((trial / COLOR_NAME).read_bytes()[:20])
    elif damage == "8-bit depth":
        cv2.imwrite(str(trial / DEPTH_NAME), np.zeros((4, 6), np.uint8))
    else:
        cv2.imwrite(str(trial / DEPTH_NAME), np.zeros((5, 6), np.uint16))
    with FilesCamera(tmp_path) as files:
        files.prepare(TrialSpec(soda_can, 1))
        with pytest.raises(CaptureError, match="soda_can-1") as raised:
            files.capture()
    assert words in str(raised.value)


def test_a_box_the_same_size_renders_the_same_in_both_worlds(sim_cell, kinematic_cell) -> None:
    placement = Placement(x=0.03, y=-0.02, yaw=0.4)
    box = ObjectSpec(
        name="box",
        category="box",
        mass_kg=0.1,
        rgba=(0.2, 0.4, 0.9, 1.0),
        shape=(BoxPart(pos=(0.0, 0.0, 0.03), size=(0.1, 0.05, 0.06)),),
        placements=five_placements(placement),
    )
    masks = []
    for cell in (sim_cell, kinematic_cell):
        place(cell, box, placement)
        with cell.camera as camera:
            frame = camera.capture()
        k = cell.calibration.intrinsics
        u, v = np.meshgrid(np.arange(k.width_px), np.arange(k.height_px))
        rays = np.stack([(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, np.ones(u.shape)], -1)
        height = transform_points(cell.calibration.base_T_camera, rays * frame.depth_m[..., None])[..., 2]
        masks.append((frame.depth_m > 0) & (height > 0.01))
    overlap = (masks[0] & masks[1]).sum() / (masks[0] | masks[1]).sum()
    assert overlap > 0.9
