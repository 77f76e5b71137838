"""Score `eval` predictions files, or `run` sessions, by object category: the rectangle metric, and
whether the reasoning names the object's category.

An answer names a category when its reasoning follows one of that category's templates
(``rtgrasp_robot/dataset/reasoning_templates.yaml``, every category there, not only those in the
data) more closely than any other category's: the longest common prefix decides, and a tie names
none. Answers without reasoning name none.

    .venv/bin/rtgrasp-robot eval --data DATA --split object-wise --fold 0 --model RUN/model --sets original --out PRED
    .venv/bin/python benchmarks/reasoning_categories.py --data DATA --split object-wise --fold 0 PRED/*.jsonl
    .venv/bin/python benchmarks/reasoning_categories.py --sessions logs/SESSION [logs/SESSION ...]

With ``--sessions`` the answers are the journal's predictions of closed-loop trials (issue 26's
"names the object's category"), against each trial's recorded category; categories without
templates are counted apart.
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path

from rtgrasp_robot.dataset.templates import load_templates, reasoning_category


def score(predictions: Path, samples: dict[str, dict], templates: dict[str, list[str]]) -> dict:
    """Per category and in all: answers, rectangle-metric correct, reasoning naming the category."""
    from rtgrasp_robot.answer import split_answer

    counts: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0])
    for line in predictions.read_text().splitlines():
        row = json.loads(line)
        category = samples[row["id"]]["category"]
        reasoning = split_answer(row.get("text") or "")[0]
        for key in (category, "all"):
            counts[key][0] += 1
            counts[key][1] += bool(row["correct"])
            counts[key][2] += reasoning_category(reasoning, templates) == category
    return {k: {"answers": n, "correct": c, "named": m} for k, (n, c, m) in sorted(counts.items())}


def score_sessions(paths: list[Path], templates: dict[str, list[str]]) -> None:
    """Print, per session, how many closed-loop answers' reasoning names the trial's category."""
    from collections import Counter

    from rtgrasp_robot.answer import split_answer
    from rtgrasp_robot.record.journal import SessionDir

    for path in paths:
        records = [r for r in SessionDir.open(path).journal.read().finished().values() if r.prediction is not None and r.prediction.text]
        judged = [r for r in records if r.category in templates]
        said = Counter(
            (r.category, reasoning_category(split_answer(r.prediction.text)[0], templates)) for r in judged if r.prediction is not None
        )
        right = sum(n for (truth, named), n in said.items() if truth == named)
        share = f"{100 * right / len(judged):.1f}%" if judged else "n/a"
        print(
            f"{path}: the reasoning names the category in {right}/{len(judged)} answers ({share}); "
            f"{len(records) - len(judged)} answers of categories without templates not counted"
        )
        for (truth, named), n in sorted(said.items(), key=lambda item: -item[1])[:15]:
            print(f"  {truth:>12} -> {named}: {n}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sessions", type=Path, nargs="+", help="score these `run` session folders instead of predictions files")
    parser.add_argument("--data", type=Path, help="the `dataset build` folder the predictions are on")
    parser.add_argument("--split", default="object-wise")
    parser.add_argument("--fold", type=int, default=0)
    parser.add_argument("--set", default="original", choices=("original", "augmented"), help="the sample set that eval scored")
    parser.add_argument("predictions", type=Path, nargs="*", help="predictions files written by `eval`")
    args = parser.parse_args()
    if args.sessions:
        score_sessions(args.sessions, {c: list(ts) for c, ts in load_templates().by_category.items()})
        return
    if args.data is None or not args.predictions:
        parser.error("give --data and predictions files, or --sessions")

    from rtgrasp_robot.dataset.build import load_fold
    from rtgrasp_robot.evaluation.evaluate import SampleSet

    samples = {s["id"]: s for s in load_fold(args.data, args.split, args.fold, "rt", SampleSet(args.set))}
    templates = {c: list(ts) for c, ts in load_templates().by_category.items()}
    for path in args.predictions:
        table = score(path, samples, templates)
        print(path)
        for category, row in table.items():
            n = row["answers"]
            print(
                f"  {category:>8}: correct {row['correct']}/{n} ({100 * row['correct'] / n:.1f}%), "
                f"reasoning names the category {row['named']}/{n} ({100 * row['named'] / n:.1f}%)"
            )


if __name__ == "__main__":
    main()
