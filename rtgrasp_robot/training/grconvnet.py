"""``rtgrasp-robot train --arch grconvnet``: GR-ConvNet on the built dataset, with a plain torch loop.

It reads the same dataset as the RT-Grasp path (``dataset build --depth``: each sample's 400x400
crop, its depth and its positive rectangles) and the same folds: training on fold K uses the
other four, less whole source images held out for validation, as the RT-Grasp path holds them. The loss is the reference's: smooth L1 on each of
the four maps (quality, cos 2θ, sin 2θ, width), summed; the optimiser is Adam.

The run folder holds ``grconvnet.safetensors`` (the weights, with the architecture in its
metadata), ``validation.csv`` and ``validation.png`` (rectangle-metric accuracy of the decoded
peak on the held-out part, every ``validate_every`` steps) and ``run_card.json``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, cast

import cv2
import numpy as np

from rtgrasp_robot.config.outputs import atomic_file, write_text_atomic
from rtgrasp_robot.dataset.build import load_depth_m
from rtgrasp_robot.dataset.templates import ALL_VARIANTS
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.predictors.grconvnet.maps import network_input, target_maps
from rtgrasp_robot.training.data import hold_out_images, source_image, training_entries

RUN_FORMAT = "rtgrasp-run/1"


@dataclass(frozen=True, kw_only=True)
class GrConvNetSettings:
    """One GR-ConvNet training run (defaults: the reference's batch 8 and Adam at 1e-3)."""

    data: str
    split: str = "image-wise"
    fold: int = 0
    out: str
    input_px: int = 224
    channels: int = 32
    batch_size: int = 8
    learning_rate: float = 1e-3
    epochs: float = 1.0
    max_steps: int = -1
    validate_every: int = 200
    validation_samples: int = 64
    seed: int = 0
    device: str = "auto"

    def check(self) -> None:
        """Refuse counts and rates that cannot train.

        Raises:
            ConfigError: Naming the option.
        """
        for flag, ok, need in (
            ("--batch-size", self.batch_size >= 1, "at least 1"),
            ("--lr", self.learning_rate > 0, "above 0"),
            ("--epochs", self.max_steps > 0 or self.epochs > 0, "above 0 (or give --max-steps)"),
            ("--validate-every", self.validate_every >= 0, "0 (off) or more"),
            ("--validation-samples", self.validation_samples >= 1, "at least 1"),
        ):
            if not ok:
                raise ConfigError("<command line>", flag, f"must be {need}")


class MapSamples:
    """A map-style dataset (a torch ``Dataset`` by duck typing) of network inputs and target maps.

    Args:
        entries: Dataset entries (from :func:`training_entries`).
        data_dir: The dataset folder.
        input_px: The network's input size [px].
    """

    def __init__(self, entries: list[dict[str, Any]], data_dir: Path, input_px: int) -> None:
        self.entries = entries
        self.data_dir = Path(data_dir)
        self.input_px = input_px

    def __len__(self) -> int:
        return len(self.entries)

    def __getitem__(self, index: int) -> tuple[Any, Any]:
        import torch

        entry = self.entries[index]
        path = self.data_dir / entry["image"]
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise ConfigError(str(path), "", "missing image; rebuild the dataset")
        depth_m = load_depth_m(self.data_dir, entry["id"])
        if depth_m is None:
            raise ConfigError(str(self.data_dir), "--data", "GR-ConvNet trains on RGB-D: build the dataset with `dataset build --depth`")
        image = network_input(np.asarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), dtype=np.uint8), depth_m, self.input_px)
        maps = target_maps(np.array(entry["rectangles"], dtype=float), bgr.shape[1], self.input_px)
        return torch.from_numpy(image), torch.from_numpy(maps)


def map_loss(predicted: Any, target: Any) -> Any:
    """Smooth L1 on each map, summed over the four maps."""
    import torch.nn.functional as F

    return sum(F.smooth_l1_loss(predicted[:, k], target[:, k]) for k in range(predicted.shape[1]))


def validation_accuracy(network: Any, entries: list[dict[str, Any]], data_dir: Path) -> float:
    """Rectangle-metric accuracy of the network, decoded as the predictor decodes it, on ``entries``."""
    from rtgrasp_robot.evaluation.evaluate import evaluate_entries
    from rtgrasp_robot.predictors.grconvnet.config_grconvnet import GrConvNetPredictorConfig
    from rtgrasp_robot.predictors.grconvnet.grconvnet_predictor import GrConvNetPredictor

    was_training = network.training
    network.eval()
    predictor = GrConvNetPredictor(GrConvNetPredictorConfig(weights="<in memory>"), network=network)
    correct, total = evaluate_entries(predictor, entries, data_dir)
    network.train(was_training)
    return correct / total if total else 0.0


def rectangle_variant(data_dir: Path) -> str:
    """A variant whose fold files the dataset has: images and rectangles are the same in every one."""
    return next((v for v in ALL_VARIANTS if (Path(data_dir) / v).is_dir()), ALL_VARIANTS[0])


