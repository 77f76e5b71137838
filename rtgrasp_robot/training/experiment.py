"""``rtgrasp-robot experiment table1``: the paper's Table I, end to end.

Every cell (strategy x variant x split x fold) is trained on the other four folds and evaluated
on its own with the rectangle metric: on the fold's augmented crops and original images, with
unconstrained and constrained decoding. ``table1.txt`` holds one table per figure, the one that
matches the paper first (augmented crops, unconstrained; see
:data:`~rtgrasp_robot.evaluation.evaluate.PAPER_FIGURE`). Cells whose ``eval.json`` holds every
figure are skipped, so an interrupted experiment resumes where it stopped. Each training can run
in this process or be handed to ``accelerate launch``.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rtgrasp_robot.dataset.build import SampleSet, load_fold
from rtgrasp_robot.dataset.splits import FOLDS, SPLITS
from rtgrasp_robot.dataset.templates import VARIANTS
from rtgrasp_robot.training.strategies import PAPER_STRATEGIES

ROW_NAMES = {
    ("pretrain", "rt"): "RT-Grasp (Pre-training)",
    ("lora", "rt"): "RT-Grasp (LoRA)",
    ("pretrain", "no-reasoning-a"): "No reasoning A (Pre-training)",
    ("lora", "no-reasoning-a"): "No reasoning A (LoRA)",
    ("pretrain", "no-reasoning-b"): "No reasoning B (Pre-training)",
    ("lora", "no-reasoning-b"): "No reasoning B (LoRA)",
    ("pretrain", "rt-located"): "RT-Grasp located (Pre-training)",
    ("lora", "rt-located"): "RT-Grasp located (LoRA)",
}


@dataclass(frozen=True, kw_only=True)
class ExperimentSettings:
    """The grid and the budget of each cell."""

    data: str
    base: str
    out: str
    strategies: tuple[str, ...] = PAPER_STRATEGIES
    variants: tuple[str, ...] = VARIANTS
    splits: tuple[str, ...] = SPLITS
    folds: tuple[int, ...] = tuple(range(FOLDS))
    train: dict[str, Any] = field(default_factory=dict)
    eval_limit: int | None = None
    sample_sets: tuple[SampleSet, ...] = (SampleSet.AUGMENTED, SampleSet.ORIGINAL)
    decodings: tuple[str, ...] = ("unconstrained", "constrained")
    max_reasoning_tokens: int = 96
    launcher: str = "inline"
    accelerate_config: str | None = None


def _cell_dir(s: ExperimentSettings, strategy: str, variant: str, split: str, fold: int) -> Path:
    return Path(s.out) / strategy / variant / split / f"fold{fold}"


def _train_cell(s: ExperimentSettings, run_dir: Path, strategy: str, variant: str, split: str, fold: int) -> None:
    resume = any(run_dir.glob("checkpoint-*"))
    if s.launcher == "accelerate":
        config = ["--config_file", s.accelerate_config] if s.accelerate_config else []
        command = [sys.executable, "-m", "accelerate.commands.launch", *config, "-m", "rtgrasp_robot", "train", "--data", s.data, "--base", s.base,
                   "--out", str(run_dir), "--strategy", strategy, "--variant", variant, "--split", split, "--fold", str(fold)]
        for key, value in s.train.items():
            command += [f"--{key.replace('_', '-')}", str(value)]
        if resume:
            command.append("--resume")
        subprocess.run(command, check=True)
        return
    from rtgrasp_robot.training.train import TrainSettings, train

    train(TrainSettings(data=s.data, base=s.base, out=str(run_dir), strategy=strategy, variant=variant, split=split, fold=fold, **s.train), resume=resume,
          label=f"{strategy}/{variant}/{split}/fold{fold}")


def _figures(s: ExperimentSettings) -> list[tuple[SampleSet, str]]:
    """Every (sample set, decoding) to report, the paper's first where it is asked for."""
    from rtgrasp_robot.evaluation.evaluate import PAPER_FIGURE

    figures = [(sample_set, decoding) for sample_set in s.sample_sets for decoding in s.decodings]
    return sorted(figures, key=lambda f: f != PAPER_FIGURE)


