"""The table scene: ray casts agree with point containment; the finger check measures widths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.objects import TableScene
from rtgrasp_robot.objects.object_set import BoxPart, CylinderPart, HollowCylinderPart, ObjectSpec, Placement, SpherePart
from tests.conftest import five_placements


def thing(*parts) -> ObjectSpec:
    return ObjectSpec(
        name="thing",
        category="toy",
        mass_kg=0.1,
        rgba=(0.5, 0.5, 0.5, 1),
        shape=parts,
        placements=five_placements(Placement(x=0.0, y=0.0, yaw=0.0)),
    )


PARTS = [
    BoxPart(pos=(0.0, 0.0, 0.03), size=(0.08, 0.04, 0.06)),
    CylinderPart(pos=(0.0, 0.0, 0.05), radius=0.03, height=0.1),
    CylinderPart(pos=(0.0, 0.0, 0.02), radius=0.02, height=0.15, axis="x"),
    SpherePart(pos=(0.0, 0.0, 0.035), radius=0.035),
    HollowCylinderPart(pos=(0.0, 0.0, 0.03), radius=0.065, height=0.06, wall=0.006, floor=0.006),
]


@pytest.mark.parametrize("part", PARTS, ids=lambda p: type(p).__name__)
def test_ray_hits_lie_on_the_surface(part, rng) -> None:
    scene = TableScene(make_transform(np.eye(3), [0.5, 0.0, 0.0]))
    scene.place(thing(part), Placement(x=0.01, y=-0.02, yaw=0.7))
    origin = np.array([0.7, 0.1, 0.8])
    targets = np.array([0.51, -0.02, 0.0]) + rng.uniform(-0.08, 0.08, (400, 3)) * [1, 1, 0]
    dirs = targets - origin
    t, _ = scene.render(origin, dirs)
    hits = origin + dirs * t[:, None]
    on_object = hits[:, 2] > 1e-6
    assert on_object.any() and (~on_object).any()
    placed = scene.parts[0]
    just_inside = origin + dirs * (t[:, None] + 1e-6)
    just_before = origin + dirs * (t[:, None] - 1e-6)
    assert placed.contains(just_inside[on_object]).all()
    assert not placed.contains(just_before[on_object]).any()


def test_the_finger_span_is_the_objects_width_across_the_closing_axis() -> None:
    scene = TableScene(make_transform(np.eye(3), [0.5, 0.0, 0.0]))
    scene.place(thing(PARTS[0]), Placement(x=0.0, y=0.0, yaw=0.0))
    across_y = make_transform(top_down_rotation(math.pi / 2), [0.5, 0.0, 0.03])
    s_min, s_max = scene.finger_span_m(across_y, 0.08)
    assert s_max - s_min == pytest.approx(0.04, abs=0.001)
    above = make_transform(top_down_rotation(math.pi / 2), [0.5, 0.0, 0.09])
    assert scene.finger_span_m(above, 0.08) is None


def test_a_hollow_cylinder_is_seen_into_and_the_fingers_close_on_its_wall() -> None:
    bowl = HollowCylinderPart(pos=(0.0, 0.0, 0.03), radius=0.065, height=0.06, wall=0.006, floor=0.006)
    scene = TableScene(make_transform(np.eye(3), [0.5, 0.0, 0.0]))
    scene.place(thing(bowl), Placement(x=0.0, y=0.0, yaw=0.0))

    def height_below(x_m: float) -> float:
        t, _ = scene.render(np.array([0.5 + x_m, 0.0, 0.8]), np.array([[0.0, 0.0, -1.0]]))
        return float(0.8 - t[0])

    assert height_below(0.0) == pytest.approx(0.006), "straight down the middle: the floor's top"
    assert height_below(0.062) == pytest.approx(0.06), "onto the wall: the rim"
    assert height_below(0.03) == pytest.approx(0.006), "inside the wall: the floor"
    assert height_below(0.07) == pytest.approx(0.0), "beside it: the table"
    side, _ = scene.render(np.array([0.3, 0.0, 0.03]), np.array([[1.0, 0.0, 0.0]]))
    assert side[0] == pytest.approx(0.2 - 0.065), "from the side: the outer wall"
    rim_x = 0.5 + bowl.radius - bowl.wall / 2
    span = scene.finger_span_m(make_transform(top_down_rotation(0.0), [rim_x, 0.0, 0.03]), 0.08)
    assert span is not None and span[1] - span[0] == pytest.approx(bowl.wall, abs=0.001), "one pad in the hollow, one outside"
