"""The world's renderer (one GL context, a rendering context per model and size) gives exactly
``mujoco.Renderer``'s pixels: the colour, and the depth in metres before and after the sensor's rounding."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.sim.mujoco_render import RgbdRenderer
from rtgrasp_robot.sim.mujoco_world import render_rgbd, sensor_depth_m, window_camera
from tests.conftest import HOUSEHOLD, place


def reference_window(world, crop):
    """The crop as a ``mujoco.Renderer`` of the crop's size draws it (what the world did before)."""
    mj, m = world._mj, world.model
    camera = mj.mj_name2id(m, mj.mjtObj.mjOBJ_CAMERA, "kinect")
    saved = (m.cam_resolution[camera].copy(), m.cam_sensorsize[camera].copy(), m.cam_intrinsic[camera].copy())
    m.cam_resolution[camera], m.cam_sensorsize[camera], m.cam_intrinsic[camera] = window_camera(crop, *saved)
    try:
        with mj.Renderer(m, crop.height_px, crop.width_px) as renderer:
            return render_rgbd(renderer, world.data, "kinect")
    finally:
        m.cam_resolution[camera], m.cam_sensorsize[camera], m.cam_intrinsic[camera] = saved


@pytest.mark.parametrize("name", ["banana", "red_mug", "soda_can"])
def test_the_crop_is_pixel_for_pixel_what_mujocos_renderer_draws(sim_cell, name) -> None:
    obj = next(o for o in load_objects(HOUSEHOLD).objects if o.name == name)
    place(sim_cell, obj, obj.placements[2])
    world = sim_cell.world
    for crop in (sim_cell.crop, dataclasses.replace(sim_cell.crop, u0_px=1100, v0_px=600, width_px=180, height_px=120)):
        color, depth = reference_window(world, crop)
        window = world.render_window(sim_cell.calibration, crop)
        assert np.array_equal(window.color_rgb, color), f"{name}: the colour of a {crop.width_px}x{crop.height_px} window changed"
        assert np.array_equal(window.depth_m, depth), f"{name}: the depth of a {crop.width_px}x{crop.height_px} window changed"
    assert np.ptp(window.depth_m) > 0 and window.color_rgb.std() > 0, "the windows show something"


def test_the_whole_frame_is_mujocos_and_models_change_under_one_gl_context(sim_cell) -> None:
    world = sim_cell.world
    k = sim_cell.calibration.intrinsics
    objects = {o.name: o for o in load_objects(HOUSEHOLD).objects}
    for name in ("banana", "blue_cup", "banana"):  # a new model, then one seen before: its contexts are made again
        place(sim_cell, objects[name], objects[name].placements[0])
        with world._mj.Renderer(world.model, k.height_px, k.width_px) as renderer:
            color, depth = render_rgbd(renderer, world.data, "kinect")
        frame = world.render(sim_cell.calibration)
        assert np.array_equal(frame.color_rgb, color) and np.array_equal(frame.depth_m, depth), name
        crop = world.render_window(sim_cell.calibration, sim_cell.crop)  # a second size for the same model
        c = sim_cell.crop
        assert np.array_equal(crop.depth_m, frame.depth_m[c.v0_px : c.v0_px + c.height_px, c.u0_px : c.u0_px + c.width_px]), name


def test_the_metric_depth_before_rounding_is_mujocos(sim_cell) -> None:
    world = sim_cell.world
    banana = next(o for o in load_objects(HOUSEHOLD).objects if o.name == "banana")
    place(sim_cell, banana, banana.placements[0])
    renderer = RgbdRenderer(world._mj)
    try:
        _, depth = renderer.render(world.model, world.data, "kinect", 320, 240)
    finally:
        renderer.close()
    with world._mj.Renderer(world.model, 240, 320) as reference:
        reference.enable_depth_rendering()
        reference.update_scene(world.data, camera="kinect")
        expected = reference.render()
    assert depth.dtype == np.float32 and np.array_equal(depth, expected)


