"""The honest judge: the MuJoCo world's fingers and contacts are stiff, and a grasp a real Franka
Hand could not make (fingers past the stroke, a pad sunk into the object, an object filling the
opening) is refused, while an ordinary grasp stays a success."""

from __future__ import annotations

import math

import numpy as np
import pytest
from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.record.outcome import Reason, Status, judge_simulated
from rtgrasp_robot.sim import hand_rules as H
from rtgrasp_robot.workcell.schema import GraspConfig
from tests.conftest import HOUSEHOLD, place

STEP_S = 0.002


@pytest.fixture(scope="module")
def household():
    return {o.name: o for o in load_objects(HOUSEHOLD).objects}


def grasp(cell, obj, local_xy, closing_yaw_rad, tcp_z_m, force_n=20.0, placement=0):
    """Place ``obj`` (at its ``placement``, an index or a :class:`Placement`), come down at a point
    of its frame, close along a direction of its frame, lift 15 cm and hold 1 s; returns (width
    after close [m], the world's snapshot, lift [m])."""
    world = cell.world
    p = obj.placements[placement] if isinstance(placement, int) else placement
    place(cell, obj, p)
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    x = cell.config.table.origin_m[0] + p.x + c * local_xy[0] - s * local_xy[1]
    y = cell.config.table.origin_m[1] + p.y + s * local_xy[0] + c * local_xy[1]
    rotation = top_down_rotation(p.yaw + closing_yaw_rad)
    n = 500
    down = np.array([make_transform(rotation, [x, y, z]) for z in np.linspace(tcp_z_m + 0.1, tcp_z_m, n)])
    world.follow(np.arange(n) * STEP_S, down)
    width, duration = world.close_fingers(force_n, 0.1, n * STEP_S)
    t = n * STEP_S + duration
    up = np.array([make_transform(rotation, [x, y, z]) for z in np.linspace(tcp_z_m, tcp_z_m + 0.15, n)])
    world.follow(t + np.arange(n) * STEP_S, up)
    world.wait(1.0, t + n * STEP_S)
    return width, world.grasp_snapshot(), world.object_lift_m()


def judge(width, snapshot, lift):
    return judge_simulated(
        lift_at_end_m=lift,
        lift_after_hold_m=lift,
        width_after_close_m=width,
        collision=None,
        min_lift_m=GraspConfig().min_lift_m,
        min_width_m=GraspConfig().success_min_width_m,
        hand=snapshot.hand,
    )


def test_an_ordinary_50_mm_box_grasp_is_a_success_within_the_bounds(sim_cell, household) -> None:
    width, snapshot, lift = grasp(sim_cell, household["toy_block"], (0.0, 0.0), 0.0, 0.025)
    assert width == pytest.approx(0.050, abs=0.002)
    assert snapshot.hand.max_sink_m < H.SINK_BOUND_M / 4
    assert snapshot.hand.max_width_m <= H.STROKE_M + H.STROKE_TOLERANCE_M
    assert snapshot.held_parts == ("body",)
    assert judge(width, snapshot, lift)[:2] == (Status.SUCCESS, Reason.LIFTED)


def test_an_80_mm_body_squeezed_at_the_full_opening_is_refused(sim_cell, household) -> None:
    # closing across the mug's 80 mm body, away from the handle: the soft fingers used to sink
    # into it and lift it
    width, snapshot, lift = grasp(sim_cell, household["red_mug"], (0.0, 0.0), math.pi / 2, 0.070)
    status, reason, detail = judge(width, snapshot, lift)
    assert (status, reason) == (Status.FAILURE, Reason.IMPOSSIBLE_GRASP)
    assert "mm" in detail


def test_a_body_pushed_between_the_pads_cannot_drive_a_finger_past_its_travel(sim_cell, household) -> None:
    # along the handle: the mug's body and handle are 98 mm long, the fingers come down around the body
    _, snapshot, _ = grasp(sim_cell, household["red_mug"], (0.0, 0.0), 0.0, 0.070)
    assert snapshot.hand.max_width_m <= H.STROKE_M + 0.001, "the stiffened limit holds (it yielded to 87.8 mm before)"


