"""Draw the learning curves of `train` runs: the training loss per step, smoothed, and the
validation points (the rectangle metric on held-out images), one line per run.

    .venv/bin/python benchmarks/learning_curves.py RUN [RUN ...] --out curves.png [--labels A,B] [--window 50]

A RUN is a `train` output folder (its ``train_log.jsonl`` and ``validation.csv``) or an exported
model folder (the ``losses`` and ``validation`` of its ``run_card.json``). A run that started from
another run's model can be drawn after it with ``--chain``: its steps are then counted on from the
previous run's last step, so a two-stage recipe reads as one curve.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np


def read_run(path: Path) -> tuple[list[float], list[tuple[int, float]]]:
    """The per-step training losses and the (step, accuracy) validation points of one run."""
    card = path / "run_card.json"
    log = path / "train_log.jsonl"
    if log.exists():
        # A run resumed from a checkpoint logs again the steps it had trained past it: the last record of a step is the one kept.
        by_step = {int(row["step"]): row["loss"] for row in map(json.loads, log.read_text().splitlines()) if "loss" in row}
        losses = [by_step[step] for step in sorted(by_step)]
    elif card.exists():
        losses = json.loads(card.read_text())["losses"]
    else:
        raise SystemExit(f"{path}: neither train_log.jsonl nor run_card.json; name a `train` output or an exported model")
    curve_csv = path / "validation.csv"
    if curve_csv.exists():
        points = [(int(r["step"]), float(r["accuracy"])) for r in csv.DictReader(curve_csv.open())]
    elif card.exists():
        points = [(int(r["step"]), float(r["accuracy"])) for r in json.loads(card.read_text()).get("validation", [])]
    else:
        points = []
    return losses, points


def smooth(values: list[float], window: int) -> np.ndarray:
    """The running mean over the last ``window`` values (fewer at the start)."""
    data = np.asarray(values, float)
    sums = np.cumsum(np.insert(data, 0, 0.0))
    starts = np.maximum(np.arange(1, len(data) + 1) - window, 0)
    return (sums[1:] - sums[starts]) / (np.arange(1, len(data) + 1) - starts)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="train output folders or exported model folders")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    parser.add_argument("--labels", default="", help="comma-separated labels, one per run (default: folder names)")
    parser.add_argument("--window", type=int, default=50, help="steps in the running mean of the loss (default 50)")
    parser.add_argument("--chain", action="store_true", help="count each run's steps on from the previous run's last")
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = args.labels.split(",") if args.labels else [p.name for p in args.runs]
    if len(labels) != len(args.runs):
        raise SystemExit(f"--labels names {len(labels)} runs, but {len(args.runs)} were given")
    figure, (loss_axis, accuracy_axis) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
    offset = 0
    for path, label in zip(args.runs, labels):
        losses, points = read_run(path)
        steps = offset + np.arange(1, len(losses) + 1)
        line = loss_axis.plot(steps, smooth(losses, args.window), label=label, linewidth=1.2)[0]
        if points:
            accuracy_axis.plot([offset + s for s, _ in points], [100 * a for _, a in points], "o-", color=line.get_color(), label=label)
        print(
            f"{label}: {len(losses)} steps, last {args.window}-step mean loss {smooth(losses, args.window)[-1]:.3f}; "
            f"validation {', '.join(f'{s}: {100 * a:.1f}%' for s, a in points) or 'none'}"
        )
        if args.chain:
            offset += len(losses)
    loss_axis.set(xlabel="step", ylabel=f"training loss ({args.window}-step mean)", yscale="log", title="training loss")
    accuracy_axis.set(xlabel="step", ylabel="validation accuracy [%]", ylim=(0, 100), title="rectangle metric, held-out images")
    for axis in (loss_axis, accuracy_axis):
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    figure.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