def test_a_size_past_the_offscreen_buffer_or_an_unknown_camera_is_refused(sim_cell) -> None:
    world = sim_cell.world
    renderer = RgbdRenderer(world._mj)
    try:
        limit = world.model.vis.global_.offwidth
        with pytest.raises(ValueError, match="larger than the model's"):
            renderer.render(world.model, world.data, "kinect", limit + 1, 10)
        with pytest.raises(ValueError, match="no camera 'nowhere'"):
            renderer.render(world.model, world.data, "nowhere", 10, 10)
    finally:
        renderer.close()


def test_a_scene_too_small_for_the_model_is_made_again_larger(sim_cell, monkeypatch, tmp_path) -> None:
    from rtgrasp_robot.sim import mujoco_render

    monkeypatch.chdir(tmp_path)  # MuJoCo writes its warning about the full scene to MUJOCO_LOG.TXT here

    world = sim_cell.world
    mug = next(o for o in load_objects(HOUSEHOLD).objects if o.name == "red_mug")
    place(sim_cell, mug, mug.placements[0])
    monkeypatch.setattr(mujoco_render, "scene_capacity", lambda model: 2)  # fewer than the table, the hand and the mug
    renderer = RgbdRenderer(world._mj)
    try:
        color, depth = renderer.render(world.model, world.data, "kinect", 320, 240)
        assert renderer._scene.maxgeom > world.model.ngeom
    finally:
        renderer.close()
    with world._mj.Renderer(world.model, 240, 320) as reference:
        expected_color, expected_depth = render_rgbd(reference, world.data, "kinect")
    assert np.array_equal(color, expected_color) and np.array_equal(sensor_depth_m(depth), expected_depth)


def test_objects_share_one_rendering_context_and_a_textured_board_gets_its_own(sim_cell) -> None:
    from rtgrasp_robot.sim.mjcf import BoardPlacement
    from rtgrasp_robot.sim.mujoco_render import OWN_CONTEXT, context_key

    world, crop = sim_cell.world, sim_cell.crop
    objects = {o.name: o for o in load_objects(HOUSEHOLD).objects}
    renderer = world._renderer
    keys, scenes = [], []
    for name in ("banana", "red_mug", "soda_can"):  # no meshes or textures, the same visual options: one context
        place(sim_cell, objects[name], objects[name].placements[1])
        window = world.render_window(sim_cell.calibration, crop)
        color, depth = reference_window(world, crop)
        assert np.array_equal(window.color_rgb, color) and np.array_equal(window.depth_m, depth), name
        keys.append(context_key(world.model))
        scenes.append(renderer._scene)
    assert keys[0] == keys[1] == keys[2] and keys[0][0] != OWN_CONTEXT
    assert scenes[0] is scenes[1] is scenes[2]
    assert {k[0] for k in renderer._contexts} == {keys[0]}  # one per image size drawn
    he = sim_cell.config.handeye
    home_tcp = sim_cell.robot.fk(np.array(sim_cell.config.robot.home_q_rad))
    world.show_board(BoardPlacement(he.board, True, tuple(map(tuple, he.tcp_T_mounted()))), home_tcp)
    try:
        assert world.model.ntex > 0 and context_key(world.model)[0] == OWN_CONTEXT
        world.render_window(sim_cell.calibration, crop)
        assert {k[0][0] for k in renderer._contexts} == {OWN_CONTEXT, "shared"}
    finally:
        world.show_board(None, home_tcp)
    place(sim_cell, objects["banana"], objects["banana"].placements[1])
    window = world.render_window(sim_cell.calibration, crop)  # the board's own context is freed, the shared one used again
    assert {k[0] for k in renderer._contexts} == {keys[0]}
    color, depth = reference_window(world, crop)
    assert np.array_equal(window.color_rgb, color) and np.array_equal(window.depth_m, depth)
