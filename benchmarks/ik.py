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

Solvers, interleaved target by target (so the machine's load falls alike on all):

- ``ours``: ``solve_ik``'s default, the compiled branch and bound over joint 7
  (``planning/ik_closest.py``), 0.02 rad inside the limits, within tolerance;
- ``coarse``: the same with its first joint-7 grid only (``closest_tolerance_rad=inf``): the
  difference of the two is the cost of the extra search;
- ``sampled``: the sampled search before it (``closed_form="auto"``: frankik's core on the Panda,
  numpy's on the FR3);
- ``descent`` (``--baseline``): descents only, no closed form;
- ``frankik``: frankik's own ``inverse``, the timing reference.

Each solution's joint distance from home is compared with the closest in-margin solution on a
720-angle joint-7 grid over every branch of the numpy closed form (the reference check): a
solution within 0.05 rad of it counts as the closest.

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


def solve_all(robot, targets: list[np.ndarray], home: np.ndarray, solvers: dict) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each solver on each target, interleaved target by target so that the machine's load falls
    alike on all of them.

    Returns:
        By solver name: (solve times [s], joint distance of each solution from ``home`` [rad], nan
        where it failed: unreachable, or off the target or outside the limits).
    """
    times = {name: [] for name in solvers}
    distances = {name: [] for name in solvers}
    for target in targets:
        for name, solve in solvers.items():
            start = time.perf_counter()
            q = solve(target)
            times[name].append(time.perf_counter() - start)
            good = q is not None and accurate(robot, np.asarray(q), target)
            distances[name].append(float(np.linalg.norm(np.asarray(q) - home)) if good else math.nan)
    return {name: (np.array(times[name]), np.array(distances[name])) for name in solvers}


def ours(robot, home: np.ndarray, settings: IkSettings):
    def solve(target: np.ndarray):
        try:
            return solve_ik(robot, target, home, settings=settings).q_rad
        except UnreachableError:
            return None

    return solve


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


def frankik_inverse(robot, home: np.ndarray):
    import frankik

    kinematics = frankik.FrankaKinematics(robot.name)
    tcp_T_flange = np.linalg.inv(FLANGE_T_TCP)

    def solve(target: np.ndarray):
        return kinematics.inverse(
            target @ tcp_T_flange, q0=home, global_solution=True, q7_sample_interval=Q7_SPAN_DEG, q7_sample_size=Q7_SAMPLES
        )

    return solve


def describe(name: str, times: np.ndarray, distances: np.ndarray, best: np.ndarray | None) -> str:
    ms = times * 1000
    line = (
        f"  {name:<9} success {np.mean(np.isfinite(distances)) * 100:7.3f}%  median {np.median(ms):.3f} ms  "
        f"p95 {np.percentile(ms, 95):.3f} ms  p99 {np.percentile(ms, 99):.3f} ms  max {ms.max():.2f} ms"
    )
    if best is not None:
        excess = distances - best
        line += (
            f"\n  {'':<9} distance from home: mean {np.nanmean(distances):.3f} rad; within 0.05 rad of the closest on a "
            f"720-angle joint-7 grid: {np.mean(excess < 0.05) * 100:.2f}%, excess p99 {np.nanpercentile(excess, 99):.3f} rad, "
            f"max {np.nanmax(excess):.3f} rad"
        )
    return line


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--targets", type=int, default=10_000)
    parser.add_argument("--robot", default="panda", choices=("panda", "fr3"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--no-reference", action="store_true", help="skip frankik (the timing reference and the sampled search's core on the Panda)"
    )
    parser.add_argument("--baseline", action="store_true", help="also run the descent-only solver (no closed form)")
    args = parser.parse_args()
    robot = load_robot(args.robot)
    home = np.array(PANDA_HOME_Q_RAD)
    settings = IkSettings()
    sets = {
        "top-down": top_down_targets(np.random.default_rng(args.seed), args.targets),
        "random": random_targets(robot, np.random.default_rng(args.seed + 1), args.targets, settings.limit_margin_rad),
    }
    sampled_core = "numpy" if args.no_reference else "auto"
    solvers = {
        "ours": ours(robot, home, settings),
        "coarse": ours(robot, home, replace(settings, closest_tolerance_rad=math.inf)),
        "sampled": ours(robot, home, replace(settings, closed_form=sampled_core)),
    }
    if args.baseline:
        solvers["descent"] = ours(robot, home, replace(settings, joint7_samples=0))
    if not args.no_reference:
        solvers["frankik"] = frankik_inverse(robot, home)
    notes = {
        "ours": "(the default: compiled branch and bound over joint 7)",
        "coarse": "(the same, its first grid only: no refinement)",
        "sampled": f"(the sampled search before it, closed form {sampled_core})",
        "descent": "(descents only, the solver before the closed form)",
        "frankik": "(frankik's own inverse, 60 joint-7 samples over the full range)",
    }
    for solve in solvers.values():  # import and compile before timing
        solve(sets["top-down"][0])
    print(
        f"IK on {args.robot}, {args.targets} targets per set, seed {args.seed}; success = within {POSITION_TOL_M * 1000:g} mm and "
        f"{ROTATION_TOL_RAD * 1000:g} mrad and inside the limits; solvers interleaved target by target"
    )
    for name, targets in sets.items():
        print(f"{name}:")
        best = closest_possible(robot, targets, home, settings.limit_margin_rad)
        results = solve_all(robot, targets, home, solvers)
        for label, (times, distances) in results.items():
            print(describe(label, times, distances, None if label == "frankik" else best) + f"  {notes[label]}")
        median = {label: float(np.median(times)) for label, (times, _) in results.items()}
        print(
            f"  the extra search (ours over coarse): median x{median['ours'] / median['coarse']:.2f}, "
            f"+{(median['ours'] - median['coarse']) * 1000:.3f} ms"
        )
        if "frankik" in median:
            print(
                f"  ours / frankik: median x{median['ours'] / median['frankik']:.2f}; sampled / frankik: x{median['sampled'] / median['frankik']:.2f}"
            )
            times, distances = results["frankik"]
            solved = np.isfinite(distances)
            if not solved.all():
                print(
                    f"  on the {solved.sum()} targets frankik solved: ours median {np.median(results['ours'][0][solved]) * 1000:.3f} ms, "
                    f"frankik's {np.median(times[solved]) * 1000:.3f} ms"
                )


if __name__ == "__main__":
    main()
