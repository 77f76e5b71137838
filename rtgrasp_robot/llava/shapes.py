"""A model folder's sizes against its weights, before anything is built.

``config.json`` may leave sizes out; transformers then fills in its defaults (a LLaVA config with
no text or vision part means a 32-layer, 7B Llama and a CLIP-L). :func:`check_model_shapes` reads
the sizes the config really means and the tensor shapes the ``*.safetensors`` headers give (no
weights are read) and refuses a folder whose two disagree, so a small set of weights never pulls
in a default-sized model.
"""

from __future__ import annotations

import json
import re
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rtgrasp_robot.errors import ModelLoadError

MAX_HEADER_BYTES = 100_000_000
"""A safetensors header longer than this is taken as a damaged file [bytes]."""
PACKED_DTYPES = ("U8", "I8")
"""Dtypes of quantized, packed weights, whose shapes are not the layer's."""

MAX_SHOWN = 3
"""Mismatched sizes a message names."""
SHOWN_FIRST = ("text_config.hidden_size", "text_config.num_hidden_layers", "vision_config.hidden_size", "vision_config.num_hidden_layers")

_TEXT_LAYER = re.compile(r"language_model\.(?:model\.)?layers\.(\d+)\.")
_VISION_LAYER = re.compile(r"vision_tower\.(?:vision_model\.)?encoder\.layers?\.(\d+)\.")  # CLIP: layers, DPT: layer


@dataclass(frozen=True)
class _Found:
    """What the weights say of one size: its value and the tensor that says it."""

    value: int
    evidence: str


def read_tensor_shapes(model_dir: Path, key: str = "predictor.model") -> dict[str, tuple[str, tuple[int, ...], str]]:
    """Every tensor of the folder's ``*.safetensors`` files, from their headers.

    Args:
        model_dir: The model folder.
        key: The configuration key that named it, for errors.

    Returns:
        Tensor name to (dtype, shape, file name).

    Raises:
        ModelLoadError: A header that is not a safetensors header.
    """
    tensors: dict[str, tuple[str, tuple[int, ...], str]] = {}
    for path in sorted(Path(model_dir).glob("*.safetensors")):
        for name, (dtype, shape) in _header(path, key).items():
            tensors[name] = (dtype, shape, path.name)
    return tensors


def _header(path: Path, key: str) -> dict[str, tuple[str, tuple[int, ...]]]:
    try:
        with path.open("rb") as file:
            prefix = file.read(8)
            if len(prefix) < 8:
                raise ValueError("shorter than a safetensors header")
            (length,) = struct.unpack("<Q", prefix)
            if length > MAX_HEADER_BYTES:
                raise ValueError(f"its header claims {length} bytes")
            header = json.loads(file.read(length))
        return {name: (str(info["dtype"]), tuple(int(n) for n in info["shape"])) for name, info in header.items() if name != "__metadata__"}
    except OSError as err:
        raise ModelLoadError(str(path), key, f"cannot be read ({err.strerror or err})") from None
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise ModelLoadError(str(path), key, f"is damaged: not a safetensors weights file ({err}); restore it") from None


def _first(
    tensors: dict[str, tuple[str, tuple[int, ...], str]], suffix: str, part: str, ndim: int
) -> tuple[str, tuple[int, ...], str] | None:
    for name, (dtype, shape, _file) in tensors.items():
        if name.endswith(suffix) and part in name and len(shape) == ndim and dtype not in PACKED_DTYPES:
            return name, shape, tensors[name][2]
    return None


def _layers(tensors: dict[str, tuple[str, tuple[int, ...], str]], pattern: re.Pattern[str]) -> _Found | None:
    indices = [(int(m.group(1)), tensors[name][2]) for name in tensors if (m := pattern.search(name))]
    if not indices:
        return None
    top, file = max(indices)
    return _Found(top + 1, f"{file} holds layers 0-{top}")


