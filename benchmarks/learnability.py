"""Learnability in miniature: does a tiny LLaVA, trained from scratch on CPU, learn to grasp?

The task is :mod:`rtgrasp_robot.dataset.shapes` (sticks, balls, hammers and mugs, whose grasp
rules depend on the category). The script writes it in Cornell's format, builds the Reasoning
Tuning dataset with ``dataset build``'s code, builds one randomly initialised tiny LLaVA, then
trains the chosen variants (``rt`` and ``no-reasoning-a`` by default) from that same model with
the same settings and the same number of steps. Every weight trains (the ``full`` strategy):
the paper's two strategies freeze a pre-trained language model, and a frozen random one cannot
fit anything. It prints, on held-out samples, the rectangle-metric accuracy and the median
distance of the answered grasp centre to the nearest ground-truth one, for each trained
variant, the untrained model and a baseline that always answers the image centre; for answers
with reasoning, also how often the reasoning is one of the right category's templates.

    .venv/bin/python benchmarks/learnability.py                 # 15 CPU minutes per variant
    .venv/bin/python benchmarks/learnability.py --steps 100 --test-samples 40   # a quick look
    # the two variants side by side, one core each:
    .venv/bin/python benchmarks/learnability.py --variants rt --keep /tmp/learn-rt &
    .venv/bin/python benchmarks/learnability.py --variants no-reasoning-a --skip-untrained --keep /tmp/learn-a

The defaults are the settings under which the model does learn: a 100 px input in 10 px
patches, sine-cosine patch positions and a width-aware initialisation of the language model
(``--no-sincos-positions`` and ``--no-fan-in-init`` turn them off, for comparison).

The budget is a number of optimiser steps (``--steps``, the same for every variant), so the result
does not depend on how fast the machine is that day; the CPU time each run took (all its threads,
``time.process_time``) is reported beside it. (The figures in BENCHMARKS.md before 2026-12-15 were
measured under a 15 CPU-minute budget instead.)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np


def centre_baseline(samples: list[dict], theta_rad: float) -> float:
    """Accuracy of always answering (0.5, 0.5, theta) on 400x400 crops."""
    from rtgrasp_robot.evaluation.metric import grasp_correct

    return float(np.mean([grasp_correct([200.0, 200.0, theta_rad], np.array(s["rectangles"])) for s in samples]))


def nearest_centre_px(sample: dict, x_px: float, y_px: float) -> float:
    """Distance from (x, y) to the sample's nearest ground-truth grasp centre [px]."""
    return float(np.min(np.linalg.norm(np.array(sample["rectangles"])[:, :2] - [x_px, y_px], axis=1)))


def reasoning_category(text: str, templates: dict[str, tuple[str, ...]]) -> str | None:
    """The category whose reasoning template the answer follows: the one with the longest common
    prefix, or ``None`` where two categories tie (gibberish shares no prefix with any)."""
    best = {c: max(len(os.path.commonprefix([text, t])) for t in ts) for c, ts in templates.items()}
    ranked = sorted(best.items(), key=lambda item: -item[1])
    return ranked[0][0] if ranked[0][1] > ranked[1][1] else None


def answer_figures(predictions: Path, samples: list[dict], templates: dict[str, tuple[str, ...]]) -> dict[str, Any]:
    """From a predictions file: the median distance of the answered grasp centres to the nearest
    ground-truth centre [px], the share of answers whose reasoning follows a template of the
    object's own category (0 for answers without reasoning), the correct answers per category, and
    the correlation of the answered x and y with the mean ground-truth centre's."""
    by_id = {s["id"]: s for s in samples}
    errors, named, answered, truth = [], [], [], []
    by_category: dict[str, list[bool]] = {}
    for line in predictions.read_text().splitlines():
        row = json.loads(line)
        sample = by_id[row["id"]]
        by_category.setdefault(sample["category"], []).append(bool(row["correct"]))
        text = row.get("text") or ""
        reasoning = text.rsplit("\n", 1)[0] if "\n" in text else ""
        named.append(bool(reasoning) and reasoning_category(reasoning, templates) == sample["category"])
        if row.get("x") is not None:
            errors.append(nearest_centre_px(sample, 400.0 * row["x"], 400.0 * row["y"]))
            answered.append((row["x"], row["y"]))
            truth.append(np.array(sample["rectangles"])[:, :2].mean(0) / 400.0)
    return {
        "centre_error_px": float(np.median(errors)) if errors else float("nan"),
        "category_named": float(np.mean(named)),
        "correct_by_category": {c: f"{sum(v)}/{len(v)}" for c, v in sorted(by_category.items())},
        "correlation_xy": [_correlation([a[i] for a in answered], [t[i] for t in truth]) for i in (0, 1)],
    }


