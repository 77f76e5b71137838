"""IK success rate and solve time on fixed-seed targets, against frankik (analytic) in the same run.

Two target sets, each solved from the home configuration (the arm's usual current state):

- top-down grasps: x 0.3-0.7 m, y +-0.3 m, z 0.02-0.30 m above the table, any yaw;
- random reachable 6-DoF poses: FK of uniform random configurations inside the joint limits
  (minus the solver's 0.02 rad margin, so every target has an in-margin solution).

A solve succeeds when FK of the returned configuration is within 0.1 mm and 1 mrad of the target
and inside the joint limits. frankik takes the flange pose; the TCP sits 0.1034 m along the
flange's z, turned -pi/4 about it, so ``base_T_flange = base_T_tcp @ inv(flange_T_tcp)``. Its
joint-7 angle is searched over the full range (``FrankaKinematics.inverse`` with
``q7_sample_interval=360`` degrees, 60 samples, ``global_solution=True``).

Our solver runs twice on the same targets, with each closed-form core behind the same
``solve_ik`` contract (the closest valid solution wins, 0.02 rad inside the limits, within
tolerance): ``ours`` with the numpy closed form (``planning/analytic_ik.py``) and ``ours+fik``
with frankik's. Each solution's joint distance from home is compared with the closest in-margin
solution on a 720-angle joint-7 grid over every branch of the numpy closed form.

    pip install -e ".[bench]"      # frankik, the reference and the second core
    .venv/bin/python benchmarks/ik.py [--targets 10000] [--robot panda|fr3] [--no-reference] [--baseline]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np
from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.errors import UnreachableError
from rtgrasp_robot.geometry.transforms import make_transform, rotation_angle_rad, top_down_rotation
from rtgrasp_robot.planning.analytic_ik import franka_ik, within_limits
from rtgrasp_robot.planning.ik import IkSettings, solve_ik
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.workcell.schema import PANDA_HOME_Q_RAD

POSITION_TOL_M = 1e-4
ROTATION_TOL_RAD = 1e-3
Q7_SPAN_DEG = 360.0
"""frankik samples joint 7 over this span [deg]: the full range (its default, 40, solves only ~40%)."""
Q7_SAMPLES = 60
FLANGE_T_TCP = FRANKA_HAND.flange_T_tcp()


def top_down_targets(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Top-down TCP poses over the table (table top at z = 0)."""
    return [
        make_transform(
            top_down_rotation(rng.uniform(-math.pi, math.pi)), [rng.uniform(0.3, 0.7), rng.uniform(-0.3, 0.3), rng.uniform(0.02, 0.30)]
        )
        for _ in range(n)
    ]


def random_targets(robot, rng: np.random.Generator, n: int, margin_rad: float) -> list[np.ndarray]:
    """FK of random in-limit configurations."""
    low, high = robot.limits.q_min_rad + margin_rad, robot.limits.q_max_rad - margin_rad
    return [robot.fk(rng.uniform(low, high)) for _ in range(n)]


def accurate(robot, q: np.ndarray, target: np.ndarray) -> bool:
    reached = robot.fk(q)
    inside = np.all(q >= robot.limits.q_min_rad - 1e-9) and np.all(q <= robot.limits.q_max_rad + 1e-9)
    return bool(
        inside
        and np.linalg.norm(reached[:3, 3] - target[:3, 3]) < POSITION_TOL_M
        and rotation_angle_rad(reached[:3, :3], target[:3, :3]) < ROTATION_TOL_RAD
    )


def run_ours(robot, targets: list[np.ndarray], home: np.ndarray, settings: IkSettings) -> tuple[float, np.ndarray, np.ndarray]:
    """Success rate, solve times [s] and each solution's joint distance from ``home`` [rad] (nan: failed)."""
    ok, times, distances = 0, [], []
    for target in targets:
        start = time.perf_counter()
        try:
            q = solve_ik(robot, target, home, settings=settings).q_rad
        except UnreachableError:
            q = None
        times.append(time.perf_counter() - start)
        good = q is not None and accurate(robot, q, target)
        ok += good
        distances.append(float(np.linalg.norm(q - home)) if good else math.nan)
    return ok / len(targets), np.array(times), np.array(distances)


