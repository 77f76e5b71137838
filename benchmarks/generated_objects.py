"""Write an object set of freshly generated objects, for closed-loop sessions on shapes no model
trained on and no rule was tuned to.

The objects come from `dataset sim`'s generators with a seed of their own (the training data used
seed 0), are drawn again when they come within the held-out tolerance of a `household.yaml`
object or have more parts than an object file takes, and get five placements on the table.

    .venv/bin/python benchmarks/generated_objects.py --seed 2026 --per-family 1 --out gen.yaml
    .venv/bin/python benchmarks/generated_objects.py --seed 2027 --per-family 4 --families bowl,cup,mug,jar --out more.yaml
    .venv/bin/rtgrasp-robot run --objects gen.yaml --predictor geometric --yes
    .venv/bin/rtgrasp-robot run --objects gen.yaml --model rt-sim-tiny --yes
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from rtgrasp_robot.config.loader import to_plain
from rtgrasp_robot.dataset.sim_catalogue import families, make_object
from rtgrasp_robot.dataset.sim_held_out import HeldOut
from rtgrasp_robot.objects.object_set import MAX_PARTS, PLACEMENTS_PER_OBJECT, ObjectSpec, Placement, load_objects

PLACEMENT_XY_M = 0.09
"""Placements lie within this of the table's centre, in x and in y [m] (household.yaml's spread)."""
HOUSEHOLD = Path(__file__).resolve().parents[1] / "household.yaml"


def placements(rng: np.random.Generator) -> tuple[Placement, ...]:
    """Five placements, each far enough from the others in position and yaw."""
    chosen: list[Placement] = []
    while len(chosen) < PLACEMENTS_PER_OBJECT:
        xy = rng.uniform(-PLACEMENT_XY_M, PLACEMENT_XY_M, 2)
        candidate = Placement(x=round(float(xy[0]), 3), y=round(float(xy[1]), 3), yaw=round(float(rng.uniform(-3.1, 3.1)), 2))
        if all(candidate.differs_from(p) for p in chosen):
            chosen.append(candidate)
    return tuple(chosen)


def generate(seed: int, per_family: int, chosen_families: list[str], held_out: HeldOut) -> list[ObjectSpec]:
    """``per_family`` new objects of each family, with their placements."""
    rng = np.random.default_rng(seed)
    objects = []
    for family in chosen_families:
        made = 0
        while made < per_family:
            obj = make_object(family, f"{family}_g{seed}_{made}", rng)
            if len(obj.spec.shape) > MAX_PARTS or held_out.nearest(obj.spec)[1] <= held_out.tolerance_m:
                continue
            objects.append(dataclasses.replace(obj.spec, placements=placements(rng)))
            made += 1
    return objects


def as_yaml(objects: list[ObjectSpec]) -> str:
    """The object file's text, keys without a value left out."""

    def drop_none(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: drop_none(v) for k, v in value.items() if v is not None}
        if isinstance(value, list):
            return [drop_none(v) for v in value]
        return value

    return yaml.safe_dump({"objects": [drop_none(to_plain(o)) for o in objects]}, sort_keys=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, required=True, help="seed of the objects and placements (the training data used 0)")
    parser.add_argument("--per-family", type=int, default=1, help="objects per family (default 1)")
    parser.add_argument("--families", default=None, help="comma-separated families (default: all)")
    parser.add_argument("--held-out", type=Path, default=HOUSEHOLD, help="objects the new ones must not resemble (default household.yaml)")
    parser.add_argument("--out", type=Path, required=True, help="the object file to write")
    parser.add_argument("--force", action="store_true", help="replace an existing --out")
    args = parser.parse_args(argv)
    known = list(families())
    chosen = args.families.split(",") if args.families else known
    unknown = sorted(set(chosen) - set(known))
    if unknown:
        parser.error(f"--families: unknown {', '.join(unknown)}; choose from {', '.join(known)}")
    if args.per_family < 1:
        parser.error("--per-family: give at least 1")
    if args.out.exists() and not args.force:
        parser.error(f"--out: {args.out} exists; pass --force to replace it")
    objects = generate(args.seed, args.per_family, chosen, HeldOut(load_objects(args.held_out).objects))
    args.out.write_text(as_yaml(objects))
    print(f"{len(objects)} objects, {len(objects) * PLACEMENTS_PER_OBJECT} trials -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
