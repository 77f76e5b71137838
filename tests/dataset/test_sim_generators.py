"""The generators of ``dataset sim``: every household category is covered, in the household schema."""

from __future__ import annotations

import numpy as np
import pytest

from rtgrasp_robot.config.loader import load, to_plain
from rtgrasp_robot.dataset.sim_catalogue import families, make_object
from rtgrasp_robot.dataset.sim_generators import MAX_FOOTPRINT_M, MIN_PART_SIZE_M
from rtgrasp_robot.dataset.templates import load_templates
from rtgrasp_robot.objects.object_set import MAX_PARTS, HollowCylinderPart, ObjectSpec, load_objects
from tests.conftest import HOUSEHOLD

DRAWS = 15


def sizes_m(part) -> list[float]:
    plain = to_plain(part)
    return [v for key in ("size", "radius", "height") if key in plain for v in np.atleast_1d(plain[key])]


def test_every_household_category_has_a_family_and_there_are_more() -> None:
    household = {o.category for o in load_objects(HOUSEHOLD).objects}
    assert household <= set(families())
    assert {"knife", "fork", "pen", "jar", "hammer", "block"} <= set(families())


@pytest.mark.parametrize("family", families())
def test_objects_follow_the_household_schema_and_have_templates(family: str) -> None:
    templates = load_templates()
    for k in range(DRAWS):
        obj = make_object(family, f"{family}_{k:03d}", np.random.default_rng(k))
        assert obj.spec.category in templates.by_category, obj.kind
        assert min(p.lowest_z_m() for p in obj.spec.shape) == pytest.approx(0.0, abs=0.002)
        assert all(size > MIN_PART_SIZE_M for p in obj.spec.shape for size in sizes_m(p)), obj.kind
        corners = [
            np.hypot(p.pos[0] + sx * p.half_extents_m()[0], p.pos[1] + sy * p.half_extents_m()[1])
            for p in obj.spec.shape
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
        assert max(corners) <= MAX_FOOTPRINT_M / 2, f"{obj.kind} does not fit a {MAX_FOOTPRINT_M} m square at every yaw"
        assert max(p.pos[2] + p.half_extents_m()[2] for p in obj.spec.shape) <= 0.3
        assert 0.0 < obj.spec.mass_kg <= 2.0 and obj.positives
        if len(obj.spec.shape) > MAX_PARTS:
            assert family == "bowl", f"only a bowl (a wall of posts) has more parts than an object file's {MAX_PARTS}"
            continue
        plain = to_plain(obj.spec) | {"placements": [{"x": 0.02 * k, "y": 0.0, "yaw": 0.1 * k} for k in range(5)]}
        assert load(ObjectSpec, plain, "<test>") == ObjectSpec(
            **{**obj.spec.__dict__, "placements": load(ObjectSpec, plain, "<test>").placements}
        )


def test_draws_vary_and_repeat_with_the_seed() -> None:
    first = [make_object("mug", "m", np.random.default_rng(k)).spec for k in range(5)]
    again = [make_object("mug", "m", np.random.default_rng(k)).spec for k in range(5)]
    assert first == again
    assert len({spec.shape[0].radius for spec in first}) == 5
    assert len({spec.rgba for spec in first}) == 5


def test_mugs_have_handles_and_some_bodies_are_wider_than_the_gripper() -> None:
    mugs = [make_object("mug", "m", np.random.default_rng(k)) for k in range(40)]
    assert all(len(m.spec.shape) >= 2 for m in mugs)
    assert any(2 * m.spec.shape[0].radius > 0.08 for m in mugs) and any(2 * m.spec.shape[0].radius < 0.075 for m in mugs)


def test_bowls_are_wider_than_the_gripper_and_hollow() -> None:
    for k in range(10):
        bowl = make_object("bowl", "b", np.random.default_rng(k)).spec
        (wall,) = bowl.shape
        assert isinstance(wall, HollowCylinderPart) and wall.name == "rim"
        assert 2 * wall.radius > 0.09
        assert wall.floor < 0.01 and wall.height - wall.floor > 0.03, "the floor is low, the wall stands around it"