def weight_sizes(tensors: dict[str, tuple[str, tuple[int, ...], str]]) -> dict[str, _Found]:
    """The sizes the weights imply, by config key (only those the weights show)."""
    found: dict[str, _Found] = {}

    def take(suffix: str, part: str, ndim: int, axes: dict[str, int]) -> None:
        hit = _first(tensors, suffix, part, ndim)
        if hit is not None:
            name, shape, file = hit
            for config_key, axis in axes.items():
                found.setdefault(config_key, _Found(shape[axis], f"{file}: {name} {list(shape)}"))

    take("embed_tokens.weight", "language_model", 2, {"text_config.vocab_size": 0, "text_config.hidden_size": 1})
    take("mlp.gate_proj.weight", "language_model", 2, {"text_config.intermediate_size": 0, "text_config.hidden_size": 1})
    take(
        "patch_embedding.weight",
        "vision_tower",
        4,
        {"vision_config.hidden_size": 0, "vision_config.num_channels": 1, "vision_config.patch_size": 2},
    )
    take("mlp.fc1.weight", "vision_tower", 2, {"vision_config.intermediate_size": 0, "vision_config.hidden_size": 1})
    # The conv-stem tower (DPT's hybrid ViT): its patches come from the BiT stem, so only the ViT's sizes show.
    take("intermediate.dense.weight", "vision_tower", 2, {"vision_config.intermediate_size": 0, "vision_config.hidden_size": 1})
    for config_key, pattern in (("text_config.num_hidden_layers", _TEXT_LAYER), ("vision_config.num_hidden_layers", _VISION_LAYER)):
        layers = _layers(tensors, pattern)
        if layers is not None:
            found[config_key] = layers
    return found


def config_sizes(config: Any) -> dict[str, int]:
    """The sizes a loaded transformers config means, its defaults included, by config key."""
    sizes: dict[str, int] = {}
    for part in ("text_config", "vision_config"):
        sub = getattr(config, part, None)
        for name in ("vocab_size", "hidden_size", "intermediate_size", "num_hidden_layers", "num_channels", "patch_size"):
            value = getattr(sub, name, None) if sub is not None else None
            if isinstance(value, int):
                sizes[f"{part}.{name}"] = value
    return sizes


def check_model_shapes(model_dir: Path, key: str = "predictor.model") -> None:
    """Refuse a folder whose ``config.json`` means other sizes than its weights hold.

    Args:
        model_dir: A LLaVA-family folder (its ``config.json`` is known to name one).
        key: The configuration key that named it, for errors.

    Raises:
        ModelLoadError: The config cannot be read, or a size differs from the weights' (one line
            naming both).
    """
    from transformers import AutoConfig

    model_dir = Path(model_dir)
    try:
        config = AutoConfig.from_pretrained(model_dir, local_files_only=True)
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise ModelLoadError(
            str(model_dir / "config.json"), key, f"is not a usable model config ({type(err).__name__}: {str(err).splitlines()[0][:200]})"
        ) from None
    tensors = read_tensor_shapes(model_dir, key)
    if not tensors:
        return  # no weights to compare with; the loader says what is missing
    expected = config_sizes(config)
    found = weight_sizes(tensors)
    order = {name: k for k, name in enumerate(SHOWN_FIRST)}
    wrong = sorted(
        ((name, expected[name], found[name]) for name in found if name in expected and expected[name] != found[name].value),
        key=lambda item: order.get(item[0], len(order)),
    )
    if wrong:
        shown = wrong[:MAX_SHOWN]
        more = f" (and {len(wrong) - len(shown)} more)" if len(wrong) > len(shown) else ""
        files = ", ".join(sorted({t[2] for t in tensors.values()}))
        raise ModelLoadError(
            str(model_dir),
            key,
            f"config.json means {', '.join(f'{name}={value}' for name, value, _ in shown)}{more} (transformers' defaults fill in "
            f"what it leaves out), but {files} holds {', '.join(str(f.value) for _, _, f in shown)} (e.g. {shown[0][2].evidence}); "
            "write the sizes the weights were saved with into config.json, or restore the folder",
        )
