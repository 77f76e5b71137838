"""The reasoning ablation (issue 26): `rt` against `no-reasoning-a`, trained from the same random
tiny LLaVA on the same data for the same number of steps, with several seeds each, then judged
twice: the rectangle metric on the held-out objects' original images (object-wise), and the
closed loop on `household.yaml` (success, and the lifts held by the part an object names), with 95%
Wilson intervals per run and pooled over the seeds.

    MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python benchmarks/ablation.py --data DATA --base BASE \\
        --work DIR [--steps 1500] [--seeds 0,1,2] [--jobs 2]

DATA is a `dataset build` folder with both variants (the shipped rt model's is the object-window
build of ``models/rebuild-sim-tiny.sh``, step 11), BASE a `model tiny` folder (step 7's conv-stem
model). Each run's folder is ``DIR/run-VARIANT-sSEED``; a run whose ``model`` folder, predictions
or session already exist is not redone, so an interrupted ablation resumes. ``--jobs`` runs that
many trainings at once, one torch thread each. The table goes to ``DIR/ablation.md`` and the
learning curves, the mean over the seeds with their range, to ``DIR/ablation.png``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rtgrasp_robot.record.journal import Journal
from rtgrasp_robot.reports.comparison import wilson_interval

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run as a script: the repository root, for benchmarks/

from benchmarks.learning_curves import read_run, smooth

VARIANTS = ("rt", "no-reasoning-a")
"""The two answer formats compared: reasoning then the pose, and the pose alone."""
PREDICTIONS = "rtgrasp-object-wise-fold{fold}-original-constrained.jsonl"
"""The predictions file `eval` writes for the held-out originals, constrained decoding."""


@dataclass(frozen=True)
class Run:
    """One training run of the ablation: a variant and a seed, in its own folder."""

    variant: str
    seed: int
    folder: Path

    @property
    def model(self) -> Path:
        return self.folder / "model"

    @property
    def predictions(self) -> Path:
        return self.folder / "eval"

    @property
    def sessions(self) -> Path:
        return self.folder / "closed-loop"


@dataclass(frozen=True)
class Score:
    """What one run scored, each as (hits, of): the rectangle metric, the closed loop's lifts, and
    the lifts held by the part the object names among the trials of objects that name one."""

    run: Run
    rectangle: tuple[int, int]
    lifted: tuple[int, int]
    on_part: tuple[int, int]


def runs(work: Path, seeds: list[int]) -> list[Run]:
    """Every (variant, seed) run, variants first."""
    return [Run(v, s, work / f"run-{v}-s{s}") for v in VARIANTS for s in seeds]


def train_command(run: Run, args: argparse.Namespace) -> list[str]:
    """The `train` command line of one run: the shipped rt recipe's settings, for either variant."""
    return [
        *_cli(), "train", "--data", str(args.data), "--split", "object-wise", "--fold", str(args.fold),
        "--strategy", "full", "--batch-size", "16", "--per-device-batch", "16", "--save-steps", "500",
        "--validate-every", str(args.validate_every), "--validation-samples", "64", "--variant", run.variant,
        "--base", str(args.base), "--lr", str(args.lr), "--max-steps", str(args.steps),
        "--pose-weight", "4", "--seed", str(run.seed), "--out", str(run.folder),
    ]  # fmt: skip


def eval_command(run: Run, args: argparse.Namespace) -> list[str]:
    """The `eval` command line: the held-out fold's original images, constrained decoding."""
    return [
        *_cli(), "eval", "--data", str(args.data), "--split", "object-wise", "--fold", str(args.fold),
        "--model", str(run.model), "--sets", "original", "--decodings", "constrained", "--out", str(run.predictions),
    ]  # fmt: skip


def run_command(run: Run, args: argparse.Namespace) -> list[str]:
    """The closed-loop `run` command line on the held-out household objects."""
    return [*_cli(), "run", "--objects", args.objects, "--model", str(run.model), "--yes", "--out", str(run.sessions)]


def _cli() -> list[str]:
    return [sys.executable, "-m", "rtgrasp_robot"]


def rectangle_metric(predictions: Path) -> tuple[int, int]:
    """Correct answers and answers in an `eval` predictions file."""
    rows = [json.loads(line) for line in predictions.read_text().splitlines() if line.strip()]
    return sum(bool(r["correct"]) for r in rows), len(rows)


def closed_loop(sessions: Path) -> tuple[tuple[int, int], tuple[int, int]]:
    """The one session a closed-loop `run` wrote under ``sessions``: (lifted, trials), and (held by
    the named part, trials of objects that name one)."""
    journals = sorted(sessions.glob("*/journal.jsonl"))
    if len(journals) != 1:
        raise SystemExit(f"{sessions}: expected one session, found {len(journals)}; remove the folder and rerun")
    records = Journal(journals[0]).records()
    named = [r for r in records if r.target_part is not None]
    return (sum(r.succeeded for r in records), len(records)), (sum(r.held_by_target_part() for r in named), len(named))


def execute(command: list[str], log: Path) -> int:
    """Run one step's command with its output in ``log``; its exit code."""
    with log.open("w") as out:
        return subprocess.run(command, stdout=out, stderr=subprocess.STDOUT, check=False).returncode


def _step(label: str, done: bool, command: list[str], log: Path) -> None:
    if done:
        print(f"  {label}: already there, kept", flush=True)
        return
    print(f"  {label}: running (log {log})", flush=True)
    code = execute(command, log)
    if code:
        raise SystemExit(f"{label} failed with exit code {code}; see {log}")


