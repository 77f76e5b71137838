"""Hand-eye calibration in the simulated workcell: accuracy, solve time, and what it does to grasping.

1. Collects the automatic pose set (board rendered on the hand in MuJoCo, image noise) once,
   aimed with a rough camera pose 3 cm / 3 deg off the truth.
2. Accuracy against the sim camera's ground truth (calibration/sim.yaml): every method on the
   clean samples; then the chosen solution with 1 px corner noise (standard deviation per image
   coordinate) and 1 mm TCP position noise (RMS), over several seeds.
3. Solve time: the seven OpenCV solvers together, the refinement, and ``solve_hand_eye`` whole.
4. With ``--trials``: the geometric baseline over household.yaml with the ground-truth
   calibration, with the calibration written from the samples, and (the baseline) with the truth
   shifted by 2 cm, in the same run.

    .venv/bin/python benchmarks/handeye_calibration.py [--seeds 10] [--trials]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import rtgrasp_robot.workcell.backends  # noqa: F401 - fills the backend registries, as the command line does
from rtgrasp_robot.calibration.collect import collect_automatic
from rtgrasp_robot.calibration.poses import PoseSetRequest, generate_pose_set, rotation_about
from rtgrasp_robot.calibration.record import write_result
from rtgrasp_robot.calibration.solve import _opencv_solutions, refine, solve_hand_eye
from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, HOUSEHOLD_OBJECTS, builtin_file
from rtgrasp_robot.geometry.board import board_pose
from rtgrasp_robot.geometry.calibration_file import write_calibration
from rtgrasp_robot.geometry.transforms import make_transform, rotation_angle_rad
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.sim.mjcf import BoardPlacement
from rtgrasp_robot.trials.recovery import go_home
from rtgrasp_robot.workcell.build import build_workcell
from rtgrasp_robot.workcell.schema import load_workcell

TRUTH = builtin_file(BUILTIN_CALIBRATION)


def error(T, truth_T) -> tuple[float, float]:
    return float(np.linalg.norm(T[:3, 3] - truth_T[:3, 3]) * 1000), math.degrees(rotation_angle_rad(T[:3, :3], truth_T[:3, :3]))


def noisy(samples, board, K, seed: int, corner_px: float, pose_mm: float):
    rng = np.random.default_rng(seed)
    out = []
    for s in samples:
        corners = s.corners_px + rng.normal(0.0, corner_px, s.corners_px.shape)
        camera_T_board, rms = board_pose(s.ids, corners, board, K, np.zeros(5))
        base_T_tcp = s.base_T_tcp.copy()
        base_T_tcp[:3, 3] += rng.normal(0.0, pose_mm / 1000 / math.sqrt(3), 3)
        out.append(dataclasses.replace(s, base_T_tcp=base_T_tcp, corners_px=corners, camera_T_board=camera_T_board, reprojection_px=rms))
    return out


def success(objects: Path, logs: Path, overrides: list[str]) -> str:
    from rtgrasp_robot.cli.main import main

    assert main(["run", "--objects", str(objects), "--out", str(logs), *[arg for o in overrides for arg in ("--set", o)]]) == 0
    (session,) = [p for p in logs.iterdir() if p.is_dir()]
    records = SessionDir.open(session).journal.records()
    ok = sum(r.succeeded for r in records)
    return f"{100 * ok / len(records):.2f}% ({ok}/{len(records)})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--trials", action="store_true", help="also run household.yaml three times")
    args = parser.parse_args()

    config = load_workcell({"camera": {"type": "sim", "texture_variation": 4.0, "seed": 7}}, "<benchmark>")
    cell = build_workcell(config, "<benchmark>")
    he = config.handeye
    K = cell.calibration.intrinsics.matrix
    truth = cell.calibration.base_T_camera
    rough = truth @ make_transform(rotation_about([1.0, 2.0, 3.0], math.radians(3.0)), [0.03, -0.02, 0.02])
    start = time.perf_counter()
    request = PoseSetRequest.for_handeye(he, cell.calibration.intrinsics, base_T_fixed=rough, q_seed_rad=np.array(config.robot.home_q_rad))
    poses = generate_pose_set(cell.robot, cell.envelope, request)
    generate_s = time.perf_counter() - start
    start = time.perf_counter()
    with cell.camera, cell.driver:
        cell.world.show_board(BoardPlacement(he.board, True, tuple(map(tuple, he.tcp_T_mounted()))), cell.robot.fk(cell.driver.q_rad))
        go_home(cell)
        raw = collect_automatic(cell, poses, he.board, K, (0.0,) * 5, settle_s=0.05)
        go_home(cell)
    collect_s = time.perf_counter() - start
    samples = [s.as_sample() for s in raw if s.detection is not None]
    print(
        f"pose set: {len(poses)} poses in {generate_s:.2f} s; collection (motions, renders, detection): {collect_s:.1f} s; "
        f"{len(samples)}/{len(raw)} samples with the board"
    )

    result = solve_hand_eye(samples, he.board, K, np.zeros(5))
    print("\nclean samples (image noise only): error of base_T_camera against calibration/sim.yaml")
    print(f"{'method':<11} {'mm':>7} {'deg':>7} {'rms px':>7}")
    for c in result.candidates:
        t, r = error(c.result_T, truth)
        print(f"{('*' if c is result.best else ' ') + c.method:<11} {t:7.3f} {r:7.4f} {c.reprojection_rms_px:7.3f}")

    errs = []
    for seed in range(args.seeds):
        res = solve_hand_eye(noisy(samples, he.board, K, seed, 1.0, 1.0), he.board, K, np.zeros(5))
        errs.append((*error(res.best.result_T, truth), res.best.method, len(res.rejected)))
    t_mm, r_deg = [e[0] for e in errs], [e[1] for e in errs]
    print(
        f"\n1 px corner + 1 mm pose noise, {args.seeds} seeds: error median {statistics.median(t_mm):.2f} mm / {statistics.median(r_deg):.3f} deg, "
        f"max {max(t_mm):.2f} mm / {max(r_deg):.3f} deg; chosen: "
        + ", ".join(sorted({e[2] for e in errs}))
        + f"; samples rejected: {sum(e[3] for e in errs)}"
    )
    for seed in range(min(args.seeds, 3)):
        res = solve_hand_eye(noisy(samples, he.board, K, seed, 1.0, 1.0), he.board, K, np.zeros(5))
        linear = min((c for c in res.candidates if c.method != "refined"), key=lambda c: error(c.result_T, truth)[0])
        print(
            f"  seed {seed}: refined {error(res.best.result_T, truth)[0]:.2f} mm; best linear ({linear.method}) {error(linear.result_T, truth)[0]:.2f} mm"
        )

    def timed(fn, repeats: int = 5) -> float:
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            fn()
            times.append(time.perf_counter() - start)
        return 1000 * statistics.median(times)

    linear_ms = timed(lambda: _opencv_solutions("eye-to-hand", samples))
    best = result.best
    refine_ms = timed(lambda: refine("eye-to-hand", best.result_T, best.other_T, samples, he.board, K, np.zeros(5)))
    whole_ms = timed(lambda: solve_hand_eye(samples, he.board, K, np.zeros(5)))
    print(
        f"\nsolve time ({len(samples)} samples, median of 5): 7 OpenCV solvers {linear_ms:.1f} ms; refinement {refine_ms:.1f} ms; "
        f"solve_hand_eye (all + residuals + outlier test) {whole_ms:.1f} ms"
    )

    if args.trials:
        objects = builtin_file(HOUSEHOLD_OBJECTS)
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            estimate = write_result(
                tmp / "estimate.yaml",
                name="estimate",
                result=result,
                board=he.board,
                intrinsics=cell.calibration.intrinsics,
                distortion=(0.0,) * 5,
                crop=None,
                samples_dir="-",
                date="-",
            )
            shifted = write_calibration(
                tmp / "shifted.yaml",
                name="shifted",
                base_T_camera=make_transform(np.eye(3), [0.02, 0.0, 0.0]) @ truth,
                intrinsics=cell.calibration.intrinsics,
                distortion=(0.0,) * 5,
            )
            print("\ngeometric baseline over household.yaml (MuJoCo world; the sim camera always at calibration/sim.yaml):")
            print(f"  ground-truth calibration:       {success(objects, tmp / 'a', [])}")
            print(
                f"  calibration from the samples:   {success(objects, tmp / 'b', [f'camera.calibration={estimate}', f'camera.truth={TRUTH}'])}"
            )
            print(
                f"  ground truth shifted 2 cm in x: {success(objects, tmp / 'c', [f'camera.calibration={shifted}', f'camera.truth={TRUTH}'])}"
            )


if __name__ == "__main__":
    main()
