"""``rtgrasp-robot experiment table1``: the paper's Table I, end to end.

Every cell (row x split x fold; a row is GR-ConvNet or a LLaVA strategy and variant, see
:mod:`~rtgrasp_robot.training.table1_rows`) is trained on the other four folds and evaluated on
its own with the rectangle metric: on the fold's augmented crops and original images, with
unconstrained and constrained decoding. ``table1.txt`` holds one table per figure, the one that
matches the paper first (augmented crops, unconstrained; see
:data:`~rtgrasp_robot.evaluation.evaluate.PAPER_FIGURE`). Cells whose ``eval.json`` holds every
figure are skipped, so an interrupted experiment resumes where it stopped. A launcher runs the
cells (:mod:`~rtgrasp_robot.training.launchers`): here, or as jobs of a scheduler.
"""

from __future__ import annotations

import functools
import json
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rtgrasp_robot.config.outputs import write_text_atomic
from rtgrasp_robot.training.experiment_settings import ExperimentSettings
from rtgrasp_robot.training.launchers import ClusterSettings, Launcher
from rtgrasp_robot.training.table1_rows import Row, figures, table_rows


@dataclass(frozen=True)
class Cell:
    """One row trained and scored on one split's fold."""

    row: Row
    split: str
    fold: int

    @property
    def key(self) -> str:
        """``<row key>/<split>/fold<K>``, also its folder under ``--out``."""
        return f"{self.row.key}/{self.split}/fold{self.fold}"


def run_cell(s: ExperimentSettings, cell: Cell) -> dict[str, Any]:
    """Train the cell unless it holds a finished training, score it and write its ``eval.json``.

    A module-level function of picklable arguments, so a scheduler's job can run it.
    """
    run_dir = Path(s.out) / cell.key
    if not cell.row.trained(run_dir):
        cell.row.train(s, run_dir, cell.split, cell.fold)
    result = cell.row.evaluate(s, run_dir, cell.split, cell.fold)
    write_text_atomic(run_dir / "eval.json", json.dumps(result))  # a cell counts as done only once this is whole
    return result


def format_table(results: dict[str, dict[str, Any]], s: ExperimentSettings) -> str:
    """Table I, once per figure: one row per method, mean +- std over folds per split [%], and the
    share of unparseable answers."""
    from rtgrasp_robot.evaluation.evaluate import PAPER_FIGURE, figure_name

    rows = table_rows(s)
    blocks = []
    for figure in figures(s):
        name = figure_name(*figure)
        title = f"{name}" + ("  (the figure that matches the paper's Table I)" if figure == PAPER_FIGURE else "")
        lines = [
            title,
            f"{'Method':<34}"
            + "".join(f"{('Image-Wise (IW)' if sp == 'image-wise' else 'Object-Wise (OW)'):>20}" for sp in s.splits)
            + f"{'unparseable':>14}",
        ]
        for row in rows:
            cells = []
            cell_figures = [results[f"{row.key}/{split}/fold{k}"]["figures"][name] for split in s.splits for k in s.folds]
            for split in s.splits:
                values = [100 * results[f"{row.key}/{split}/fold{k}"]["figures"][name]["accuracy"] for k in s.folds]
                std = statistics.stdev(values) if len(values) > 1 else 0.0
                cells.append(f"{statistics.mean(values):.2f} ± {std:.2f}")
            total = sum(f["total"] for f in cell_figures)
            rate = f"{100 * sum(f['unparseable'] for f in cell_figures) / total:.1f}%" if total else "n/a"
            lines.append(f"{row.name:<34}" + "".join(f"{c:>20}" for c in cells) + f"{rate:>14}")
        blocks.append("\n".join(lines))
    if "grconvnet" in s.archs and len(s.decodings) > 1:
        blocks.append("GR-ConvNet decodes no text: its figures are the same under every decoding.")
    return "\n\n".join(blocks)


def _has_figures(result: dict[str, Any], s: ExperimentSettings) -> bool:
    from rtgrasp_robot.evaluation.evaluate import figure_name

    return all(figure_name(*f) in result.get("figures", {}) for f in figures(s))


def run_table1(s: ExperimentSettings, *, progress: bool = True) -> str:
    """Train and evaluate every cell (skipping finished ones) with the settings' launcher;
    returns and saves the table.

    Raises:
        ConfigError: A row cannot train on the dataset (GR-ConvNet without depth).
        UnknownBackendError: No such launcher.
        MissingExtraError: A scheduler launcher without submitit installed.
        CellsFailedError: Jobs of a scheduler launcher failed (the finished cells are kept).
    """
    out = Path(s.out)
    out.mkdir(parents=True, exist_ok=True)
    launcher = Launcher.named(s.launcher)(s.cluster or ClusterSettings(log_dir=str(out / "jobs")))
    cells = [Cell(row, split, fold) for row in table_rows(s) for split in s.splits for fold in s.folds]
    results: dict[str, dict[str, Any]] = {}
    for cell in cells:
        done = out / cell.key / "eval.json"
        if done.exists() and _has_figures(result := json.loads(done.read_text()), s):
            results[cell.key] = result
    todo = [cell for cell in cells if cell.key not in results]
    for row in dict.fromkeys(cell.row for cell in todo):
        row.check(s)
    if todo:
        results |= launcher.run(todo, functools.partial(run_cell, s), progress=progress)
    table = format_table(results, s)
    write_text_atomic(out / "table1.txt", table + "\n")
    write_text_atomic(out / "table1.json", json.dumps({cell.key: results[cell.key] for cell in cells}, indent=1))
    return table
