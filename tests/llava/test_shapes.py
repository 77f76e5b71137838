"""A model folder whose config.json means other sizes than its weights hold is refused before
anything is built, in one line naming both (issue 32)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from rtgrasp_robot.errors import ModelLoadError
from rtgrasp_robot.llava.loading import load_vlm
from rtgrasp_robot.llava.shapes import check_model_shapes, read_tensor_shapes
from tests.conftest import REPO

SHIPPED = REPO / "models" / "rt-sim-tiny"
"""The conv-stem model (a DPT hybrid vision tower)."""
SHIPPED_CLIP = REPO / "models" / "no-reasoning-a-sim-tiny"
"""The CLIP-tower model."""


def _copy(tmp_path: Path, config: dict | None = None, model: Path = SHIPPED) -> Path:
    copy = Path(shutil.copytree(model, tmp_path / "model"))
    (copy / "checksums.sha256").unlink()  # the test changes files the list pins
    if config is not None:
        (copy / "config.json").write_text(json.dumps(config))
    return copy


@pytest.fixture
def nothing_is_built(monkeypatch):
    from transformers import LlavaForConditionalGeneration

    def refuse(self, *args, **kwargs):
        raise AssertionError("a model was built before its shapes were checked")

    monkeypatch.setattr(LlavaForConditionalGeneration, "__init__", refuse)


def test_the_shipped_models_config_matches_its_weights() -> None:
    check_model_shapes(SHIPPED)
    shapes = read_tensor_shapes(SHIPPED)
    assert shapes["language_model.model.embed_tokens.weight"][1] == (1000, 128)


def test_a_bare_llava_config_beside_tiny_weights_is_refused_without_building_the_7b_default(tmp_path, nothing_is_built) -> None:
    copy = _copy(tmp_path, {"model_type": "llava"})
    with pytest.raises(ModelLoadError) as caught:
        load_vlm(copy, device="cpu")
    message = str(caught.value)
    assert "\n" not in message
    assert "text_config.hidden_size=4096" in message and "model.safetensors holds 128" in message, message
    assert "config.json" in message and str(copy) in message


def _edited(part: str, name: str, value: int, model: Path = SHIPPED) -> dict:
    config = json.loads((model / "config.json").read_text())
    config[part][name] = value
    return config


@pytest.mark.parametrize(
    ("model", "part", "name", "value", "held"),
    [
        (SHIPPED, "text_config", "hidden_size", 256, 128),
        (SHIPPED, "text_config", "num_hidden_layers", 6, 4),
        (SHIPPED, "text_config", "vocab_size", 1200, 1000),
        (SHIPPED, "text_config", "intermediate_size", 512, 256),
        (SHIPPED, "vision_config", "hidden_size", 96, 64),
        (SHIPPED, "vision_config", "num_hidden_layers", 3, 2),
        (SHIPPED, "vision_config", "intermediate_size", 256, 128),
        (SHIPPED_CLIP, "vision_config", "hidden_size", 96, 64),
        (SHIPPED_CLIP, "vision_config", "num_hidden_layers", 3, 2),
        (SHIPPED_CLIP, "vision_config", "patch_size", 20, 10),
    ],
    ids=lambda v: v.name if isinstance(v, Path) else str(v),
)
def test_one_size_that_differs_from_the_weights_is_named_with_both_values(
    tmp_path, nothing_is_built, model, part, name, value, held
) -> None:
    copy = _copy(tmp_path, _edited(part, name, value, model), model)
    with pytest.raises(ModelLoadError, match=rf"{part}\.{name}={value}\b.*holds {held}\b"):
        load_vlm(copy, device="cpu")


@pytest.mark.parametrize("damage", [b"", b"\x05\x00", (10**12).to_bytes(8, "little") + b"{}", (5).to_bytes(8, "little") + b"[1,2"])
def test_a_weights_file_that_is_no_safetensors_file_is_named(tmp_path, damage: bytes) -> None:
    copy = _copy(tmp_path)
    (copy / "model.safetensors").write_bytes(damage)
    with pytest.raises(ModelLoadError, match=r"model\.safetensors: predictor\.model: is damaged: not a safetensors weights file"):
        check_model_shapes(copy)
