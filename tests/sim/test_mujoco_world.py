"""The MuJoCo world: physics lifts what the fingers hold, drops what they release, sees collisions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.record import outcome as O
from tests.conftest import HOUSEHOLD, place


@pytest.fixture(scope="module")
def soda_can():
    return next(o for o in load_objects(HOUSEHOLD).objects if o.name == "soda_can")


def descend(world, x: float, y: float, z_from: float, z_to: float, t0: float, seconds: float = 1.0) -> float:
    n = int(seconds / world.sample_period_s)
    poses = np.array([make_transform(top_down_rotation(math.pi / 2), [x, y, z]) for z in np.linspace(z_from, z_to, n)])
    world.follow(t0 + np.arange(n) * world.sample_period_s, poses)
    return t0 + seconds


def test_a_closed_grasp_lifts_the_can_and_opening_drops_it(sim_cell, soda_can) -> None:
    world = sim_cell.world
    placement = soda_can.placements[0]
    place(sim_cell, soda_can, placement)
    x, y = 0.5 + placement.x, placement.y
    t = descend(world, x, y, 0.3, 0.09, 0.0)
    width, duration = world.close_fingers(20.0, 0.1, t)
    assert width == pytest.approx(0.066, abs=0.004), "the pads stop on the can's 66 mm"
    t = descend(world, x, y, 0.09, 0.24, t + duration)
    assert world.object_lift_m() == pytest.approx(0.15, abs=0.01)
    world.wait(1.0, t)
    assert world.object_lift_m() == pytest.approx(0.15, abs=0.01), "a 20 N grasp holds a 0.37 kg can"
    world.open_fingers(0.08, 0.1, t + 1.0)
    world.wait(1.0, t + 2.0)
    assert world.object_lift_m() < 0.02
    assert world.evidence.collision is None
    assert len(world.evidence.times_s) == len(world.evidence.lift_m) > 100


def test_closing_beside_the_object_holds_nothing(sim_cell, soda_can) -> None:
    world = sim_cell.world
    placement = soda_can.placements[0]
    place(sim_cell, soda_can, placement)
    t = descend(world, 0.5 + placement.x + 0.10, placement.y, 0.3, 0.09, 0.0)
    width, _ = world.close_fingers(20.0, 0.1, t)
    assert width < 0.003
    assert world.object_lift_m() == pytest.approx(0.0, abs=0.002)


def test_driving_the_hand_into_the_table_is_a_collision(sim_cell, soda_can) -> None:
    world = sim_cell.world
    place(sim_cell, soda_can, soda_can.placements[0])
    descend(world, 0.35, -0.15, 0.2, -0.01, 0.0)
    assert world.evidence.collision is not None and "table" in world.evidence.collision


def test_the_same_scene_renders_and_behaves_the_same_twice(sim_cell, soda_can) -> None:
    world = sim_cell.world
    runs = []
    for _ in range(2):
        place(sim_cell, soda_can, soda_can.placements[2])
        frame = world.render(sim_cell.calibration)
        t = descend(world, 0.5 + soda_can.placements[2].x, soda_can.placements[2].y, 0.3, 0.09, 0.0)
        width, _ = world.close_fingers(20.0, 0.1, t)
        runs.append((frame, width, world.object_pose()))
    np.testing.assert_array_equal(runs[0][0].color_rgb, runs[1][0].color_rgb)
    np.testing.assert_array_equal(runs[0][0].depth_m, runs[1][0].depth_m)
    assert runs[0][1] == runs[1][1]
    np.testing.assert_array_equal(runs[0][2], runs[1][2])


@pytest.mark.parametrize(
    ("kwargs", "status", "reason"),
    [
        ({"lift_at_end_m": 0.15, "lift_after_hold_m": 0.149, "width_after_close_m": 0.03, "collision": None}, "success", "lifted"),
        ({"lift_at_end_m": 0.15, "lift_after_hold_m": 0.0, "width_after_close_m": 0.03, "collision": None}, "failure", "slipped"),
        ({"lift_at_end_m": 0.0, "lift_after_hold_m": 0.0, "width_after_close_m": 0.001, "collision": None}, "failure", "missed"),
        (
            {"lift_at_end_m": 0.0, "lift_after_hold_m": 0.0, "width_after_close_m": 0.03, "collision": "pad_left/table at t=1 s"},
            "failure",
            "collision",
        ),
        ({"lift_at_end_m": 0.04, "lift_after_hold_m": 0.04, "width_after_close_m": 0.03, "collision": None}, "failure", "slipped"),
    ],
)
def test_the_judge_reads_the_physical_evidence(kwargs: dict, status: str, reason: str) -> None:
    got_status, got_reason, detail = O.judge_simulated(min_lift_m=0.05, min_width_m=0.003, **kwargs)
    assert (got_status, got_reason) == (status, reason)
    assert detail
