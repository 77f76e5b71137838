"""The paper's two training strategies.

- ``pretrain``: the vision tower and the language model are frozen; only the projector trains.
- ``lora``: LoRA on every linear layer of the language model, plus the projector; the vision
  tower stays frozen.

A v0-style linear projector (:mod:`rtgrasp_robot.llava.projector`) trains its one linear layer;
its second layer stays the identity.

``full`` is not one of the paper's: every parameter trains. It is for small models trained from
scratch (``benchmarks/learnability.py``), where a frozen random language model cannot fit
anything; do not use it on a 7B model.
"""

from __future__ import annotations

from typing import Any

from rtgrasp_robot.llava.projector import frozen_projector_parameters

PAPER_STRATEGIES = ("pretrain", "lora")
STRATEGIES = (*PAPER_STRATEGIES, "full")
PROJECTOR = "multi_modal_projector"
PAPER_DEFAULTS = {
    "pretrain": {"learning_rate": 2e-3, "batch_size": 32},
    "lora": {"learning_rate": 5e-4, "batch_size": 32, "lora_r": 64, "lora_alpha": 32},
    "full": {"learning_rate": 1e-3, "batch_size": 32},  # ours, for training from scratch
}


def language_linear_modules(model: Any) -> list[str]:
    """Names of the language model's linear layers (every one gets LoRA)."""
    import torch

    names = set()
    for name, module in model.named_modules():
        if isinstance(module, torch.nn.Linear) and ".language_model." in f".{name}" and "lm_head" not in name:
            names.add(name.split(".")[-1])
    return sorted(names)


def apply_strategy(model: Any, strategy: str, *, lora_r: int = 64, lora_alpha: int = 32, lora_dropout: float = 0.05) -> Any:
    """Set what trains; returns the model to train (a PEFT model for ``lora``).

    Raises:
        ValueError: Unknown strategy.
    """
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r}; choose one of: {', '.join(STRATEGIES)}")
    for parameter in model.parameters():
        parameter.requires_grad = strategy == "full"
    if strategy == "full":
        return model
    if strategy == "pretrain":
        for parameter in getattr(model.model, PROJECTOR).parameters():
            parameter.requires_grad = True
        for parameter in frozen_projector_parameters(model):
            parameter.requires_grad = False
        return model
    from peft import LoraConfig, get_peft_model

    config = LoraConfig(
        r=lora_r,
        lora_alpha=lora_alpha,
        lora_dropout=lora_dropout,
        target_modules=r".*language_model.*\.(" + "|".join(language_linear_modules(model)) + r")$",
        modules_to_save=[PROJECTOR],
    )
    peft_model = get_peft_model(model, config)
    for parameter in frozen_projector_parameters(peft_model):
        parameter.requires_grad = False
    return peft_model
