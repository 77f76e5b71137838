"""``dataset sim`` throughput (images/s, end to end and per stage), the objects' size in the
400x400 crop, and (``--physics``) how often the ground-truth grasps lift the object in MuJoCo.

    OMP_NUM_THREADS=1 MUJOCO_GL=egl .venv/bin/python benchmarks/dataset_sim.py \
        [--objects-per-category 2] [--images-per-object 6] [--workers 1] [--depth] [--physics 3]

The physics check executes each of an object's first positives (and non-forbidden negatives) the
way the mock driver's session does: the hand comes down vertically to the TCP height ``run``
would choose, closes with 20 N, lifts 15 cm and holds 1 s; a grasp lifts when the object is
5 cm above its rest height at the end.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

import rtgrasp_robot.workcell.backends  # noqa: F401 - fills the registries, as the command line does
from rtgrasp_robot.cameras.sim.sim_camera import add_realism
from rtgrasp_robot.dataset.sim_catalogue import families, make_object
from rtgrasp_robot.dataset.sim_cornell import (
    ObjectTask,
    RealismRanges,
    SimSettings,
    draw_object,
    draw_realism,
    image_rects,
    write_point_cloud,
    write_sim_dataset,
)
from rtgrasp_robot.dataset.sim_grasps import Grasp, object_grasps
from rtgrasp_robot.dataset.sim_held_out import HeldOut
from rtgrasp_robot.dataset.sim_inputs import workcell_inputs
from rtgrasp_robot.dataset.sim_render import SceneRenderer
from rtgrasp_robot.geometry.transforms import invert, make_transform, top_down_rotation
from rtgrasp_robot.objects.object_set import Placement
from rtgrasp_robot.sim.hand_rules import impossible_grasp

LIFT_M = 0.05


def stage_split(inputs, images_per_object: int, depth: bool) -> dict[str, list[float]]:
    """Seconds per image of each stage, one object per family, in this process."""
    import cv2

    held_out = HeldOut(inputs.held_out)
    times: dict[str, list[float]] = defaultdict(list)
    renderer = SceneRenderer(inputs.window.calibration, inputs.base_T_table, inputs.base_T_tcp)
    camera_T_base = invert(inputs.window.calibration.base_T_camera)
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        for index, family in enumerate(families()):
            t0 = time.perf_counter()
            obj, grasps, _, _ = draw_object(ObjectTask(index, family, f"{family}_000", 100), 0, held_out)
            t1 = time.perf_counter()
            renderer.load(obj.spec)
            t2 = time.perf_counter()
            times["draw + held-out + grasp check (per object)"].append((t1 - t0) / images_per_object)
            times["build the MuJoCo model (per object)"].append((t2 - t1) / images_per_object)
            for k in range(images_per_object):
                placement = Placement(
                    x=float(rng.uniform(-0.12, 0.12)), y=float(rng.uniform(-0.12, 0.12)), yaw=float(rng.uniform(-math.pi, math.pi))
                )
                t0 = time.perf_counter()
                clean, base_T_object = renderer.render(placement)
                t1 = time.perf_counter()
                realism = draw_realism(rng, RealismRanges())
                frame = add_realism(clean, realism, np.random.default_rng(realism.seed))
                t2 = time.perf_counter()
                image_rects(grasps, clean.depth_m, base_T_object, camera_T_base, inputs.window)
                t3 = time.perf_counter()
                cv2.imwrite(str(Path(tmp) / f"{family}{k}.png"), frame.color_rgb[:, :, ::-1])
                t4 = time.perf_counter()
                times["render colour + depth"].append(t1 - t0)
                times["realism (noise, holes, light)"].append(t2 - t1)
                times["rectangles"].append(t3 - t2)
                times["write png + rectangles"].append(t4 - t3)
                if depth:
                    write_point_cloud(Path(tmp) / f"{family}{k}.txt", frame.depth_m, inputs.window)
                    times["write point cloud (--depth)"].append(time.perf_counter() - t4)
    renderer.close()
    return times


def lifts(world, spec, g: Grasp) -> bool:
    """Execute one grasp in the MuJoCo world, as the mock driver's session does; whether the
    honest judge counts it a success (lifted, no collision, and a grasp the hand can make)."""
    rotation = top_down_rotation(g.closing_yaw_rad)
    x, y = world.base_T_table[0, 3] + g.centre_xy_m[0], world.base_T_table[1, 3] + g.centre_xy_m[1]
    world.place(spec, Placement(x=0.0, y=0.0, yaw=0.0), make_transform(rotation, [x, y, g.tcp_z_m + 0.1]), 0.08)
    dt, steps = world.sample_period_s, int(0.5 / world.sample_period_s)
    down = np.array([make_transform(rotation, [x, y, z]) for z in np.linspace(g.tcp_z_m + 0.1, g.tcp_z_m, steps)])
    world.follow(np.arange(steps) * dt, down)
    t = steps * dt
    width_m, duration_s = world.close_fingers(20.0, 0.1, t)
    t += duration_s
    up = np.array([make_transform(rotation, [x, y, z]) for z in np.linspace(g.tcp_z_m, g.tcp_z_m + 0.15, steps)])
    world.follow(t + np.arange(steps) * dt, up)
    world.wait(1.0, t + steps * dt)
    honest = impossible_grasp(world.grasp_snapshot().hand, width_m) is None
    return world.object_lift_m() >= LIFT_M and world.evidence.collision is None and honest


def physics_check(inputs, per_family: int) -> None:
    """Lift rate of positives and of the negatives that are not merely forbidden, per family."""
    from rtgrasp_robot.sim.mujoco_world import MujocoWorld, MujocoWorldConfig

    world = MujocoWorld(inputs.base_T_table, inputs.calibration, MujocoWorldConfig())
    total = [0, 0]
    print(f"\nphysics: up to 4 positives and 2 non-forbidden negatives of {per_family} objects per family")
    for family in families():
        pos, neg = [0, 0], [0, 0]
        for k in range(per_family):
            rng = np.random.default_rng(1000 + k)
            obj = make_object(family, f"{family}_{k}", rng)
            grasps = object_grasps(obj, rng)
            for g in grasps.positives[:4]:
                pos[0] += lifts(world, obj.spec, g)
                pos[1] += 1
            for g in [g for g in grasps.negatives if not g.forbidden][:2]:
                neg[0] += lifts(world, obj.spec, g)
                neg[1] += 1
        total[0] += pos[0]
        total[1] += pos[1]
        print(f"  {family:12s} positives lifted {pos[0]:2d}/{pos[1]:2d}   negatives lifted {neg[0]}/{neg[1]}")
    print(f"  all positives: {total[0]}/{total[1]} = {100 * total[0] / total[1]:.1f}%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects-per-category", type=int, default=2)
    parser.add_argument("--images-per-object", type=int, default=6)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--depth", action="store_true")
    parser.add_argument("--physics", type=int, default=0, metavar="N", help="also check N objects per family in MuJoCo")
    args = parser.parse_args()
    inputs, _ = workcell_inputs()
    settings = SimSettings(
        families=tuple(families()),
        objects_per_family=args.objects_per_category,
        images_per_object=args.images_per_object,
        workers=args.workers,
        depth=args.depth,
    )
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        manifest = write_sim_dataset(Path(tmp) / "sim", settings, inputs, progress=False)
        elapsed = time.perf_counter() - start
    images = manifest["images"]
    print(
        f"dataset sim: {images} images of {len(manifest['objects'])} objects ({len(families())} categories) in {elapsed:.1f} s "
        f"with {args.workers} worker(s): {images / elapsed:.2f} images/s"
    )
    for stage, seconds in stage_split(inputs, args.images_per_object, args.depth).items():
        print(f"  {stage:45s} {1000 * statistics.mean(seconds):6.1f} ms/image")
    extents = defaultdict(list)
    for entry in manifest["objects"]:
        extents[entry["family"]] += [image["extent_px"] for image in entry["images"]]
    every = [e for values in extents.values() for e in values]
    print(f"object extent in the 400x400 crop [px]: median {statistics.median(every):.0f}, min {min(every)}, max {max(every)}")
    print("  " + ", ".join(f"{family} {statistics.median(values):.0f}" for family, values in sorted(extents.items())))
    if args.physics:
        physics_check(inputs, args.physics)


if __name__ == "__main__":
    main()
