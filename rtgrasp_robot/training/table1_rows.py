"""The rows of Table I: what one row trains in a cell (split x fold) and how it is scored.

A row is a method, as in the paper's Table I: GR-ConvNet, trained from scratch on the RGB-D
samples, or a LLaVA strategy and answer variant, trained from the base model. Every row trains
on the other four folds and is scored on its own fold with the same rectangle metric, so the
rows compare like for like.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rtgrasp_robot.dataset.build import SampleSet, load_fold

if TYPE_CHECKING:
    from rtgrasp_robot.training.experiment_settings import ExperimentSettings

LLAVA_ROW_NAMES = {
    ("pretrain", "rt"): "RT-Grasp (Pre-training)",
    ("lora", "rt"): "RT-Grasp (LoRA)",
    ("pretrain", "no-reasoning-a"): "No reasoning A (Pre-training)",
    ("lora", "no-reasoning-a"): "No reasoning A (LoRA)",
    ("pretrain", "no-reasoning-b"): "No reasoning B (Pre-training)",
    ("lora", "no-reasoning-b"): "No reasoning B (LoRA)",
    ("pretrain", "rt-located"): "RT-Grasp located (Pre-training)",
    ("lora", "rt-located"): "RT-Grasp located (LoRA)",
}


def figures(s: ExperimentSettings) -> list[tuple[SampleSet, str]]:
    """Every (sample set, decoding) to report, the paper's first where it is asked for."""
    from rtgrasp_robot.evaluation.evaluate import PAPER_FIGURE

    wanted = [(sample_set, decoding) for sample_set in s.sample_sets for decoding in s.decodings]
    return sorted(wanted, key=lambda f: f != PAPER_FIGURE)


class Row(abc.ABC):
    """One method of Table I."""

    @property
    @abc.abstractmethod
    def key(self) -> str:
        """Its folder under the experiment's ``--out``, e.g. ``lora/rt`` or ``grconvnet``."""

    @property
    @abc.abstractmethod
    def name(self) -> str:
        """Its name in the table."""

    def check(self, s: ExperimentSettings) -> None:
        """Refuse, before any cell runs, settings this row cannot train on (default: none)."""

    def trained(self, run_dir: Path) -> bool:
        """Whether ``run_dir`` holds a finished training (its run card is written last)."""
        return (run_dir / "run_card.json").exists()

    @abc.abstractmethod
    def train(self, s: ExperimentSettings, run_dir: Path, split: str, fold: int) -> None:
        """Train on the folds other than ``fold`` into ``run_dir``."""

    @abc.abstractmethod
    def evaluate(self, s: ExperimentSettings, run_dir: Path, split: str, fold: int) -> dict[str, Any]:
        """Score the trained run on ``fold``: ``{"figures": {figure name: score}}``."""


@dataclass(frozen=True)
class LlavaRow(Row):
    """RT-Grasp or a no-reasoning baseline: a LLaVA training strategy on an answer variant."""

    strategy: str
    variant: str

    @property
    def key(self) -> str:
        return f"{self.strategy}/{self.variant}"

    @property
    def name(self) -> str:
        return LLAVA_ROW_NAMES.get((self.strategy, self.variant), f"{self.variant} ({self.strategy})")

    def train(self, s: ExperimentSettings, run_dir: Path, split: str, fold: int) -> None:
        import subprocess
        import sys

        resume = any(run_dir.glob("checkpoint-*"))
        if s.launcher == "accelerate":
            config = ["--config_file", s.accelerate_config] if s.accelerate_config else []
            command = [
                sys.executable,
                "-m",
                "accelerate.commands.launch",
                *config,
                "-m",
                "rtgrasp_robot",
                "train",
                "--data",
                s.data,
                "--base",
                s.base,
                "--out",
                str(run_dir),
                "--strategy",
                self.strategy,
                "--variant",
                self.variant,
                "--split",
                split,
                "--fold",
                str(fold),
            ]
            for key, value in s.train.items():
                command += [f"--{key.replace('_', '-')}", str(value)]
            if resume:
                command.append("--resume")
            subprocess.run(command, check=True)
            return
        from rtgrasp_robot.training.train import TrainSettings, train

        train(
            TrainSettings(
                data=s.data, base=s.base, out=str(run_dir), strategy=self.strategy, variant=self.variant, split=split, fold=fold, **s.train
            ),
            resume=resume,
            label=f"{self.key}/{split}/fold{fold}",
        )

    def evaluate(self, s: ExperimentSettings, run_dir: Path, split: str, fold: int) -> dict[str, Any]:
        from rtgrasp_robot.evaluation.evaluate import decodings, figure_name, score_entries
        from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
        from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor

        config = RtGraspPredictorConfig(model=s.base, max_reasoning_tokens=s.max_reasoning_tokens, variant=self.variant)
        predictor = decodings(RtGraspPredictor(config, model_dir=Path(s.base), adapter_dir=run_dir), s.decodings)
        scores = {}
        for sample_set, decoding in figures(s):
            entries = load_fold(Path(s.data), split, fold, self.variant, sample_set)[: s.eval_limit]
            scores[figure_name(sample_set, decoding)] = score_entries(predictor[decoding], entries, Path(s.data))
        return {"figures": scores}


