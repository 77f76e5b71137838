"""How ``train`` holds the frozen base model: as it is, or in 4 bits (QLoRA).

Pluggable: one abstract base, one class per way, chosen by ``train --quantize NAME`` from the
registry. ``4bit`` loads the base through bitsandbytes in NF4 with double quantization (the QLoRA
recipe) and trains LoRA adapters over it in the model's compute dtype; it needs CUDA and the
``gpu`` extra (``pip install 'rtgrasp-robot[gpu]'``). The 4-bit path has not run in this project:
no GPU was at hand; on a CPU it is refused before anything loads.
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

from rtgrasp_robot.errors import MissingExtraError, UnknownBackendError, UsageError


class Quantization(abc.ABC):
    """One way of holding the base model's frozen weights during training."""

    registry: ClassVar[dict[str, type[Quantization]]] = {}

    @classmethod
    def register(cls, name: str) -> Callable[[type[Quantization]], type[Quantization]]:
        """Class decorator: make a way available as ``train --quantize name``."""

        def decorate(way: type[Quantization]) -> type[Quantization]:
            cls.registry[name] = way
            return way

        return decorate

    @classmethod
    def named(cls, name: str) -> Quantization:
        """The way registered as ``name``.

        Raises:
            UnknownBackendError: No such way, naming the registered ones.
        """
        if name not in cls.registry:
            raise UnknownBackendError("<command line>", "--quantize", "quantization", name, sorted(cls.registry))
        return cls.registry[name]()

    @abc.abstractmethod
    def check(self, strategy: str, *, sharded: bool, merge: bool = False) -> None:
        """Refuse, before anything loads, a run this way cannot do.

        Args:
            strategy: The training strategy (:mod:`rtgrasp_robot.training.strategies`).
            sharded: Whether FSDP or DeepSpeed was asked for.
            merge: Whether a merged model was asked for (``--merge``).

        Raises:
            UsageError: Naming what to change.
            MissingExtraError: The way's package is not installed.
        """

    @abc.abstractmethod
    def load(self, base: Path) -> Any:
        """The base model, loaded this way (a :class:`~rtgrasp_robot.llava.loading.LoadedVLM`)."""

    def prepare(self, model: Any) -> Any:
        """The loaded model made ready for the strategy to be applied (unchanged by default)."""
        return model


@Quantization.register("none")
class FullPrecision(Quantization):
    """The base as it is saved, in the device's training dtype."""

    def check(self, strategy: str, *, sharded: bool, merge: bool = False) -> None:
        """Every strategy, sharding and merge works."""

    def load(self, base: Path) -> Any:
        """Load the base for training."""
        from rtgrasp_robot.llava.loading import load_vlm

        return load_vlm(base, key="--base")


@Quantization.register("4bit")
class FourBit(Quantization):
    """QLoRA: the frozen base in 4-bit NF4 through bitsandbytes, LoRA adapters trained over it."""

    def check(self, strategy: str, *, sharded: bool, merge: bool = False) -> None:
        """Only LoRA on one CUDA GPU, unmerged, with bitsandbytes installed."""
        import torch

        if strategy != "lora":
            raise UsageError(
                f"--quantize 4bit is QLoRA: it trains LoRA adapters over a frozen 4-bit base, so it needs --strategy lora, not {strategy}"
            )
        if sharded:
            raise UsageError("--quantize 4bit runs on one GPU here: leave out --fsdp/--deepspeed, or train without --quantize")
        if merge:
            raise UsageError(
                "--merge with --quantize 4bit would fold the adapter into rounded 4-bit weights: leave out --merge and use the "
                "base with --adapter RUN_DIR"
            )
        if not torch.cuda.is_available():
            raise UsageError("--quantize 4bit needs a CUDA GPU (bitsandbytes' 4-bit kernels); on this machine train without --quantize")
        try:
            import bitsandbytes  # noqa: F401 - only checks that the gpu extra is installed
        except ImportError:
            raise MissingExtraError("bitsandbytes", "gpu") from None

    def load(self, base: Path) -> Any:
        """Load the base in NF4."""
        from rtgrasp_robot.llava.loading import load_vlm

        return load_vlm(base, key="--base", quantization="nf4")

    def prepare(self, model: Any) -> Any:
        """peft's preparation for k-bit training: norms in float32, input gradients on for checkpointing."""
        from peft import prepare_model_for_kbit_training

        return prepare_model_for_kbit_training(model, use_gradient_checkpointing=True)


QUANTIZATIONS = tuple(Quantization.registry)
"""The names ``train --quantize`` takes."""