def _evaluate_cell(s: ExperimentSettings, run_dir: Path, variant: str, split: str, fold: int) -> dict[str, Any]:
    from rtgrasp_robot.evaluation.evaluate import decodings, figure_name, score_entries
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor

    config = RtGraspPredictorConfig(model=s.base, max_reasoning_tokens=s.max_reasoning_tokens, variant=variant)
    predictor = decodings(RtGraspPredictor(config, model_dir=Path(s.base), adapter_dir=run_dir), s.decodings)
    figures = {}
    for sample_set, decoding in _figures(s):
        entries = load_fold(Path(s.data), split, fold, variant, sample_set)[: s.eval_limit]
        figures[figure_name(sample_set, decoding)] = score_entries(predictor[decoding], entries, Path(s.data))
    return {"figures": figures}


def format_table(results: dict[str, dict[str, Any]], s: ExperimentSettings) -> str:
    """Table I, once per figure: one row per strategy and variant, mean +- std over folds per split
    [%], and the share of unparseable answers."""
    from rtgrasp_robot.evaluation.evaluate import PAPER_FIGURE, figure_name

    blocks = []
    for figure in _figures(s):
        name = figure_name(*figure)
        title = f"{name}" + ("  (the figure that matches the paper's Table I)" if figure == PAPER_FIGURE else "")
        lines = [title, f"{'Method':<34}" + "".join(f"{('Image-Wise (IW)' if sp == 'image-wise' else 'Object-Wise (OW)'):>20}" for sp in s.splits) + f"{'unparseable':>14}"]
        for variant in s.variants:
            for strategy in s.strategies:
                cells = []
                cell_figures = [results[f"{strategy}/{variant}/{split}/fold{k}"]["figures"][name] for split in s.splits for k in s.folds]
                for split in s.splits:
                    values = [100 * results[f"{strategy}/{variant}/{split}/fold{k}"]["figures"][name]["accuracy"] for k in s.folds]
                    std = statistics.stdev(values) if len(values) > 1 else 0.0
                    cells.append(f"{statistics.mean(values):.2f} ± {std:.2f}")
                total = sum(f["total"] for f in cell_figures)
                rate = f"{100 * sum(f['unparseable'] for f in cell_figures) / total:.1f}%" if total else "n/a"
                lines.append(f"{ROW_NAMES.get((strategy, variant), f'{variant} ({strategy})'):<34}" + "".join(f"{c:>20}" for c in cells) + f"{rate:>14}")
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


def _has_figures(result: dict[str, Any], s: ExperimentSettings) -> bool:
    from rtgrasp_robot.evaluation.evaluate import figure_name

    return all(figure_name(*f) in result.get("figures", {}) for f in _figures(s))


def run_table1(s: ExperimentSettings, *, progress: bool = True) -> str:
    """Train and evaluate every cell (skipping finished ones); returns and saves the table."""
    from tqdm import tqdm

    out = Path(s.out)
    out.mkdir(parents=True, exist_ok=True)
    cells = [(st, v, sp, k) for v in s.variants for st in s.strategies for sp in s.splits for k in s.folds]
    results: dict[str, dict[str, Any]] = {}
    for strategy, variant, split, fold in tqdm(cells, unit="cell", desc="table1", disable=not progress):
        run_dir = _cell_dir(s, strategy, variant, split, fold)
        key = f"{strategy}/{variant}/{split}/fold{fold}"
        done = run_dir / "eval.json"
        if done.exists() and _has_figures(json.loads(done.read_text()), s):
            results[key] = json.loads(done.read_text())
            continue
        if not (run_dir / "run_card.json").exists():
            _train_cell(s, run_dir, strategy, variant, split, fold)
        results[key] = _evaluate_cell(s, run_dir, variant, split, fold)
        done.write_text(json.dumps(results[key]))
    table = format_table(results, s)
    (out / "table1.txt").write_text(table + "\n")
    (out / "table1.json").write_text(json.dumps(results, indent=1))
    return table
