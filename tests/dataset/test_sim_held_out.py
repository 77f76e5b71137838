"""Held out by shape: the distance between objects, and no generated object is a household one."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rtgrasp_robot.dataset.sim_catalogue import families
from rtgrasp_robot.dataset.sim_cornell import ObjectTask, draw_object
from rtgrasp_robot.dataset.sim_held_out import HELD_OUT_TOLERANCE_M, SAMPLE_STEP_M, HeldOut, shape_distance_m
from rtgrasp_robot.objects.object_set import BoxPart, CylinderPart, ObjectSpec, SpherePart, load_objects
from tests.conftest import HOUSEHOLD

SEEDS = (0, 1, 2)


@pytest.fixture(scope="module")
def household() -> dict[str, ObjectSpec]:
    return {o.name: o for o in load_objects(HOUSEHOLD).objects}


def spec(*parts) -> ObjectSpec:
    return ObjectSpec(name="x", category="ball", mass_kg=0.1, rgba=(1.0, 0.0, 0.0, 1.0), shape=parts, placements=())


def test_the_distance_of_spheres_and_cans_is_their_size_difference() -> None:
    a, b = spec(SpherePart(pos=(0, 0, 0.03), radius=0.03)), spec(SpherePart(pos=(0.05, 0.02, 0.034), radius=0.034))
    assert shape_distance_m(a, b) == pytest.approx(0.008, abs=SAMPLE_STEP_M / 2)
    can = spec(CylinderPart(pos=(0, 0, 0.055), radius=0.033, height=0.11))
    wider = spec(CylinderPart(pos=(0, 0, 0.055), radius=0.036, height=0.11))
    taller = spec(CylinderPart(pos=(0, 0, 0.06), radius=0.033, height=0.12))
    assert shape_distance_m(can, wider) == pytest.approx(0.003, abs=0.0005)
    assert shape_distance_m(can, taller) == pytest.approx(0.01, abs=0.0005)


def test_turning_mirroring_or_moving_an_object_does_not_make_it_new(household) -> None:
    for name in ("red_mug", "scissors", "banana", "hairbrush"):
        obj = household[name]
        turned = []
        for p in obj.shape:
            pos = (-p.pos[1] + 0.02, p.pos[0] - 0.01, p.pos[2])  # a quarter turn, then a shift
            if isinstance(p, BoxPart):
                turned.append(BoxPart(pos=pos, size=(p.size[1], p.size[0], p.size[2])))
            elif isinstance(p, CylinderPart):
                turned.append(CylinderPart(pos=pos, radius=p.radius, height=p.height, axis={"x": "y", "y": "x", "z": "z"}[p.axis]))
            else:
                turned.append(dataclasses.replace(p, pos=pos))
        mirrored = [dataclasses.replace(p, pos=(p.pos[0], -p.pos[1], p.pos[2])) for p in obj.shape]
        assert shape_distance_m(obj, spec(*turned)) < 1e-6, name
        assert shape_distance_m(obj, spec(*mirrored)) < 1e-6, name
        assert not HeldOut(tuple(household.values())).allows(spec(*turned))


def test_different_objects_are_far_apart(household) -> None:
    assert shape_distance_m(household["red_mug"], household["blue_cup"]) > 0.01
    assert shape_distance_m(household["soda_can"], household["tape_roll"]) > 0.05
    nearest, distance = HeldOut(tuple(household.values())).nearest(household["tennis_ball"])
    assert nearest == "tennis_ball" and distance == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("seed", SEEDS)
def test_no_generated_object_is_a_household_object(household, seed: int) -> None:
    held_out = HeldOut(tuple(household.values()))
    redrawn = 0
    for family in families():
        for k in range(2):
            obj, _, draws, (_, distance) = draw_object(ObjectTask(k, family, f"{family}_{k:03d}", 100), seed, held_out)
            redrawn += draws - 1
            assert distance > HELD_OUT_TOLERANCE_M
            assert held_out.allows(obj.spec), obj.kind
    assert redrawn < 2 * len(families()), "the generators mostly draw new objects"


def test_a_copy_of_a_household_object_is_refused(household) -> None:
    held_out = HeldOut(tuple(household.values()))
    copy = dataclasses.replace(household["soda_can"], name="not_a_soda_can", category="jar", rgba=(0.1, 0.2, 0.9, 1.0))
    assert not held_out.allows(copy)
    nudged = dataclasses.replace(copy, shape=(dataclasses.replace(copy.shape[0], radius=0.035),) + copy.shape[1:])
    assert not held_out.allows(nudged), "2 mm wider is the same can"
    assert np.isclose(held_out.nearest(nudged)[1], 0.002, atol=0.0005)