class _Validation:
    """The validation curve: accuracy at steps, written to ``validation.csv`` and ``.png`` as it grows."""

    def __init__(self, network: Any, entries: list[dict[str, Any]], data_dir: Path, out: Path) -> None:
        self.network, self.entries, self.data_dir, self.out = network, entries, data_dir, out
        self.curve: list[tuple[int, float]] = []
        self.seconds = 0.0

    def record(self, step: int) -> None:
        from rtgrasp_robot.training.curve import write_curve

        started = time.perf_counter()
        self.curve.append((step, validation_accuracy(self.network, self.entries, self.data_dir)))
        write_curve(self.out, self.curve)
        self.seconds += time.perf_counter() - started


def _fit(network: Any, loader: Any, s: GrConvNetSettings, total: int, device: str, validation: _Validation, progress: bool) -> list[float]:
    """Adam on :func:`map_loss` for ``total`` steps, validating every ``validate_every``; the losses."""
    import torch
    from tqdm import tqdm

    optimizer = torch.optim.Adam(network.parameters(), lr=s.learning_rate)
    losses: list[float] = []
    bar = tqdm(total=total, unit="step", desc="grconvnet", disable=not progress)
    while len(losses) < total:
        for image, target in loader:
            loss = map_loss(network(image.to(device)), target.to(device))
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            losses.append(float(loss.detach()))
            bar.update(1)
            bar.set_postfix(loss=f"{losses[-1]:.4f}")
            if s.validate_every and len(losses) % s.validate_every == 0:
                validation.record(len(losses))
            if len(losses) == total:
                break
    bar.close()
    if not validation.curve or validation.curve[-1][0] != total:
        validation.record(total)
    return losses


def _split(s: GrConvNetSettings) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The training folds' entries less the validation images, and one sample of each of those.

    Raises:
        ConfigError: No training samples.
    """
    data_dir = Path(s.data)
    entries = training_entries(data_dir, rectangle_variant(data_dir), s.split, s.fold)
    if not entries:
        raise ConfigError(str(data_dir), "--data", "no training samples for this split and fold")
    images = len({source_image(e) for e in entries})
    return hold_out_images(entries, min(s.validation_samples, max(1, images // 10)), s.seed)


def train_grconvnet(settings: GrConvNetSettings, *, progress: bool = True) -> dict[str, Any]:
    """Train GR-ConvNet; returns the run card (also written to ``run_card.json``).

    Args:
        settings: The run.
        progress: Show a progress bar.

    Raises:
        ConfigError: A missing dataset or depth, no training samples, settings that cannot train,
            or a run folder that already holds a trained run.
    """
    import torch

    from rtgrasp_robot.predictors.grconvnet.model import WEIGHTS_FILE, Architecture, GrConvNet, choose_device, parameter_count, save_weights

    s = settings
    s.check()
    out, data_dir = Path(s.out), Path(s.data)
    if (out / WEIGHTS_FILE).exists() or (out / "run_card.json").exists():
        raise ConfigError(str(out), "--out", "this run folder already holds a trained run; choose a new folder")
    train_entries, validation_entries = _split(s)
    try:
        architecture = Architecture(input_px=s.input_px, channels=s.channels)
    except ValueError as err:
        raise ConfigError("<command line>", "--input-px/--channels", str(err)) from None
    out.mkdir(parents=True, exist_ok=True)
    device = choose_device(s.device)
    torch.set_grad_enabled(True)  # loading a model for inference in this process turns it off (load_vlm)
    torch.manual_seed(s.seed)
    network = GrConvNet(architecture).to(device).train()
    # MapSamples is a map-style dataset by its __len__ and __getitem__ (no torch subclass: torch stays a lazy import).
    samples = cast("torch.utils.data.Dataset[tuple[Any, Any]]", MapSamples(train_entries, data_dir, s.input_px))
    loader: torch.utils.data.DataLoader[tuple[Any, Any]] = torch.utils.data.DataLoader(
        samples,
        batch_size=s.batch_size,
        shuffle=True,
        generator=torch.Generator().manual_seed(s.seed),
        num_workers=0,
    )
    total = s.max_steps if s.max_steps > 0 else max(1, math.ceil(s.epochs * len(loader)))
    validation = _Validation(network, validation_entries, data_dir, out)
    start = time.perf_counter()
    losses = _fit(network, loader, s, total, device, validation, progress)
    train_s = time.perf_counter() - start - validation.seconds
    with atomic_file(out / WEIGHTS_FILE) as partial:  # a full disk or a kill leaves no half-written weights
        save_weights(network, partial)
    build = data_dir / "build.json"
    card = {
        "format": RUN_FORMAT,
        "arch": "grconvnet",
        "settings": asdict(s),
        "architecture": asdict(architecture),
        "parameters": parameter_count(network),
        "dataset_sha256": json.loads(build.read_text()).get("sha256") if build.exists() else None,
        "train_samples": len(train_entries),
        "validation_samples": len(validation_entries),
        "validation_images": sorted(source_image(e) for e in validation_entries),
        "steps": total,
        "train_s": round(train_s, 3),
        "validation_s": round(validation.seconds, 3),
        "final_train_loss": losses[-1],
        "losses": losses,
        "validation": [{"step": k, "accuracy": a} for k, a in validation.curve],
        "final_validation_accuracy": validation.curve[-1][1],
        "device": device,
    }
    write_text_atomic(out / "run_card.json", json.dumps(card, indent=2))
    return card
