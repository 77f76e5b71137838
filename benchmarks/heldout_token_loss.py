"""Teacher-forced loss of trained models on held-out samples, split into the answer's reasoning
tokens and its pose tokens (``Grasp: [...]`` and the end token), with the pose tokens found as
``train --pose-weight`` finds them. More sensitive than the rectangle metric early in training:
it says whether the pose is being learnt before the grasps start to land.

    .venv/bin/python benchmarks/heldout_token_loss.py --data DATA --split object-wise --fold 0 MODEL_DIR...
"""

from __future__ import annotations

import argparse
from pathlib import Path


def token_losses(model_dir: Path, data_dir: Path, split: str, fold: int, batch: int = 8) -> tuple[float, float, int]:
    """Mean cross-entropy [nats per token] of the reasoning tokens and of the pose tokens over
    the fold's original crops, and the number of samples."""
    import torch

    from rtgrasp_robot.dataset.build import SampleSet, load_fold
    from rtgrasp_robot.llava.loading import load_vlm
    from rtgrasp_robot.training.data import IGNORE, Collator, GraspSamples
    from rtgrasp_robot.training.loss import LOSS_WEIGHTS

    vlm = load_vlm(model_dir)
    vlm.model.eval()
    entries = load_fold(data_dir, split, fold, "rt", SampleSet.ORIGINAL)
    samples = GraspSamples(entries, data_dir)
    collator = Collator(vlm.processor, pose_weight=2.0)  # only to mark the pose tokens: 2 pose, 1 reasoning
    sums = {1.0: 0.0, 2.0: 0.0}
    counts = {1.0: 0, 2.0: 0}
    with torch.no_grad():
        for start in range(0, len(samples), batch):
            inputs = collator([samples[i] for i in range(start, min(start + batch, len(samples)))])
            weights, labels = inputs.pop(LOSS_WEIGHTS), inputs.pop("labels")
            logits = vlm.model(**inputs).logits
            losses = torch.nn.functional.cross_entropy(
                logits[:, :-1].transpose(1, 2).float(), labels[:, 1:], ignore_index=IGNORE, reduction="none"
            )
            for kind in sums:
                mask = weights[:, 1:] == kind
                sums[kind] += float(losses[mask].sum())
                counts[kind] += int(mask.sum())
    return sums[1.0] / max(counts[1.0], 1), sums[2.0] / max(counts[2.0], 1), len(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--split", default="object-wise")
    parser.add_argument("--fold", type=int, default=0)
    parser.add_argument("models", type=Path, nargs="+", help="model folders (a run's model/ or an exported one)")
    args = parser.parse_args()
    for model_dir in args.models:
        reasoning, pose, n = token_losses(model_dir, args.data, args.split, args.fold)
        print(f"{model_dir}: {n} held-out samples; reasoning tokens {reasoning:.3f} nats/token, pose tokens {pose:.3f} nats/token")


if __name__ == "__main__":
    main()
