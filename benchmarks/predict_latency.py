"""Latency of the rtgrasp predictor on the tiny model, CPU, with and without pose constraints.

Per prediction: preprocessing, prefill, reasoning decode and pose decode, and decode tokens/s.
With ``--shipped``: each shipped model's time to pose and tokens/s with the lean decoder and
with transformers' generate(), interleaved on the same crops.
Then the parse rate on a randomly initialised tiny model over N random crops, with and without
constraints (the constraint's effect).

    .venv/bin/python benchmarks/predict_latency.py [--images 200] [--repeats 10]
    .venv/bin/python benchmarks/predict_latency.py --shipped [--repeats 10]   # the shipped models' time to pose
    .venv/bin/python benchmarks/predict_latency.py --shipped --model models/rt-sim-tiny --threads auto   # one model, the CLI's thread policy

``--threads`` takes a count, ``auto`` (the command line's policy, rtgrasp_robot/threads.py) or
``torch`` (torch's own default, one thread per core it sees); the default is 1 with --shipped and
2 without, as the earlier figures in BENCHMARKS.md were measured.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from rtgrasp_robot.errors import AnswerParseError
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.llava.tiny import build_tiny_vlm
from rtgrasp_robot.predictors.predictor import Observation
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor
from rtgrasp_robot.rgbd import CropView

K = Intrinsics(width_px=400, height_px=400, fx_px=600.0, fy_px=600.0, cx_px=200.0, cy_px=200.0)


def observation(image: np.ndarray) -> Observation:
    return Observation(CropView(image, np.zeros(image.shape[:2], np.float32), K, 0, 0), "Predict a grasp pose for the object in the image.")


SHIPPED = (
    Path(__file__).resolve().parents[1] / "models" / "rt-sim-tiny",
    Path(__file__).resolve().parents[1] / "models" / "no-reasoning-a-sim-tiny",
)


def time_to_pose(model_dir: Path, repeats: int) -> None:
    """One shipped model: the time to a pose with the lean decoder (the default) and with
    transformers' generate() (the path before it), interleaved on the same crops, both continuing
    the pose from the reasoning's cache; the answer's tokens per second, and whether both wrote
    the same answer."""
    lean = RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir), decoder="lean"), model_dir=model_dir)
    generate = RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir), decoder="generate"), vlm=lean.vlm)
    rng = np.random.default_rng(1)
    times: dict[str, list[float]] = {"lean": [], "generate": []}
    tokens, same = [], 0
    for p in (lean, generate):
        p.predict(observation(rng.integers(0, 256, (400, 400, 3), dtype=np.uint8)))  # first call: lazy set-up
    for _ in range(repeats):
        image = rng.integers(0, 256, (400, 400, 3), dtype=np.uint8)
        answers = []
        for name, p in (("generate", generate), ("lean", lean)):
            start = time.perf_counter()
            answers.append(p.predict(observation(image)).text)
            times[name].append(time.perf_counter() - start)
        same += answers[0] == answers[1]
        tokens.append(len(lean.tokenizer(answers[1], add_special_tokens=False)["input_ids"]))
    lean_s, generate_s = statistics.median(times["lean"]), statistics.median(times["generate"])
    n = statistics.median(tokens)
    import torch

    print(
        f"{model_dir.name} ({lean.variant}), {torch.get_num_threads()} torch thread(s), median of {repeats}, {n:.0f} answer tokens: "
        f"time to pose {1000 * lean_s:.0f} ms lean ({n / lean_s:.0f} tokens/s, {type(lean.decoder.stepper).__name__}), "
        f"{1000 * generate_s:.0f} ms generate ({n / generate_s:.0f} tokens/s); same answer both ways {same}/{repeats}"
    )


def set_threads(threads: str | None, default: int) -> str:
    """Set torch's intra-op threads as ``--threads`` says; how they were chosen, for the output."""
    import torch

    from rtgrasp_robot.threads import apply_threads

    if threads == "torch":
        return f"{torch.get_num_threads()} (torch's default)"
    if threads == "auto":
        return apply_threads(None).describe()
    count = default if threads is None else int(threads)
    torch.set_num_threads(count)
    return str(count)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--reasoning-tokens", type=int, default=64)
    parser.add_argument("--shipped", action="store_true", help="only the shipped models' time to pose")
    parser.add_argument(
        "--model", type=Path, action="append", metavar="DIR", help="with --shipped: time this model folder only (repeatable)"
    )
    parser.add_argument("--threads", metavar="N|auto|torch", help="torch threads: a count, auto (the CLI's policy) or torch (its default)")
    args = parser.parse_args()
    print(f"torch threads: {set_threads(args.threads, 1 if args.shipped else 2)}")
    if args.shipped:
        for model_dir in args.model or SHIPPED:
            time_to_pose(model_dir, args.repeats)
        return
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        model_dir = build_tiny_vlm(Path(tmp) / "tiny")
        for constrained in (True, False):
            predictor = RtGraspPredictor(
                RtGraspPredictorConfig(model=str(model_dir), constrained=constrained, max_reasoning_tokens=args.reasoning_tokens),
                model_dir=model_dir,
            )
            model, tokenizer = predictor.vlm.model, predictor.tokenizer
            image = rng.integers(0, 256, (400, 400, 3), dtype=np.uint8)
            from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, Turn

            inputs = predictor._inputs(image, predictor.prompt(Conversation(image, [Turn("user", "Predict a grasp pose.")])))
            prefill = []
            for _ in range(args.repeats):
                start = time.perf_counter()
                model(**inputs)
                prefill.append(time.perf_counter() - start)
            phases: dict[str, list[float]] = {}
            tokens = []
            for _ in range(args.repeats):
                try:
                    prediction = predictor.predict(observation(image))
                    text = prediction.text
                except AnswerParseError as err:
                    text = err.text
                for name, value in predictor.last_timing_s.items():
                    phases.setdefault(name, []).append(value)
                tokens.append(len(tokenizer(text)["input_ids"]))
            label = "with constraints" if constrained else "without constraints"
            p = statistics.median(prefill)
            print(f"\ntiny model, CPU, {label} (median of {args.repeats}):")
            print(f"  prefill ({inputs['input_ids'].shape[1]} tokens incl. 100 image tokens): {1000 * p:.1f} ms")
            for name, values in phases.items():
                print(f"  {name:<10} {1000 * statistics.median(values):8.1f} ms")
            decode_s = sum(statistics.median(v) for k, v in phases.items() if k != "preprocess") - p * (2 if constrained else 1)
            print(f"  answer tokens {statistics.median(tokens):.0f}, decode {statistics.median(tokens) / max(decode_s, 1e-9):.0f} tokens/s")

            parsed = 0
            start = time.perf_counter()
            for _ in range(args.images):
                try:
                    predictor.predict(observation(rng.integers(0, 256, (400, 400, 3), dtype=np.uint8)))
                    parsed += 1
                except AnswerParseError:
                    pass
            print(
                f"  parse rate over {args.images} random crops: {parsed}/{args.images} ({100 * parsed / args.images:.1f}%), "
                f"{(time.perf_counter() - start) / args.images * 1000:.0f} ms per prediction"
            )


if __name__ == "__main__":
    main()