def score(run: Run, args: argparse.Namespace) -> Score:
    """Train, evaluate and run one run, each step only when its output is missing."""
    name = run.folder.name
    run.folder.parent.mkdir(parents=True, exist_ok=True)
    _step(f"{name} train", (run.model / "model.safetensors").exists(), train_command(run, args), run.folder.parent / f"{name}-train.log")
    predictions = run.predictions / PREDICTIONS.format(fold=args.fold)
    _step(f"{name} eval", predictions.exists(), eval_command(run, args), run.folder.parent / f"{name}-eval.log")
    _step(f"{name} run", any(run.sessions.glob("*/journal.jsonl")), run_command(run, args), run.folder.parent / f"{name}-run.log")
    return Score(run, rectangle_metric(predictions), *closed_loop(run.sessions))


def _cell(hits: int, total: int) -> str:
    if total == 0:
        return "–"
    low, high = wilson_interval(hits, total) or (0.0, 0.0)
    return f"{100 * hits / total:.1f}% ({hits}/{total}), {100 * low:.1f}–{100 * high:.1f}%"


def table(scores: list[Score]) -> str:
    """The Markdown table: one row per run, then one pooled row per variant."""
    lines = [
        "| variant | seed | rectangle metric, held-out objects | closed loop, household | held by the named part |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for s in scores:
        lines.append(f"| `{s.run.variant}` | {s.run.seed} | {_cell(*s.rectangle)} | {_cell(*s.lifted)} | {_cell(*s.on_part)} |")
    for variant in dict.fromkeys(s.run.variant for s in scores):
        mine = [s for s in scores if s.run.variant == variant]
        pooled = [_pool([getattr(s, key) for s in mine]) for key in ("rectangle", "lifted", "on_part")]
        lines.append(f"| **`{variant}`, pooled** | {len(mine)} seeds | " + " | ".join(_cell(*p) for p in pooled) + " |")
    return "\n".join(lines) + "\n"


def _pool(counts: list[tuple[int, int]]) -> tuple[int, int]:
    return sum(c[0] for c in counts), sum(c[1] for c in counts)


def plot(all_runs: list[Run], out: Path, window: int = 50) -> None:
    """Both variants' learning curves: the smoothed training loss and the validation accuracy, each
    the mean over the seeds with a band from the lowest to the highest seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_loss, ax_val) = plt.subplots(1, 2, figsize=(11, 4.2))
    for colour, variant in zip(("tab:blue", "tab:orange"), VARIANTS):
        curves = [read_run(r.folder) for r in all_runs if r.variant == variant]
        if not curves:
            continue
        steps = min(len(c[0]) for c in curves)
        loss = np.stack([smooth(c[0][:steps], window) for c in curves])
        x = np.arange(1, steps + 1)
        ax_loss.plot(x, loss.mean(0), color=colour, label=f"{variant} ({len(curves)} seeds)")
        ax_loss.fill_between(x, loss.min(0), loss.max(0), color=colour, alpha=0.2)
        val_steps = sorted(set.intersection(*({s for s, _ in c[1]} for c in curves)))
        acc = np.array([[dict(c[1])[s] for s in val_steps] for c in curves])
        if val_steps:
            ax_val.plot(val_steps, acc.mean(0), "o-", color=colour, label=variant)
            ax_val.fill_between(val_steps, acc.min(0), acc.max(0), color=colour, alpha=0.2)
    ax_loss.set(xlabel="step", ylabel=f"training loss (running mean of {window})", yscale="log",
                title="training loss (rt's includes its reasoning tokens)")  # fmt: skip
    ax_val.set(xlabel="step", ylabel="rectangle metric", ylim=(0, 1), title="validation, held-out objects (64 samples)")
    for ax in (ax_loss, ax_val):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Run or resume the ablation; 0 when the table and the plot are written, 2 for bad options."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True, help="a `dataset build` folder with both variants")
    parser.add_argument("--base", type=Path, required=True, help="the `model tiny` folder both variants start from")
    parser.add_argument("--work", type=Path, required=True, help="where the runs, the table and the plot go")
    parser.add_argument("--steps", type=int, default=1500, help="training steps of every run (default 1500)")
    parser.add_argument("--seeds", default="0,1,2", help="comma-separated seeds (default 0,1,2)")
    parser.add_argument("--lr", type=float, default=1e-3, help="peak learning rate, cosine schedule (default 1e-3)")
    parser.add_argument("--fold", type=int, default=0, help="the object-wise fold held out (default 0)")
    parser.add_argument("--validate-every", type=int, default=250, help="steps between validation points (default 250)")
    parser.add_argument("--objects", default="household.yaml", help="the closed loop's objects (default household.yaml)")
    parser.add_argument("--jobs", type=int, default=2, help="runs at once, one torch thread each (default 2)")
    args = parser.parse_args(argv)
    for path, what in ((args.data / "build.json", "a `dataset build` folder"), (args.base / "config.json", "a `model tiny` folder")):
        if not path.exists():
            parser.exit(2, f"ablation: {path.parent} is not {what}; pass --data and --base as models/rebuild-sim-tiny.sh makes them\n")
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        parser.exit(2, f"ablation: --seeds {args.seeds!r} is not a comma-separated list of integers, e.g. 0,1,2\n")
    all_runs = runs(args.work, seeds)
    print(f"ablation: {len(all_runs)} runs of {args.steps} steps in {args.work}, {args.jobs} at once", flush=True)
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        scores = list(pool.map(lambda r: score(r, args), all_runs))
    text = table(scores)
    (args.work / "ablation.md").write_text(text)
    plot(all_runs, args.work / "ablation.png")
    print(text + f"\ntable: {args.work / 'ablation.md'}\nlearning curves: {args.work / 'ablation.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
