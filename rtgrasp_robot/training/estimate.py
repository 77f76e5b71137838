"""Memory and step-time estimates for training a LLaVA model, from its config's shapes alone.

Nothing here has been measured: the figures are arithmetic on the shapes, under the assumptions
below, to size a GPU before a run (``rtgrasp-robot model estimate``); ``benchmarks/gpu_day.py``
measures them. Parameters are counted layer by layer for a Llama language model, a CLIP vision
tower and LLaVA's two-layer projector (the counts match the built model; a test holds them to it).

Assumptions (those of ``train`` on one CUDA GPU):

- weights in bf16 (2 bytes), or for ``--quantize 4bit`` the language model's linear weights in
  NF4 with double quantization (4.127 bits a weight) and the rest in bf16;
- every trainable parameter has an fp32 gradient and AdamW's two fp32 moments (12 bytes);
- activations with gradient checkpointing (``train`` turns it on on CUDA) and SDPA attention (no
  stored attention matrix): each decoder layer keeps its bf16 input, one layer at a time is
  recomputed with about 34 values a token per hidden unit (Korthikanti et al., 2022), and the
  fp32 logits over the vocabulary are held twice (logits and their gradient); the frozen vision
  tower keeps nothing for backward;
- compute: forward 2 FLOPs a parameter a token, the checkpointed forward again, and backward 2
  (gradients of the activations) plus 2 more for each trainable parameter (its own gradient),
  at ``sustained_tflops``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

BF16_BYTES = 2
NF4_BYTES = 4.127 / 8
"""Bytes a weight in NF4 with double quantization (QLoRA's 4 bits plus 0.127 bits of constants)."""
TRAINABLE_BYTES = 12
"""An fp32 gradient and AdamW's two fp32 moments, per trainable parameter."""
RECOMPUTED_VALUES = 34
"""Activation values a token per hidden unit of one recomputed decoder layer (bf16, SDPA)."""
LORA_TARGETS = 7
"""Linear layers a decoder layer has, each with LoRA: q, k, v, o, gate, up, down."""
PAPER_PER_DEVICE_BATCH = 4
PAPER_BATCH = 32
PROMPT_TOKENS = 48
"""Prompt tokens besides the image (benchmarks/gpu_train_llava7b.py's figure)."""
ANSWER_TOKENS = 124
"""Answer tokens: reasoning and pose (benchmarks/gpu_train_llava7b.py's figure)."""
SUSTAINED_TFLOPS = 300.0
"""Default sustained bf16 throughput [TFLOP/s]: about 30% of an H100's dense peak."""


@dataclass(frozen=True)
class Shapes:
    """What the estimate needs of a LLaVA config (Llama text model, CLIP vision tower)."""

    vocab: int
    hidden: int
    intermediate: int
    layers: int
    heads: int
    kv_heads: int
    tied_embeddings: bool
    vision_hidden: int
    vision_intermediate: int
    vision_layers: int
    image_px: int
    patch_px: int
    channels: int
    linear_projector: bool

    @classmethod
    def from_config(cls, config: Any) -> Shapes:
        """Read the shapes of a loaded ``LlavaConfig``.

        Raises:
            ValueError: Not a Llama language model with a CLIP vision tower.
        """
        text, vision = config.text_config, config.vision_config
        if text.model_type != "llama" or vision.model_type != "clip_vision_model":
            raise ValueError(
                f"the estimate knows a Llama language model with a CLIP vision tower; this config has {text.model_type} and {vision.model_type}"
            )
        return cls(
            vocab=text.vocab_size,
            hidden=text.hidden_size,
            intermediate=text.intermediate_size,
            layers=text.num_hidden_layers,
            heads=text.num_attention_heads,
            kv_heads=text.num_key_value_heads or text.num_attention_heads,
            tied_embeddings=bool(getattr(text, "tie_word_embeddings", False) or getattr(config, "tie_word_embeddings", False)),
            vision_hidden=vision.hidden_size,
            vision_intermediate=vision.intermediate_size,
            vision_layers=vision.num_hidden_layers,
            image_px=vision.image_size,
            patch_px=vision.patch_size,
            channels=vision.num_channels,
            linear_projector=getattr(config, "projector_hidden_act", None) == "linear",
        )

    @property
    def image_tokens(self) -> int:
        """Image tokens in the prompt: one a patch (the class token is dropped)."""
        return (self.image_px // self.patch_px) ** 2


def parameter_counts(s: Shapes) -> dict[str, int]:
    """Parameters of each part: ``text_linear`` (the decoder layers' linear weights), ``text_other``
    (embeddings, norms, the output head), ``vision``, ``projector`` and ``projector_trained``."""
    h, kv = s.hidden, s.kv_heads * (s.hidden // s.heads)
    text_linear = s.layers * (2 * h * h + 2 * h * kv + 3 * h * s.intermediate)
    text_other = s.vocab * h * (1 if s.tied_embeddings else 2) + s.layers * 2 * h + h
    vh, vi = s.vision_hidden, s.vision_intermediate
    vision_layer = 4 * (vh * vh + vh) + (vh * vi + vi) + (vi * vh + vh) + 4 * vh
    vision = s.channels * s.patch_px**2 * vh + vh + (s.image_tokens + 1) * vh + 2 * vh + s.vision_layers * vision_layer + 2 * vh
    first, second = vh * h + h, h * h + h
    return {
        "text_linear": text_linear,
        "text_other": text_other,
        "vision": vision,
        "projector": first + second,
        "projector_trained": first if s.linear_projector else first + second,
    }


def lora_parameters(s: Shapes, r: int) -> int:
    """LoRA's A and B matrices on every linear layer of every decoder layer."""
    h, kv = s.hidden, s.kv_heads * (s.hidden // s.heads)
    per_layer = r * ((h + h) * 2 + (h + kv) * 2 + (h + s.intermediate) * 3)
    return s.layers * per_layer


@dataclass(frozen=True)
class Estimate:
    """One strategy's estimate, for one GPU."""

    strategy: str
    quantize: str
    parameters: int
    trainable: int
    weights_bytes: float
    trainable_bytes: float
    activations_bytes: float
    step_flops: float
    step_s: float
    tokens_per_sample: int

    @property
    def total_bytes(self) -> float:
        """Weights, gradients and optimiser states, and activations."""
        return self.weights_bytes + self.trainable_bytes + self.activations_bytes


def estimate(
    s: Shapes,
    strategy: str,
    *,
    quantize: str = "none",
    lora_r: int = 64,
    per_device_batch: int = PAPER_PER_DEVICE_BATCH,
    batch: int = PAPER_BATCH,
    prompt_tokens: int = PROMPT_TOKENS,
    answer_tokens: int = ANSWER_TOKENS,
    sustained_tflops: float = SUSTAINED_TFLOPS,
) -> Estimate:
    """Estimate one optimiser step of ``strategy`` (``pretrain``, ``lora`` or ``full``) on one GPU.

    Args:
        s: The model's shapes.
        strategy: What trains (:mod:`rtgrasp_robot.training.strategies`).
        quantize: ``none``, or ``4bit`` (the language model's linear weights in NF4).
        lora_r: LoRA rank.
        per_device_batch: Samples a forward-backward pass (activations scale with it).
        batch: Samples an optimiser step (compute scales with it).
        prompt_tokens: Prompt tokens besides the image.
        answer_tokens: Answer tokens.
        sustained_tflops: The GPU's sustained bf16 throughput [TFLOP/s].

    Raises:
        ValueError: An unknown strategy, or 4-bit weights for a strategy other than LoRA.
    """
    if strategy not in ("pretrain", "lora", "full"):
        raise ValueError(f"unknown strategy {strategy!r}")
    if quantize == "4bit" and strategy != "lora":
        raise ValueError("4-bit weights go with LoRA only (QLoRA)")
    counts = parameter_counts(s)
    parameters = counts["text_linear"] + counts["text_other"] + counts["vision"] + counts["projector"]
    trainable = {
        "pretrain": counts["projector_trained"],
        "lora": counts["projector_trained"] + lora_parameters(s, lora_r),
        "full": parameters,
    }[strategy]
    # LoRA's matrices, and peft's trained copy of the projector, are weights besides the base's
    extra = lora_parameters(s, lora_r) + counts["projector"] if strategy == "lora" else 0
    linear_bytes = NF4_BYTES if quantize == "4bit" else BF16_BYTES
    weights = counts["text_linear"] * linear_bytes + (parameters - counts["text_linear"] + extra) * BF16_BYTES
    tokens = 1 + s.image_tokens + prompt_tokens + answer_tokens
    micro = per_device_batch * tokens
    activations = micro * s.hidden * BF16_BYTES * (s.layers + RECOMPUTED_VALUES) + 2 * micro * s.vocab * 4
    text = counts["text_linear"] + counts["text_other"]
    flops_per_token = 2 * parameters + 2 * text + 2 * text + 2 * trainable  # forward, recompute, activation and weight gradients
    step_flops = flops_per_token * tokens * batch
    return Estimate(
        strategy=strategy,
        quantize=quantize,
        parameters=parameters + extra,
        trainable=trainable,
        weights_bytes=weights,
        trainable_bytes=trainable * TRAINABLE_BYTES,
        activations_bytes=activations,
        step_flops=step_flops,
        step_s=step_flops / (sustained_tflops * 1e12),
        tokens_per_sample=tokens,
    )


def format_table(estimates: list[Estimate], source: str, *, per_device_batch: int, batch: int, sustained_tflops: float) -> str:
    """The estimates as a table, headed by what they assume."""
    gib = 2**30
    first = estimates[0]
    lines = [
        (
            f"ESTIMATES, not measurements (benchmarks/gpu_day.py measures them), from the shapes of {source}: "
            f"{first.parameters / 1e9:.2f} B parameters; {first.tokens_per_sample} tokens a sample; {per_device_batch} samples a pass, "
            f"{batch} a step; bf16, gradient checkpointing, AdamW; {sustained_tflops:g} TFLOP/s sustained; one GPU"
        ),
        f"{'strategy':<14}{'trainable':>12}{'weights':>11}{'grad+Adam':>11}{'activations':>13}{'total':>10}{'step':>9}",
    ]
    for e in estimates:
        name = "qlora (4bit)" if e.quantize == "4bit" else e.strategy
        lines.append(
            f"{name:<14}{e.trainable / 1e6:>10.1f} M{e.weights_bytes / gib:>7.1f} GiB{e.trainable_bytes / gib:>7.1f} GiB"
            f"{e.activations_bytes / gib:>9.1f} GiB{e.total_bytes / gib:>6.1f} GiB{e.step_s:>7.1f} s"
        )
    return "\n".join(lines)