def _correlation(a: list[float], b: list[float]) -> float:
    """Pearson correlation; 0 where either side does not vary."""
    if len(a) < 2 or np.std(a) == 0 or np.std(b) == 0:
        return 0.0
    return float(np.corrcoef(a, b)[0, 1])


def held_out_accuracy(model_dir: Path, data_dir: Path, split: str, fold: int, variant: str, limit: int) -> tuple[float, Path]:
    """Rectangle-metric accuracy on the fold's test samples, through the rtgrasp predictor, and
    the predictions file."""
    from rtgrasp_robot.evaluation.evaluate import evaluate_fold
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor

    config = RtGraspPredictorConfig(model=str(model_dir), max_reasoning_tokens=128, variant=variant)
    predictor = RtGraspPredictor(config, model_dir=model_dir)
    out = data_dir.parent / "predictions" / f"{variant}-{model_dir.parent.name}.jsonl"
    return evaluate_fold(predictor, data_dir, split, fold, out, limit=limit, progress=True).accuracy, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1800, help="optimiser steps per variant (the budget; default 1800)")
    parser.add_argument("--objects-per-category", type=int, default=48)
    parser.add_argument("--images-per-object", type=int, default=4)
    parser.add_argument("--samples-per-image", type=int, default=6)
    parser.add_argument("--jaw-px", type=float, default=20.0, help="jaw size of every ground-truth rectangle, on the 640x480 image [px]")
    parser.add_argument(
        "--variants", nargs="+", default=["rt", "no-reasoning-a"], choices=["rt", "rt-located", "no-reasoning-a", "no-reasoning-b"]
    )
    parser.add_argument("--split", default="image-wise")
    parser.add_argument("--fold", type=int, default=0)
    parser.add_argument("--test-samples", type=int, default=200)
    parser.add_argument("--learning-rate", type=float, default=1e-3, help="the same for both variants")
    parser.add_argument("--batch", type=int, default=16, help="effective batch, for both variants")
    parser.add_argument("--text-hidden", type=int, default=128)
    parser.add_argument("--text-layers", type=int, default=4)
    parser.add_argument(
        "--image-size", type=int, default=100, help="the vision tower's input size [px]; the 400 px crops are resized to it"
    )
    parser.add_argument("--patch-size", type=int, default=10, help="the vision tower's patch size [px]")
    parser.add_argument("--vision-hidden", type=int, default=64)
    parser.add_argument("--vision-layers", type=int, default=2)
    parser.add_argument(
        "--sincos-positions",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="start the vision tower's position embeddings at 2-D sine-cosine values",
    )
    parser.add_argument(
        "--fan-in-init",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="start the language model and projector at std 1/sqrt(fan-in) rather than transformers' 0.02",
    )
    parser.add_argument("--skip-untrained", action="store_true", help="do not evaluate the untrained model (a quicker look)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--keep", type=Path, help="keep the data, model and runs here instead of a temporary folder")
    args = parser.parse_args()

    from rtgrasp_robot.dataset.build import BuildSettings, build_dataset, load_fold
    from rtgrasp_robot.dataset.shapes import SHAPE_CATEGORIES, write_shapes_cornell
    from rtgrasp_robot.dataset.templates import load_templates, position_sentence
    from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
    from rtgrasp_robot.training.train import TrainSettings, train

    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        write_shapes_cornell(
            root,
            objects_per_category=args.objects_per_category,
            images_per_object=args.images_per_object,
            jaw_px=args.jaw_px,
            seed=args.seed,
        )
        variants = tuple(dict.fromkeys(["rt", *args.variants]))  # the untrained model and the test set read rt's folds
        build = BuildSettings(samples_per_image=args.samples_per_image, seed=args.seed, workers=2, variants=variants)
        summary = build_dataset(root / "cornell", root / "data", root / "objects.csv", build, progress=True)
        templates = load_templates()
        categories = {c: templates.by_category[c] for c in SHAPE_CATEGORIES}
        corpus = [t for c in SHAPE_CATEGORIES for t in templates.by_category[c]]
        if "rt-located" in args.variants:
            corpus += [position_sentence(x, y) for x in (0.1, 0.5, 0.9) for y in (0.1, 0.5, 0.9)]
        spec = TinySpec(
            text_hidden=args.text_hidden,
            text_layers=args.text_layers,
            vision_hidden=args.vision_hidden,
            vision_layers=args.vision_layers,
            image_size_px=args.image_size,
            patch_size_px=args.patch_size,
            vocab_size=1000,
            sincos_positions=args.sincos_positions,
            fan_in_init=args.fan_in_init,
            seed=args.seed,
        )
        base = build_tiny_vlm(root / "tiny", spec, extra_corpus=corpus)
        test = load_fold(root / "data", args.split, args.fold)[: args.test_samples]
        print(
            f"dataset: {summary['samples']} samples from {summary['images']} images; test: {len(test)} samples of {args.split} fold {args.fold}"
        )

        results: dict[str, dict] = {}
        best_theta = max(np.linspace(-math.pi / 2, math.pi / 2, 12, endpoint=False), key=lambda t: centre_baseline(test, t))
        centre_error = float(np.median([nearest_centre_px(s, 200.0, 200.0) for s in test]))
        results["centre, theta=0"] = {"accuracy": centre_baseline(test, 0.0), "centre_error_px": centre_error}
        results[f"centre, best constant theta={best_theta:.2f}"] = {"accuracy": centre_baseline(test, best_theta)}
        if not args.skip_untrained:
            accuracy, predictions = held_out_accuracy(base, root / "data", args.split, args.fold, "rt", args.test_samples)
            results["untrained model"] = {"accuracy": accuracy, **answer_figures(predictions, test, categories)}
        for variant in args.variants:

            def settings(out: str, max_steps: int, variant: str = variant) -> TrainSettings:
                return TrainSettings(
                    data=str(root / "data"),
                    base=str(base),
                    out=str(root / out),
                    variant=variant,
                    split=args.split,
                    fold=args.fold,
                    strategy="full",
                    learning_rate=args.learning_rate,
                    batch_size=args.batch,
                    per_device_batch=args.batch,
                    epochs=1000.0,
                    max_steps=max_steps,
                    save_steps=10**9,
                    validate_every=0,
                    validation_samples=16,
                    seed=args.seed,
                )

            cpu = time.process_time()
            wall = time.perf_counter()
            card = train(settings(f"run-{variant}", args.steps))
            cpu_s, wall_s = time.process_time() - cpu, time.perf_counter() - wall
            accuracy, predictions = held_out_accuracy(
                root / f"run-{variant}" / "model", root / "data", args.split, args.fold, variant, args.test_samples
            )
            results[f"trained {variant}"] = {
                "accuracy": accuracy,
                **answer_figures(predictions, test, categories),
                "steps": card["steps"],
                "samples_seen": card["steps"] * args.batch,
                "train_cpu_min": cpu_s / 60,
                "train_wall_min": wall_s / 60,
                "final_loss": card["losses"][-1] if card["losses"] else None,
            }
        print(f"\nheld-out rectangle-metric accuracy, {args.split} fold {args.fold}, {len(test)} samples")
        for name, r in results.items():
            extra = "" if "centre_error_px" not in r else f"  median centre error {r['centre_error_px']:.0f} px"
            extra += f", reasoning of the right category in {100 * r['category_named']:.0f}%" if r.get("category_named") else ""
            extra += ", correlation with the true x {:.2f}, y {:.2f}".format(*r["correlation_xy"]) if "correlation_xy" in r else ""
            extra += (
                ""
                if "steps" not in r
                else (
                    f"  ({r['steps']} steps, {r['samples_seen']} samples, {r['train_cpu_min']:.1f} CPU min, "
                    f"{r['train_wall_min']:.1f} wall min, last loss {r['final_loss']:.3f})"
                )
            )
            print(f"  {name:<38} {100 * r['accuracy']:6.1f}%{extra}")
            if "correct_by_category" in r:
                print(" " * 48 + "correct by category: " + ", ".join(f"{c} {n}" for c, n in r["correct_by_category"].items()))
        (root / "learnability.json").write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