def test_a_finger_past_its_travel_is_refused_naming_the_width() -> None:
    hand = H.HandContact(max_width_m=H.STROKE_M + 0.0012, max_sink_m=0.0002)
    status, reason, detail = judge_simulated(
        lift_at_end_m=0.15,
        lift_after_hold_m=0.15,
        width_after_close_m=0.05,
        collision=None,
        min_lift_m=0.05,
        min_width_m=0.003,
        hand=hand,
    )
    assert (status, reason) == (Status.FAILURE, Reason.IMPOSSIBLE_GRASP) and "81.2 mm" in detail


def test_a_pad_sunk_into_the_object_is_refused_naming_the_depth_and_where() -> None:
    hand = H.HandContact(max_width_m=0.079, max_sink_m=0.0031, sink_where="pad_left on the body at t=1.000 s")
    status, reason, detail = judge_simulated(
        lift_at_end_m=0.15,
        lift_after_hold_m=0.15,
        width_after_close_m=0.07,
        collision=None,
        min_lift_m=0.05,
        min_width_m=0.003,
        hand=hand,
    )
    assert (status, reason) == (Status.FAILURE, Reason.IMPOSSIBLE_GRASP)
    assert "3.1 mm" in detail and "pad_left on the body" in detail


@pytest.mark.parametrize(
    ("name", "closing_yaw_rad", "tcp_z_m"),
    [("soda_can", 0.0, 0.087), ("toy_block", math.pi / 4, 0.025), ("tennis_ball", 0.0, 0.034)],
    ids=["flat face", "box edge", "ball point"],
)
def test_each_bound_comes_from_the_hand_facts(sim_cell, household, name: str, closing_yaw_rad: float, tcp_z_m: float) -> None:
    assert H.STROKE_M == FRANKA_HAND.max_width_m
    # the contact model's compliance at the most force the hand can exert, on each shape of contact,
    # stays well within the bound: a deeper sink is a pad driven into the object
    _, snapshot, lift = grasp(sim_cell, household[name], (0.0, 0.0), closing_yaw_rad, tcp_z_m, force_n=FRANKA_HAND.max_force_n)
    assert lift > 0.1
    assert snapshot.hand.max_sink_m < 2 / 3 * H.SINK_BOUND_M, snapshot.hand
    assert H.impossible_grasp(H.HandContact(max_width_m=H.STROKE_M, max_sink_m=H.SINK_BOUND_M), H.STROKE_M - H.MIN_CLOSING_M) is None


def test_the_bowl_is_held_by_its_rim_not_its_middle(sim_cell, household) -> None:
    bowl = household["small_bowl"]
    rim = bowl.shape[1]
    on_wall = rim.radius - rim.wall / 2
    width, snapshot, lift = grasp(sim_cell, bowl, (on_wall, 0.0), 0.0, 0.030)  # one pad inside, one outside
    assert judge(width, snapshot, lift)[:2] == (Status.SUCCESS, Reason.LIFTED)
    assert width == pytest.approx(rim.wall, abs=0.002) and snapshot.held_parts == ("rim",)
    width, snapshot, lift = grasp(sim_cell, bowl, (0.0, 0.0), 0.0, 0.030)  # the hollow middle
    assert judge(width, snapshot, lift)[:2] == (Status.FAILURE, Reason.MISSED)


def test_a_mug_held_by_its_handle_records_the_handle(sim_cell, household) -> None:
    mug = household["red_mug"]
    width, snapshot, lift = grasp(sim_cell, mug, mug.shape[1].pos[:2], math.pi / 2, 0.070)
    assert judge(width, snapshot, lift)[:2] == (Status.SUCCESS, Reason.LIFTED)
    assert snapshot.held_parts == ("handle",)
