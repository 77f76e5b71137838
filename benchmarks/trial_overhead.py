"""Per-trial time outside robot motion, by stage: capture, predict, deproject, plan, log.

Runs trials of the built-in simulated workcell. ``execute`` (the simulated motion and its
physics, which on hardware is robot time) is reported apart from the overhead. In the same run
it times three baselines: rendering the whole frame and cutting the crop against rendering the
crop alone (what a trial does), ray-casting every pixel against the kinematic world's windowed
render, and logging a joint trajectory with per-sample ``log`` calls against ``send_columns``.

    .venv/bin/python benchmarks/trial_overhead.py [--trials N] [--world mujoco|kinematic]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import rtgrasp_robot.workcell.backends  # noqa: F401 - fills the backend registries, as the command line does
from rtgrasp_robot.config.builtin import HOUSEHOLD_OBJECTS, builtin_file
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.rgbd import crop_frame
from rtgrasp_robot.trials.listing import all_trials
from rtgrasp_robot.trials.loop import TrialRunner
from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.trials.recovery import go_home
from rtgrasp_robot.workcell.build import build_workcell
from rtgrasp_robot.workcell.schema import load_workcell

STAGES = ("capture", "predict", "deproject", "plan", "log")


def ms(values: list[float], q: float | None = None) -> float:
    return 1000 * (statistics.median(values) if q is None else float(np.percentile(values, q)))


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


def _load() -> str:
    """The 1, 5 and 15 minute load averages, as uptime prints them (the machine may be shared)."""
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=40)
    parser.add_argument("--world", default="mujoco", choices=["mujoco", "kinematic"])
    parser.add_argument("--objects", type=Path, default=builtin_file(HOUSEHOLD_OBJECTS))
    args = parser.parse_args()

    config = load_workcell({"driver": {"type": "mock", "time_scale": 0.0, "world": {"type": args.world}}}, "<benchmark>")
    cell = build_workcell(config, "<benchmark>")
    trials = all_trials(load_objects(args.objects))
    step = max(1, len(trials) // args.trials)
    chosen = trials[::step][: args.trials]
    start_load = _load()
    durations: dict[str, list[float]] = {s: [] for s in STAGES + ("execute",)}
    with tempfile.TemporaryDirectory() as tmp:
        session = SessionDir.create(Path(tmp), "bench", {})
        runner = TrialRunner(cell, session, Operator(assume_yes=True, say=lambda text: None))
        with cell.camera, cell.driver:
            cell.driver.gripper_move(cell.driver.max_width_m)
            go_home(cell)
            for trial in chosen:
                outcome = runner.run(trial)
                if "execute" not in outcome.durations_s:
                    continue  # stopped before motion (no_grasp): not a full trial
                for stage, times_s in durations.items():
                    times_s.append(outcome.durations_s.get(stage, 0.0))
    n = len(durations["plan"])
    print(f"load average at the start {start_load}, after the trials {_load()}")
    print(
        f"trial time by stage, {n} full trials of {len(chosen)} ({args.objects.name}, every {step}th), "
        f"{args.world} world, mock driver at time_scale=0"
    )
    print(f"{'stage':<10} {'median ms':>10} {'p95 ms':>8}")
    for stage in STAGES:
        print(f"{stage:<10} {ms(durations[stage]):>10.1f} {ms(durations[stage], 95):>8.1f}")
    totals = [sum(durations[s][i] for s in STAGES) for i in range(n)]
    print(f"{'overhead':<10} {ms(totals):>10.1f} {ms(totals, 95):>8.1f}")
    print(f"{'execute':<10} {ms(durations['execute']):>10.1f} {ms(durations['execute'], 95):>8.1f}   (simulated motion and physics)")

    obj, placement = chosen[0].obj, chosen[0].placement
    home_tcp = cell.robot.fk(np.array(config.robot.home_q_rad))
    cell.world.place(obj, placement, home_tcp, 0.08)
    renders = []
    for _ in range(10):
        start = time.perf_counter()
        cell.world.render(cell.calibration)
        renders.append(time.perf_counter() - start)
    print(f"\n{args.world} render of one 1280x720 RGB-D frame: {ms(renders):.1f} ms median of 10")
    whole, alone = [], []
    with cell.camera as camera:
        for _ in range(10):  # interleaved, so both see the same load
            start = time.perf_counter()
            crop_frame(camera.capture(), cell.crop, cell.calibration.intrinsics)
            whole.append(time.perf_counter() - start)
            start = time.perf_counter()
            camera.capture_crop(cell.crop, cell.calibration.intrinsics)
            alone.append(time.perf_counter() - start)
    c = cell.crop
    print(
        f"capture of the {c.width_px}x{c.height_px} crop (median of 10, interleaved): the whole frame rendered and cut "
        f"{ms(whole):.1f} ms, the crop alone (the trial's capture) {ms(alone):.1f} ms"
    )

    kinematic = build_workcell(load_workcell({"driver": {"world": {"type": "kinematic"}}}, "<benchmark>"), "<benchmark>")
    kinematic.world.place(obj, placement, home_tcp, 0.08)
    full, windowed = [], []
    for _ in range(5):
        start = time.perf_counter()
        kinematic.world.render_full(kinematic.calibration)
        full.append(time.perf_counter() - start)
        start = time.perf_counter()
        kinematic.world.render(kinematic.calibration)
        windowed.append(time.perf_counter() - start)
    print(
        f"kinematic render of '{obj.name}' (median of 5): ray-cast every pixel {ms(full):.1f} ms, "
        f"cached table + object box {ms(windowed):.1f} ms"
    )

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
