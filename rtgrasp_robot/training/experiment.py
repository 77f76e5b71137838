"""``rtgrasp-robot experiment table1``: the paper's Table I, end to end.

Every cell (strategy x variant x split x fold) is trained on the other four folds and evaluated
on its own with the rectangle metric. Cells whose ``eval.json`` exists are skipped, so an
interrupted experiment resumes where it stopped. Each training can run in this process or be
handed to ``accelerate launch``.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rtgrasp_robot.dataset.build import load_fold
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

    train(TrainSettings(data=s.data, base=s.base, out=str(run_dir), strategy=strategy, variant=variant, split=split, fold=fold, **s.train), resume=resume)


def _evaluate_cell(s: ExperimentSettings, run_dir: Path, variant: str, split: str, fold: int) -> dict[str, Any]:
    from rtgrasp_robot.evaluation.evaluate import evaluate_entries
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor

    entries = load_fold(Path(s.data), split, fold, variant)[: s.eval_limit]
    config = RtGraspPredictorConfig(model=s.base, max_reasoning_tokens=s.max_reasoning_tokens, variant=variant)
    predictor = RtGraspPredictor(config, model_dir=Path(s.base), adapter_dir=run_dir)
    correct, total = evaluate_entries(predictor, entries, Path(s.data))
    return {"correct": correct, "total": total, "accuracy": correct / total if total else 0.0}


def format_table(results: dict[str, dict[str, Any]], s: ExperimentSettings) -> str:
    """Table I: one row per strategy and variant, mean +- std over folds per split [%]."""
    header = f"{'Method':<32}" + "".join(f"{('Image-Wise (IW)' if sp == 'image-wise' else 'Object-Wise (OW)'):>20}" for sp in s.splits)
    lines = [header]
    for variant in s.variants:
        for strategy in s.strategies:
            cells = []
            for split in s.splits:
                values = [100 * results[f"{strategy}/{variant}/{split}/fold{k}"]["accuracy"] for k in s.folds]
                std = statistics.stdev(values) if len(values) > 1 else 0.0
                cells.append(f"{statistics.mean(values):.2f} ± {std:.2f}")
            lines.append(f"{ROW_NAMES.get((strategy, variant), f'{variant} ({strategy})'):<32}" + "".join(f"{c:>20}" for c in cells))
    return "\n".join(lines)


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
        if done.exists():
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
