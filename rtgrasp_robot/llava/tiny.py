"""A tiny LLaVA built in code, for tests and demos: a CLIP or conv-stem vision tower, Llama-style text
model, a tokenizer trained here on the answer vocabulary (byte-level BPE, or a Llama-style
SentencePiece-like one), and a processor.

It is saved with ``save_pretrained`` and loaded through the same code path as real weights
(:func:`rtgrasp_robot.llava.loading.load_vlm`). Nothing is downloaded.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from rtgrasp_robot.answer import ANSWER_FORMATS, INSTRUCTIONS, Pose

IMAGE_TOKEN = "<image>"
CHAT_TEMPLATE = (
    "{% for message in messages %}"
    "{% if message['role'] == 'user' %}USER: "
    "{% for part in message['content'] %}{% if part['type'] == 'image' %}<image>\n{% else %}{{ part['text'] }}{% endif %}{% endfor %}"
    " {% else %}ASSISTANT: {% for part in message['content'] %}{{ part['text'] }}{% endfor %}</s>{% endif %}"
    "{% endfor %}{% if add_generation_prompt %}ASSISTANT:{% endif %}"
)
"""Vicuna-style turns, as LLaVA-1.5 uses: ``USER: <image>\\n... ASSISTANT: ...</s>``."""


@dataclass(frozen=True, kw_only=True)
class TinySpec:
    """Sizes of the tiny model."""

    image_size_px: int = 400
    patch_size_px: int = 40
    vision_hidden: int = 32
    vision_layers: int = 2
    text_hidden: int = 64
    text_layers: int = 2
    heads: int = 4
    vocab_size: int = 400
    tokenizer: Literal["byte-level", "llama"] = "byte-level"
    """``byte-level``: GPT-2-style byte-level BPE. ``llama``: BPE over SentencePiece-style words, as
    Llama's tokenizer is (a space becomes ``▁`` at the start of the next word, one is prepended
    to the text, newlines stand alone, the BOS token starts every text)."""
    linear_projector: bool = False
    """A v0-style linear projector, as the paper's LLaVA-7B v0 had, instead of LLaVA-1.5's MLP
    (see :mod:`rtgrasp_robot.llava.projector`)."""
    sincos_positions: bool = False
    """Start the vision tower's patch position embeddings at 2-D sine-cosine values (as MAE does)
    instead of random ones; a tower trained from scratch then knows where each patch lies."""
    fan_in_init: bool = False
    """Start the language model's and the projector's weights at a width-aware scale: linear
    layers with std 1/sqrt(fan-in), embeddings with std 1. transformers' std 0.02 suits
    4096-wide models; in a 128-wide one it leaves the answer tokens all but deaf to the image
    tokens, and training from scratch then learns the text and never the image."""
    vision_tower: str = "clip"
    """The vision tower's kind, a name in :data:`rtgrasp_robot.llava.vision_towers.VISION_TOWERS`:
    ``clip`` (a linear patch embedding) or ``conv-stem`` (convolutions before the ViT)."""
    seed: int = 0


def tokenizer_corpus(seed: int = 0, samples: int = 400) -> list[str]:
    """Text covering the answer vocabulary: instructions, reasoning words and poses."""
    rng = random.Random(seed)
    words = (
        "The object is a cup mug bottle box tool toy fruit. Its shape is round long flat thin. "
        "Grasp it by the handle rim middle edge, across its narrow side, never the tip."
    )
    corpus = list(INSTRUCTIONS) + [words, "0123456789 .,-=:[]() xy theta USER ASSISTANT"]
    for k in range(samples):
        pose = Pose(rng.random(), rng.random(), rng.uniform(-math.pi / 2, math.pi / 2))
        fmt = list(ANSWER_FORMATS.values())[k % len(ANSWER_FORMATS)]
        corpus.append(fmt.format(pose, words if fmt.reasoning else ""))
    return corpus


def _train_tokenizer(spec: TinySpec, corpus: Sequence[str]) -> Any:
    """Train the tiny model's tokenizer on ``corpus`` (a ``tokenizers.Tokenizer``)."""
    from tokenizers import Tokenizer, decoders, models, pre_tokenizers, processors, trainers

    special = ["<pad>", "<s>", "</s>", IMAGE_TOKEN]
    raw = Tokenizer(models.BPE(unk_token="<unk>" if spec.tokenizer == "llama" else None))
    # One token per digit, as Llama's tokenizer does: a number's leading digit is then a token of
    # its own, so a coarse position is one choice among ten rather than a merge BPE happened to learn.
    digits = pre_tokenizers.Digits(individual_digits=True)
    if spec.tokenizer == "byte-level":
        raw.pre_tokenizer = pre_tokenizers.Sequence([digits, pre_tokenizers.ByteLevel(add_prefix_space=False)])
        raw.decoder = decoders.ByteLevel()
        alphabet = pre_tokenizers.ByteLevel.alphabet()
    else:
        raw.pre_tokenizer = pre_tokenizers.Sequence(
            [
                pre_tokenizers.Split("\n", behavior="isolated"),
                digits,
                pre_tokenizers.Metaspace(replacement="▁", prepend_scheme="first"),
            ]
        )
        raw.decoder = decoders.Metaspace(replacement="▁", prepend_scheme="first")
        raw.post_processor = processors.TemplateProcessing(single="<s> $A", pair="<s> $A <s> $B", special_tokens=[("<s>", 1)])
        special.append("<unk>")
        alphabet = sorted(set("".join(corpus)) | {"▁"})
    trainer = trainers.BpeTrainer(vocab_size=spec.vocab_size, special_tokens=special, initial_alphabet=alphabet, show_progress=False)
    raw.train_from_iterator(corpus, trainer)
    return raw