def closest_possible(robot, targets: list[np.ndarray], home: np.ndarray, margin_rad: float, samples: int = 720) -> np.ndarray:
    """The joint distance from ``home`` of the closest in-margin solution on a fine joint-7 grid
    (every branch of the closed form at ``samples`` angles) [rad] (nan: none)."""
    low, high = robot.limits.q_min_rad + margin_rad, robot.limits.q_max_rad - margin_rad
    grid = np.linspace(low[6], high[6], samples)
    best = []
    for target in targets:
        candidates = within_limits(franka_ik(target @ robot.tcp_T_flange, grid), low, high)
        best.append(float(np.linalg.norm(candidates - home, axis=1).min()) if len(candidates) else math.nan)
    return np.array(best)


def run_frankik(robot, targets: list[np.ndarray], home: np.ndarray) -> tuple[float, np.ndarray]:
    import frankik

    kinematics = frankik.FrankaKinematics(robot.name)
    tcp_T_flange = np.linalg.inv(FLANGE_T_TCP)
    ok, times = 0, []
    for target in targets:
        flange = target @ tcp_T_flange
        start = time.perf_counter()
        q = kinematics.inverse(flange, q0=home, global_solution=True, q7_sample_interval=Q7_SPAN_DEG, q7_sample_size=Q7_SAMPLES)
        times.append(time.perf_counter() - start)
        ok += q is not None and accurate(robot, np.asarray(q), target)
    return ok / len(targets), np.array(times)


def describe(name: str, rate: float, times: np.ndarray) -> str:
    ms = times * 1000
    return (
        f"  {name:<9} success {rate * 100:7.3f}%  median {np.median(ms):.3f} ms  p95 {np.percentile(ms, 95):.3f} ms  "
        f"p99 {np.percentile(ms, 99):.3f} ms  max {ms.max():.2f} ms"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10_000)
    parser.add_argument("--robot", default="panda", choices=("panda", "fr3"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-reference", action="store_true", help="skip frankik, both as the reference and as our closed-form core")
    parser.add_argument(
        "--baseline",
        action="store_true",
        help="also run the descent-only solver, and compare each solution's distance from home with the closest possible",
    )
    args = parser.parse_args()
    robot = load_robot(args.robot)
    home = np.array(PANDA_HOME_Q_RAD)
    settings = IkSettings()
    sets = {
        "top-down": top_down_targets(np.random.default_rng(args.seed), args.targets),
        "random": random_targets(robot, np.random.default_rng(args.seed + 1), args.targets, settings.limit_margin_rad),
    }
    print(
        f"IK on {args.robot}, {args.targets} targets per set, seed {args.seed}; success = within {POSITION_TOL_M * 1000:g} mm and {ROTATION_TOL_RAD * 1000:g} mrad"
    )
    cores = ["numpy"] + ([] if args.no_reference else ["frankik"])
    for name, targets in sets.items():
        print(f"{name}:")
        best = closest_possible(robot, targets, home, settings.limit_margin_rad)
        runs = {}
        for core in cores:
            label = "ours" if core == "numpy" else "ours+fik"
            runs[label] = run_ours(robot, targets, home, replace(settings, closed_form=core))
            print(describe(label, runs[label][0], runs[label][1]) + f"  (closed form: {core})")
        if args.baseline:
            runs["descent"] = run_ours(robot, targets, home, replace(settings, joint7_samples=0))
            print(describe("descent", *runs["descent"][:2]) + "  (descents only, the solver before the closed form)")
        for label, (_, _, d) in runs.items():
            excess = d - best
            print(
                f"  {label:<9} distance from home: mean {np.nanmean(d):.3f} rad; within 0.05 rad of the closest on a "
                f"720-angle joint-7 grid: {np.nanmean(excess < 0.05) * 100:.2f}%, excess p99 {np.nanpercentile(excess, 99):.3f} rad"
            )
        if not args.no_reference:
            ref_rate, ref_times = run_frankik(robot, targets, home)
            print(describe("frankik", ref_rate, ref_times))
            times, fik_times = runs["ours"][1], runs["ours+fik"][1]
            print(
                f"  ours / frankik: median x{np.median(times) / np.median(ref_times):.2f}, p99 x{np.percentile(times, 99) / np.percentile(ref_times, 99):.2f}"
            )
            print(
                f"  ours / ours+fik: median x{np.median(times) / np.median(fik_times):.2f}, p95 x{np.percentile(times, 95) / np.percentile(fik_times, 95):.2f}"
            )


if __name__ == "__main__":
    main()
