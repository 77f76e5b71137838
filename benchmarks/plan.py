"""Full pick-plan time (IK, straight approach and lift, Ruckig, every check) on fixed-seed grasps,
and an independent audit of every plan that came back.

Grasps are top-down in the workspace (x 0.3-0.7 m, y +-0.3 m, any yaw), with the TCP
``--z-min`` to 0.30 m above the table (default 0.012 m: the lowest height at which the URDF's
finger pads clear the table by the collision margin), planned from home at the workcell's
default speed scale. The audit re-checks each returned plan, outside the planner:

- every trajectory, sampled at 1 kHz, within the position, velocity, acceleration and jerk limits
  scaled by the speed factor; the first sample equal to the state the motion starts from, the
  last one at rest (zero velocity and acceleration);
- no collision (table or self) at every ``--audit-period-ms`` sample (default 1 ms: every sample);
- the approach and the lift within 5 mm of their vertical segment and 1 deg of the grasp
  orientation, at every sample.

    .venv/bin/python benchmarks/plan.py [--plans 10000] [--robot panda|fr3] [--audit-period-ms 1]
"""

from __future__ import annotations

import argparse
import math
import time
from collections import Counter

import numpy as np
from tqdm import tqdm

import rtgrasp_robot.workcell.backends  # noqa: F401 - fills the backend registries, as the command line does
from rtgrasp_robot.errors import PlanningError, TrajectoryLimitError
from rtgrasp_robot.geometry.deprojection import GraspTarget
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.planning.cartesian import path_deviation
from rtgrasp_robot.planning.collision import CollisionChecker
from rtgrasp_robot.planning.pick import PickSettings, plan_pick
from rtgrasp_robot.planning.trajectory_checks import check_limits
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.workcell.build_context import safety_envelope
from rtgrasp_robot.workcell.schema import PANDA_HOME_Q_RAD, WorkcellConfig


def grasp(rng: np.random.Generator, z_min_m: float) -> GraspTarget:
    x, y, z, yaw = rng.uniform(0.3, 0.7), rng.uniform(-0.3, 0.3), rng.uniform(z_min_m, 0.30), rng.uniform(-math.pi, math.pi)
    return GraspTarget(make_transform(top_down_rotation(yaw), [x, y, z]), np.array([x, y, z + 0.02]), yaw, 0.8, 200.0, 200.0)


def audit(plan, robot, collisions: CollisionChecker, settings: PickSettings, period_s: float) -> list[str]:
    """Every problem an independent re-check finds in a plan."""
    problems = []
    limits = robot.limits.scaled(settings.speed_scale)
    previous_goal = None
    for trajectory in plan.trajectories:
        try:
            check_limits(trajectory, limits, previous_goal if previous_goal is not None else trajectory.start_rad)
        except (TrajectoryLimitError, PlanningError) as err:
            problems.append(f"limits: {err}")
        if np.any(trajectory.dq_rad_s[-1] != 0) or np.any(trajectory.ddq_rad_s2[-1] != 0):
            problems.append(f"'{trajectory.name}' does not end at rest")
        try:
            collisions.check_trajectory(trajectory, period_s)
        except PlanningError as err:
            problems.append(f"collision: {err}")
        path = plan.paths.get(trajectory.name)
        if path is not None:
            position, rotation, _ = path_deviation(robot, trajectory, path, period_s)
            if position > 0.005 or rotation > math.radians(1.0):
                problems.append(f"'{trajectory.name}' deviates {position * 1000:.2f} mm, {math.degrees(rotation):.2f} deg")
        previous_goal = trajectory.goal_rad
    return problems


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plans", type=int, default=10_000)
    parser.add_argument("--robot", default="panda", choices=("panda", "fr3"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--z-min", type=float, default=0.012, help="lowest TCP height above the table [m]")
    parser.add_argument("--audit-period-ms", type=float, default=1.0)
    parser.add_argument("--no-audit", action="store_true")
    args = parser.parse_args()
    robot = load_robot(args.robot)
    home = np.array(PANDA_HOME_Q_RAD)
    config = WorkcellConfig()
    envelope = safety_envelope(config)
    settings = PickSettings(speed_scale=config.motion.speed_scale)
    audit_collisions = CollisionChecker(robot, envelope.table, table_margin_m=0.0)
    rng = np.random.default_rng(args.seed)
    targets = [grasp(rng, args.z_min) for _ in range(args.plans)]
    plan_pick(robot, targets[0], home, home, envelope, settings)  # warm the caches

    times, outcomes, problems, examples = [], Counter(), Counter(), []
    worst_deviation_m = 0.0
    for target in tqdm(targets, desc="plans", unit="plan"):
        start = time.perf_counter()
        try:
            plan = plan_pick(robot, target, home, home, envelope, settings)
        except PlanningError as err:
            times.append(time.perf_counter() - start)
            outcomes[type(err).__name__ + (f"({err.why})" if hasattr(err, "why") else "")] += 1
            if len(examples) < 5:
                p = target.base_T_grasp[:3, 3]
                examples.append(f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, yaw {target.yaw_rad:+.2f} rad: {err}")
            continue
        times.append(time.perf_counter() - start)
        outcomes["planned"] += 1
        if not args.no_audit:
            for problem in audit(plan, robot, audit_collisions, settings, args.audit_period_ms / 1000):
                problems[problem.split(":")[0]] += 1
            for name, path in plan.paths.items():
                trajectory = next(t for t in plan.trajectories if t.name == name)
                worst_deviation_m = max(worst_deviation_m, path_deviation(robot, trajectory, path, 0.001)[0])
    ms = np.array(times) * 1000
    print(
        f"pick plans on {args.robot}: {args.plans} grasps, seed {args.seed}, TCP {args.z_min:g}-0.30 m above the table, speed scale {settings.speed_scale}"
    )
    print(f"  outcomes: {dict(outcomes)}")
    for example in examples:
        print(f"    refused {example}")
    print(
        f"  plan time: median {np.median(ms):.2f} ms, p95 {np.percentile(ms, 95):.2f} ms, p99 {np.percentile(ms, 99):.2f} ms, max {ms.max():.1f} ms"
    )
    if not args.no_audit:
        print(
            f"  audit of {outcomes['planned']} plans at {args.audit_period_ms:g} ms: {sum(problems.values())} problems {dict(problems)}; "
            f"worst straight-line deviation {worst_deviation_m * 1000:.4f} mm"
        )


if __name__ == "__main__":
    main()
