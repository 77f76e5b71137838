"""Ground-truth grasps follow each category's rule and only where the Franka Hand fits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.dataset.sim_catalogue import make_object
from rtgrasp_robot.dataset.sim_grasps import CLEARANCE_M, OPENING_M, GraspChecker, closing_top_z_m, object_grasps, tcp_height_m
from rtgrasp_robot.objects.object_set import BoxPart, ObjectSpec, load_objects
from rtgrasp_robot.workcell.schema import GraspConfig
from tests.conftest import HOUSEHOLD

DRAWS = 12
HANDLED = ("screwdriver", "brush", "spatula", "spoon", "knife", "fork", "hammer")


def grasps_of(family: str, k: int):
    obj = make_object(family, f"{family}_{k}", np.random.default_rng(k))
    return obj, object_grasps(obj, np.random.default_rng(k))


def footprint(part) -> tuple[np.ndarray, np.ndarray]:
    half = np.array(part.half_extents_m()[:2])
    return np.array(part.pos[:2]) - half, np.array(part.pos[:2]) + half


def within(point, part, margin_m: float = 1e-6) -> bool:
    low, high = footprint(part)
    return bool(np.all(np.asarray(point) >= low - margin_m) and np.all(np.asarray(point) <= high + margin_m))


@pytest.mark.parametrize("family", ["mug", "bowl", *HANDLED, "scissors", "box", "case", "marker", "remote", "ball", "cup", "can"])
def test_every_positive_fits_the_opening_and_every_negative_is_bad(family: str) -> None:
    for k in range(DRAWS):
        _, grasps = grasps_of(family, k)
        assert grasps.positives
        for g in grasps.positives:
            assert g.valid and 0.005 <= g.span_m <= OPENING_M - 2 * CLEARANCE_M
            assert g.tcp_z_m == pytest.approx(tcp_height_m(g.top_z_m, GraspConfig()))
        assert all(g.forbidden or not g.valid for g in grasps.negatives)


def test_a_mugs_positives_all_lie_on_its_handle_across_it() -> None:
    for k in range(DRAWS):
        mug, grasps = grasps_of("mug", k)
        body, bar = mug.spec.shape[0], mug.spec.shape[1]
        for g in grasps.positives:
            assert within(g.centre_xy_m, bar), "on the handle's bar"
            assert math.hypot(*g.centre_xy_m) > body.radius, "outside the body"
            assert abs(math.cos(g.closing_yaw_rad)) < math.sin(0.25), "closing across the handle, not along it"
        assert not GraspChecker(mug.spec).check((0.0, 0.0), math.pi / 2).valid or 2 * body.radius < OPENING_M - 2 * CLEARANCE_M


def test_a_bowls_positives_all_lie_on_its_rim_closing_through_the_wall() -> None:
    for k in range(DRAWS):
        bowl, grasps = grasps_of("bowl", k)
        (wall,) = bowl.spec.shape
        ring = wall.radius - wall.wall / 2
        assert len(grasps.positives) >= 6
        for g in grasps.positives:
            x, y = g.centre_xy_m
            assert math.hypot(x, y) == pytest.approx(ring, abs=wall.wall / 2)
            assert g.span_m == pytest.approx(wall.wall, abs=0.002), "the wall between the pads"
            assert abs(math.sin(g.closing_yaw_rad - math.atan2(y, x))) < 1e-9, "radial"
        assert all(not g.valid for g in grasps.negatives if g.centre_xy_m == (0.0, 0.0)), "a bowl is too wide across"


@pytest.mark.parametrize("family", HANDLED)
def test_tools_are_grasped_across_their_handle_and_never_by_the_head(family: str) -> None:
    for k in range(DRAWS):
        tool, grasps = grasps_of(family, k)
        handle = tool.spec.shape[0]
        for g in grasps.positives:
            assert within(g.centre_xy_m, handle), tool.kind
            assert abs(math.cos(g.closing_yaw_rad)) < 1e-9, "across the handle"
        forbidden = [g for g in grasps.negatives if g.forbidden]
        assert forbidden
        if family == "hammer":  # the far end of the handle, where the head would swing down
            assert max(g.centre_xy_m[0] for g in forbidden) < min(g.centre_xy_m[0] for g in grasps.positives)
        else:
            assert all(not within(g.centre_xy_m, handle) for g in forbidden), "the head, blade, tip or bristles"


def test_scissors_are_grasped_by_a_ring() -> None:
    for k in range(DRAWS):
        scissors, grasps = grasps_of("scissors", k)
        rings = scissors.spec.shape[2:]
        for g in grasps.positives:
            assert any(within(g.centre_xy_m, ring) for ring in rings) or g.centre_xy_m[0] == pytest.approx(rings[0].pos[0])
            assert g.centre_xy_m[0] < scissors.spec.shape[0].pos[0] - scissors.spec.shape[0].size[0] / 2 + 1e-9, "not on the blades"


@pytest.mark.parametrize("family", ["box", "case", "marker", "remote", "sponge"])
def test_long_things_are_grasped_across_their_narrow_axis(family: str) -> None:
    for k in range(DRAWS):
        obj, grasps = grasps_of(family, k)
        for g in grasps.positives:
            assert abs(math.cos(g.closing_yaw_rad)) < 1e-9
        along = GraspChecker(obj.spec).check((0.0, 0.0), 0.0)
        assert not along.valid or max(p.size[0] if hasattr(p, "size") else p.height for p in obj.spec.shape) < OPENING_M


@pytest.mark.parametrize("family", ["ball", "cup", "can", "tape"])
def test_round_things_are_grasped_through_their_centre(family: str) -> None:
    for k in range(DRAWS):
        obj, grasps = grasps_of(family, k)
        if obj.kind.startswith("lying"):
            continue
        assert len({round(g.closing_yaw_rad, 6) for g in grasps.positives}) >= 3
        assert all(g.centre_xy_m == (0.0, 0.0) for g in grasps.positives)


def test_the_household_objects_that_the_hand_cannot_span_are_refused() -> None:
    household = {o.name: o for o in load_objects(HOUSEHOLD).objects}
    mug = GraspChecker(household["red_mug"])
    assert mug.check((0.049, 0.0), math.pi / 2).valid, "across the handle"
    assert not mug.check((0.049, 0.0), 0.0).valid, "along the handle one finger lands in the mug"
    assert not mug.check((0.0, 0.0), math.pi / 2).valid, "the 8 cm body"
    bowl = GraspChecker(household["small_bowl"])
    for rc, yaw in ((0.0, 0.0), (0.0, math.pi / 2), (0.062, math.pi / 2)):
        assert not bowl.check((rc, 0.0), yaw).valid, "across the 13 cm bowl, or along its rim"
    rim = bowl.check((0.062, 0.0), 0.0)
    assert rim.valid and rim.span_m == pytest.approx(0.006, abs=0.002), "one pad inside the hollow bowl, one outside its rim"
    box = GraspChecker(household["toothpaste_box"])
    assert box.check((0.03, 0.0), math.pi / 2).valid and not box.check((0.0, 0.0), 0.0).valid
    can = GraspChecker(household["soda_can"])
    g = can.check((0.0, 0.0), 1.0)
    assert g.valid and g.top_z_m == pytest.approx(0.122) and g.tcp_z_m == pytest.approx(0.087)


def test_every_negative_says_why_it_fails_as_the_app_would_tell_the_model() -> None:
    from rtgrasp_robot.answer.feedback import FailureKind

    for family in ("mug", "bowl", "screwdriver", "box"):
        for k in range(3):
            _, grasps = grasps_of(family, k)
            assert all(g.failure is None for g in grasps.positives)
            for g in grasps.negatives:
                assert (g.failure is FailureKind.WRONG_PART) == g.valid, "a grasp the hand can make is a negative only on the wrong part"
    household = {o.name: o for o in load_objects(HOUSEHOLD).objects}
    mug, bowl = GraspChecker(household["red_mug"]), GraspChecker(household["small_bowl"])
    assert mug.check((0.0, 0.0), math.pi / 2).failure is FailureKind.TOO_WIDE, "the 8 cm body"
    assert mug.check((0.049, 0.0), 0.0).failure is FailureKind.TOO_WIDE, (
        "along the handle the body reaches the finger: the first check that fails names it"
    )
    assert bowl.check((0.062, 0.0), math.pi / 2).failure is FailureKind.LANDED_ON, "along the rim a finger lands on the wall"
    assert mug.check((0.3, 0.3), 0.0).failure is FailureKind.OFF_OBJECT
    assert bowl.check((0.0, 0.0), 0.0).failure is FailureKind.TOO_WIDE
    assert mug.check((0.049, 0.0), math.pi / 2, forbidden=True).failure is FailureKind.WRONG_PART


def test_the_tcp_height_comes_from_the_highest_part_between_the_open_pads() -> None:
    low = BoxPart(pos=(-0.02, 0.0, 0.01), size=(0.04, 0.04, 0.02))
    wall = BoxPart(pos=(0.01, 0.0, 0.04), size=(0.02, 0.04, 0.08))
    spec = ObjectSpec(name="step", category="box", mass_kg=0.1, rgba=(0.5, 0.5, 0.5, 1.0), shape=(low, wall), placements=())
    checker = GraspChecker(spec)
    towards_the_wall = checker.check((-0.02, 0.0), 0.0)
    assert towards_the_wall.top_z_m == pytest.approx(0.02), "the grasp point is on the low box"
    assert closing_top_z_m(spec, np.array([-0.02, 0.0]), 0.0) == pytest.approx(0.08)
    assert towards_the_wall.tcp_z_m == pytest.approx(0.08 - GraspConfig().depth_below_top_m), "the fingers close at the wall's height"
    along_the_low_box = checker.check((-0.02, 0.0), math.pi / 2)
    assert along_the_low_box.tcp_z_m == pytest.approx(tcp_height_m(0.02, GraspConfig())), "no taller part lies along this axis"
