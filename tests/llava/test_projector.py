"""A v0-style linear projector (the paper's LLaVA-7B v0) through transformers' LLaVA: built,
loaded, trained as one linear layer; and the base model described for run cards."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.llava.projector import describe_base, frozen_projector_parameters, is_linear_projector, make_linear_projector
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
from rtgrasp_robot.training.strategies import apply_strategy


@pytest.fixture(scope="module")
def linear_dir(tmp_path_factory) -> Path:
    return build_tiny_vlm(tmp_path_factory.mktemp("v0") / "model", TinySpec(linear_projector=True))


def test_a_saved_linear_projector_loads_as_one_linear_map(linear_dir: Path) -> None:
    import torch

    from rtgrasp_robot.llava.loading import load_vlm

    model = load_vlm(linear_dir).model
    assert is_linear_projector(model) and model.config.projector_hidden_act == "linear"
    projector = model.model.multi_modal_projector
    features = torch.randn(3, 5, projector.linear_1.in_features, generator=torch.Generator().manual_seed(0))
    expected = features @ projector.linear_1.weight.T + projector.linear_1.bias
    torch.testing.assert_close(projector(features), expected)


def test_v0_weights_go_into_the_first_layer(tmp_path: Path) -> None:
    import torch
    from transformers import LlavaForConditionalGeneration

    model = LlavaForConditionalGeneration.from_pretrained(build_tiny_vlm(tmp_path / "mlp"))
    assert not is_linear_projector(model)
    first = model.model.multi_modal_projector.linear_1
    draw = torch.Generator().manual_seed(0)
    weight, bias = torch.randn(first.weight.shape, generator=draw), torch.randn(first.out_features, generator=draw)
    make_linear_projector(model, weight, bias)
    features = torch.randn(2, first.in_features, generator=draw)
    torch.testing.assert_close(model.model.multi_modal_projector(features), features @ weight.T + bias)
    with pytest.raises(ValueError, match="linear projector for this model"):
        make_linear_projector(model, weight.T, bias)


@pytest.mark.parametrize("strategy", ["pretrain", "lora"])
def test_training_keeps_the_second_layer_the_identity(linear_dir: Path, strategy: str) -> None:
    from transformers import LlavaForConditionalGeneration

    model = apply_strategy(LlavaForConditionalGeneration.from_pretrained(linear_dir), strategy, lora_r=2, lora_alpha=4)
    trainable = {n for n, p in model.named_parameters() if p.requires_grad and "multi_modal_projector" in n}
    assert trainable and all(".linear_1." in n for n in trainable)
    assert frozen_projector_parameters(model) and not any(p.requires_grad for p in frozen_projector_parameters(model))


def test_the_predictor_runs_a_linear_projector_model(linear_dir: Path) -> None:
    from rtgrasp_robot.geometry.calibration_file import Intrinsics
    from rtgrasp_robot.predictors.predictor import Observation
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor
    from rtgrasp_robot.rgbd import CropView

    k = Intrinsics(width_px=400, height_px=400, fx_px=600.0, fy_px=600.0, cx_px=200.0, cy_px=200.0)
    image = np.zeros((400, 400, 3), np.uint8)
    prediction = RtGraspPredictor(RtGraspPredictorConfig(model=str(linear_dir), max_reasoning_tokens=4), model_dir=linear_dir).predict(
        Observation(CropView(image, np.zeros((400, 400), np.float32), k, 0, 0), "Predict a grasp pose for the object in the image.")
    )
    assert prediction.text.splitlines()[-1].startswith("Grasp: [x=")


def test_the_base_model_is_described(linear_dir: Path, tmp_path: Path) -> None:
    from transformers import AutoProcessor, LlavaForConditionalGeneration

    def describe(folder: Path) -> dict:
        return describe_base(LlavaForConditionalGeneration.from_pretrained(folder), AutoProcessor.from_pretrained(folder))

    linear, mlp = describe(linear_dir), describe(build_tiny_vlm(tmp_path / "mlp"))
    assert linear["projector"].startswith("linear (v0-style") and mlp["projector"].startswith("MLP (two linear layers, gelu)")
    assert mlp["vision_tower"].startswith("clip_vision_model, 400 px") and mlp["language_model"].startswith("llama, 2 layers")
    assert "processor's own" in mlp["chat_template"] and "LLaVA-7B v0" in mlp["paper_base_model"]