def _sincos_positions(table: Any) -> None:
    """Fill a CLIP position table (class token first, then the patches row by row) in place."""
    import torch

    count, width = table.shape
    side = math.isqrt(count - 1)
    if side * side != count - 1 or width % 4:
        raise ValueError(f"a {count}x{width} position table is not a square grid of patches with a width divisible by 4")
    rows, cols = torch.meshgrid(torch.arange(side, dtype=torch.float32), torch.arange(side, dtype=torch.float32), indexing="ij")
    frequencies = 1.0 / 100.0 ** (torch.arange(width // 4, dtype=torch.float32) / (width // 4))
    waves = [f(c.reshape(-1, 1) * frequencies) for c in (cols, rows) for f in (torch.sin, torch.cos)]
    with torch.no_grad():
        table[0] = 0.0
        table[1:] = torch.cat(waves, 1)


def _fan_in_init(modules: Sequence[Any]) -> None:
    """Re-draw the linear and embedding weights under ``modules`` in place (see ``TinySpec``)."""
    import torch

    with torch.no_grad():
        for root in modules:
            for module in root.modules():
                if isinstance(module, torch.nn.Linear):
                    module.weight.normal_(0.0, module.in_features**-0.5)
                    if module.bias is not None:
                        module.bias.zero_()
                elif isinstance(module, torch.nn.Embedding):
                    module.weight.normal_(0.0, 1.0)
                    if module.padding_idx is not None:
                        module.weight[module.padding_idx].zero_()


def build_tiny_vlm(out: Path, spec: TinySpec | None = None, *, extra_corpus: Sequence[str] = ()) -> Path:
    """Build, randomly initialise and save a tiny LLaVA with its processor.

    Args:
        out: Folder to write (``config.json``, weights, tokenizer and processor files).
        spec: Sizes.
        extra_corpus: More text for the tokenizer to learn, e.g. the reasoning templates that
            training will use, so that they take fewer tokens.

    Returns:
        ``out``.
    """
    import torch
    from transformers import (
        CLIPImageProcessorPil,
        LlamaConfig,
        LlavaConfig,
        LlavaForConditionalGeneration,
        LlavaProcessor,
        PreTrainedTokenizerFast,
    )

    from rtgrasp_robot.llava.vision_towers import vision_tower

    spec = spec or TinySpec()
    tower = vision_tower(spec.vision_tower)
    problem = tower.check(spec)
    if problem:
        raise ValueError(problem)
    torch.manual_seed(spec.seed)
    raw = _train_tokenizer(spec, [*tokenizer_corpus(spec.seed), *extra_corpus])
    tokenizer = PreTrainedTokenizerFast(
        tokenizer_object=raw,
        bos_token="<s>",
        eos_token="</s>",
        pad_token="<pad>",
        **({"unk_token": "<unk>"} if spec.tokenizer == "llama" else {}),
        extra_special_tokens={"image_token": IMAGE_TOKEN},
    )
    vision = tower.config(spec)
    text = LlamaConfig(
        vocab_size=len(tokenizer),
        hidden_size=spec.text_hidden,
        intermediate_size=2 * spec.text_hidden,
        num_hidden_layers=spec.text_layers,
        num_attention_heads=spec.heads,
        num_key_value_heads=spec.heads,
        max_position_embeddings=1024,
        pad_token_id=tokenizer.pad_token_id,
        bos_token_id=tokenizer.bos_token_id,
        eos_token_id=tokenizer.eos_token_id,
    )
    image_token_id = tokenizer.convert_tokens_to_ids(IMAGE_TOKEN)
    if not isinstance(image_token_id, int):
        raise TypeError(f"{IMAGE_TOKEN!r} is not one token of the tiny tokenizer")
    config = LlavaConfig(
        vision_config=vision,
        text_config=text,
        image_token_index=image_token_id,
        vision_feature_select_strategy=tower.feature_strategy,
        vision_feature_layer=tower.feature_layer,
    )
    model = LlavaForConditionalGeneration(config)
    if spec.sincos_positions:
        _sincos_positions(tower.position_table(model.model.vision_tower))
    if spec.fan_in_init:
        _fan_in_init([model.model.language_model, model.model.multi_modal_projector, model.lm_head])
    if spec.linear_projector:
        from rtgrasp_robot.llava.projector import make_linear_projector

        make_linear_projector(model)
    image_processor = CLIPImageProcessorPil(
        size={"shortest_edge": spec.image_size_px},
        crop_size={"height": spec.image_size_px, "width": spec.image_size_px},
    )
    # Every tower prepends a class token that the "default" feature strategy drops again:
    # the prompt gets one <image> token per patch.
    processor = LlavaProcessor(
        image_processor=image_processor,
        tokenizer=tokenizer,
        patch_size=spec.patch_size_px,
        vision_feature_select_strategy=tower.feature_strategy,
        num_additional_image_tokens=1,
        chat_template=CHAT_TEMPLATE,
    )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model.save_pretrained(out)
    processor.save_pretrained(out)
    return out
