"""Per-trial time outside robot motion, by stage: capture, predict, deproject, plan, log.

Runs trials of the built-in mock workcell with the driver executing instantly
(``driver.time_scale=0``), so what is left is the controller's own overhead. It also times, in
the same run, logging a trial's joint trajectories with per-sample ``log`` calls against the
columnar ``send_columns`` the recorder uses.

    .venv/bin/python benchmarks/trial_overhead.py [--trials N] [--objects FILE]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from rtgrasp_robot.config.objects import load_objects
from rtgrasp_robot.config.workcell import PROJECT_ROOT, load_workcell
from rtgrasp_robot.trials.journal import SessionDir
from rtgrasp_robot.trials.loop import TrialRunner, all_trials, build_workcell, go_home
from rtgrasp_robot.trials.operator import Operator

STAGES = ("capture", "predict", "deproject", "plan", "log")


def percentile(values: list[float], q: float) -> float:
    return float(np.percentile(np.array(values), q))


def time_logging_styles(q_rad: np.ndarray, repeats: int) -> tuple[float, float]:
    """Median seconds to log one trajectory per-sample and columnar."""
    import rerun as rr

    per_sample, columnar = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            rec = rr.RecordingStream("bench", recording_id=f"per-sample-{i}")
            rec.save(str(Path(tmp) / f"a{i}.rrd"))
            start = time.perf_counter()
            for k, q in enumerate(q_rad):
                rec.set_time("robot_time", duration=k * 0.001)
                rec.log("robot/q", rr.Scalars(q))
            rec.flush()
            per_sample.append(time.perf_counter() - start)
            rec.disconnect()

            rec = rr.RecordingStream("bench", recording_id=f"columnar-{i}")
            rec.save(str(Path(tmp) / f"b{i}.rrd"))
            start = time.perf_counter()
            rec.send_columns(
                "robot/q",
                indexes=[rr.TimeColumn("robot_time", duration=np.arange(len(q_rad)) * 0.001)],
                columns=rr.Scalars.columns(scalars=q_rad.reshape(-1)).partition([q_rad.shape[1]] * len(q_rad)),
            )
            rec.flush()
            columnar.append(time.perf_counter() - start)
            rec.disconnect()
    return statistics.median(per_sample), statistics.median(columnar)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--objects", type=Path, default=PROJECT_ROOT / "household.yaml")
    args = parser.parse_args()

    config = load_workcell({"driver": {"type": "mock", "time_scale": 0.0}}, "<benchmark>")
    cell = build_workcell(config, "<benchmark>")
    trials = all_trials(load_objects(args.objects))
    step = max(1, len(trials) // args.trials)
    chosen = trials[::step][: args.trials]
    durations: dict[str, list[float]] = {s: [] for s in STAGES}
    executed = 0
    first_plan_q = None
    with tempfile.TemporaryDirectory() as tmp:
        session = SessionDir.create(Path(tmp), "bench", {})
        runner = TrialRunner(cell, session, Operator(assume_yes=True, say=lambda text: None))
        with cell.camera, cell.driver:
            cell.driver.gripper_move(cell.driver.max_width_m)
            go_home(cell)
            for trial in chosen:
                outcome = runner.run(trial)
                if "execute" not in outcome.durations_s:
                    continue  # stopped before motion (e.g. no_grasp): not a full trial
                executed += 1
                for stage in STAGES:
                    durations[stage].append(outcome.durations_s.get(stage, 0.0))
        records = session.journal.records()
    print(f"trial overhead outside robot motion, {executed} full trials of {len(chosen)} "
          f"({args.objects.name}, every {step}th trial), mock driver at time_scale=0")
    print(f"{'stage':<10} {'median ms':>10} {'p95 ms':>8}")
    totals = [sum(durations[s][i] for s in STAGES) for i in range(executed)]
    for stage in STAGES:
        print(f"{stage:<10} {1000 * statistics.median(durations[stage]):>10.1f} {1000 * percentile(durations[stage], 95):>8.1f}")
    print(f"{'total':<10} {1000 * statistics.median(totals):>10.1f} {1000 * percentile(totals, 95):>8.1f}")

    camera = cell.camera
    obj = chosen[0].obj
    cell.scene.place(obj, chosen[0].placement)
    full, windowed = [], []
    with camera:
        for _ in range(5):
            start = time.perf_counter()
            camera._encode(*cell.scene.render(camera._origin_base, camera._dirs_base))
            full.append(time.perf_counter() - start)
            start = time.perf_counter()
            camera.capture()
            windowed.append(time.perf_counter() - start)
    print(f"\nsynthetic capture of '{obj.name}', 1280x720 (median of 5):")
    print(f"  ray-cast every pixel      {1000 * statistics.median(full):8.1f} ms")
    print(f"  cached table + object box {1000 * statistics.median(windowed):8.1f} ms")

    from rtgrasp_robot.planning.trajectory import plan_joint_motion

    home = np.array(config.robot.home_q_rad)
    trajectory = plan_joint_motion(home, home + 0.6, cell.robot.limits.scaled(0.3))
    q = np.vstack([trajectory.q_rad, trajectory.q_rad[::-1]])
    per_sample, columnar = time_logging_styles(q, repeats=5)
    print(f"\nlogging a {len(q)}-sample joint trajectory (median of 5):")
    print(f"  per-sample rr.log   {1000 * per_sample:8.1f} ms  ({1e6 * per_sample / len(q):.1f} us/sample)")
    print(f"  send_columns        {1000 * columnar:8.1f} ms  ({per_sample / columnar:.0f}x faster)")


if __name__ == "__main__":
    main()