@dataclass(frozen=True)
class GrConvNetRow(Row):
    """GR-ConvNet (Kumra et al. 2020), trained from scratch on the same folds' RGB-D samples.

    It decodes no text, so each sample set is scored once and the score stands under every
    decoding of the table.
    """

    @property
    def key(self) -> str:
        return "grconvnet"

    @property
    def name(self) -> str:
        return "GR-ConvNet"

    def check(self, s: ExperimentSettings) -> None:
        """Refuse a dataset built without depth, and a network or budget that cannot train.

        Raises:
            ConfigError: The dataset has no depth images, or a setting is out of range.
        """
        from rtgrasp_robot.errors import ConfigError
        from rtgrasp_robot.predictors.grconvnet.model import Architecture
        from rtgrasp_robot.training.grconvnet import GrConvNetSettings

        if not any((Path(s.data) / "depth").glob("*.png")):
            raise ConfigError(
                s.data,
                "--data",
                "the GR-ConvNet row trains on RGB-D: build the dataset with `dataset build --depth`, or leave the row out with --archs llava",
            )
        settings = GrConvNetSettings(data=s.data, out=s.out, **s.grconvnet)
        settings.check()
        try:
            Architecture(input_px=settings.input_px, channels=settings.channels)
        except ValueError as err:
            raise ConfigError("<command line>", "--grconvnet-input-px/--grconvnet-channels", str(err)) from None

    def train(self, s: ExperimentSettings, run_dir: Path, split: str, fold: int) -> None:
        from rtgrasp_robot.training.grconvnet import GrConvNetSettings, train_grconvnet

        train_grconvnet(
            GrConvNetSettings(data=s.data, split=split, fold=fold, out=str(run_dir), validate_every=0, **s.grconvnet), progress=False
        )

    def evaluate(self, s: ExperimentSettings, run_dir: Path, split: str, fold: int) -> dict[str, Any]:
        from rtgrasp_robot.evaluation.evaluate import figure_name, score_entries
        from rtgrasp_robot.predictors.grconvnet.config_grconvnet import GrConvNetPredictorConfig
        from rtgrasp_robot.predictors.grconvnet.grconvnet_predictor import GrConvNetPredictor
        from rtgrasp_robot.training.grconvnet import rectangle_variant

        predictor = GrConvNetPredictor(GrConvNetPredictorConfig(weights=str(run_dir)), weights_path=run_dir)
        variant = rectangle_variant(Path(s.data))
        by_set = {
            sample_set: score_entries(predictor, load_fold(Path(s.data), split, fold, variant, sample_set)[: s.eval_limit], Path(s.data))
            for sample_set in s.sample_sets
        }
        return {"figures": {figure_name(sample_set, decoding): by_set[sample_set] for sample_set, decoding in figures(s)}}


def table_rows(s: ExperimentSettings) -> list[Row]:
    """The rows the settings ask for, in the paper's order: GR-ConvNet, then each variant's strategies."""
    grconvnet: list[Row] = [GrConvNetRow()] if "grconvnet" in s.archs else []
    llava: list[Row] = [LlavaRow(strategy, variant) for variant in s.variants for strategy in s.strategies] if "llava" in s.archs else []
    return grconvnet + llava
