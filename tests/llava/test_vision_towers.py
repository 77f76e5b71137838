"""The vision towers of the tiny LLaVA: the conv-stem tower is a stock transformers model that
saves, loads and answers through the same code as the CLIP one, and its options are checked."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
from rtgrasp_robot.llava.vision_towers import VISION_TOWERS, ConvStemTower, vision_tower

CONV = TinySpec(
    vision_tower="conv-stem",
    image_size_px=64,
    patch_size_px=16,
    vision_hidden=32,
    vision_layers=1,
    text_hidden=32,
    text_layers=1,
    vocab_size=500,
    sincos_positions=True,
)


@pytest.fixture(scope="module")
def conv_folder(tmp_path_factory) -> Path:
    return build_tiny_vlm(tmp_path_factory.mktemp("conv") / "model", CONV)


def test_the_conv_stem_tower_is_a_hybrid_vit_behind_convolutions(conv_folder: Path) -> None:
    import torch
    from transformers import LlavaForConditionalGeneration

    config = json.loads((conv_folder / "config.json").read_text())
    vision = config["vision_config"]
    assert vision["model_type"] == "dpt" and vision["is_hybrid"] and vision["backbone_config"]["model_type"] == "bit"
    model = LlavaForConditionalGeneration.from_pretrained(conv_folder)
    convolutions = [m for m in model.model.vision_tower.modules() if isinstance(m, torch.nn.Conv2d)]
    assert len(convolutions) >= 5, "a stem of several convolutions, not one patch projection"
    assert any(c.kernel_size[0] > 1 and c.kernel_size[0] < c.stride[0] * 4 for c in convolutions)
    assert not any(isinstance(m, torch.nn.modules.batchnorm._BatchNorm) for m in model.model.vision_tower.modules()), (
        "no batch statistics: training and inference compute the same function"
    )


def test_the_prompt_has_one_image_token_per_16_px_and_the_tower_fills_them(conv_folder: Path) -> None:
    import torch
    from transformers import AutoProcessor, LlavaForConditionalGeneration

    processor = AutoProcessor.from_pretrained(conv_folder)
    model = LlavaForConditionalGeneration.from_pretrained(conv_folder).eval()
    batch = processor(images=np.zeros((400, 400, 3), np.uint8), text="USER: <image>\nGrasp it. ASSISTANT:", return_tensors="pt")
    assert int((batch["input_ids"] == model.config.image_token_id).sum()) == (64 // 16) ** 2
    with torch.no_grad():
        features = model.model.get_image_features(
            pixel_values=batch["pixel_values"],
            vision_feature_layer=model.config.vision_feature_layer,
            vision_feature_select_strategy=model.config.vision_feature_select_strategy,
        ).pooler_output
        assert tuple(features[0].shape) == (16, 32)
        model(**batch)  # the image features fill the image tokens exactly


def test_a_saved_conv_stem_model_loads_with_the_same_outputs_and_answers(conv_folder: Path, tmp_path: Path) -> None:
    import torch

    from rtgrasp_robot.llava.loading import load_vlm
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor

    vlm = load_vlm(conv_folder)
    vlm.model.save_pretrained(tmp_path / "again")
    vlm.processor.save_pretrained(tmp_path / "again")
    again = load_vlm(tmp_path / "again")
    batch = vlm.processor(images=np.full((400, 400, 3), 90, np.uint8), text="USER: <image>\nGrasp it. ASSISTANT:", return_tensors="pt")
    with torch.no_grad():
        assert torch.equal(vlm.model(**batch).logits, again.model(**batch).logits)
    from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, Turn

    predictor = RtGraspPredictor(
        RtGraspPredictorConfig(model=str(conv_folder), max_reasoning_tokens=4, variant="no-reasoning-a"), vlm=again
    )
    prediction = predictor.answer(Conversation(np.full((400, 400, 3), 90, np.uint8), [Turn("user", "Grasp it.")]))
    assert 0.0 <= prediction.x <= 1.0 and 0.0 <= prediction.y <= 1.0, "constrained decoding gives a pose"


def test_sincos_positions_reach_the_conv_stem_tower(conv_folder: Path) -> None:
    import torch
    from transformers import LlavaForConditionalGeneration

    table = ConvStemTower().position_table(LlavaForConditionalGeneration.from_pretrained(conv_folder).model.vision_tower)
    assert table.shape == (1 + 4 * 4, 32) and torch.all(table[0] == 0)
    assert torch.allclose(table[1:5, 0], torch.sin(torch.arange(4.0)), atol=1e-6)


def test_the_image_differs_in_a_thin_detail_and_so_do_the_image_features(conv_folder: Path) -> None:
    import torch
    from transformers import AutoProcessor, LlavaForConditionalGeneration

    processor = AutoProcessor.from_pretrained(conv_folder)
    model = LlavaForConditionalGeneration.from_pretrained(conv_folder).eval()
    plain = np.full((400, 400, 3), 200, np.uint8)
    handle = plain.copy()
    handle[180:220, 150:160] = 20  # a 10 px bar, inside one token's 100 px of the crop
    pixels = processor.image_processor([plain, handle], return_tensors="pt")["pixel_values"]
    with torch.no_grad():
        a, b = model.model.get_image_features(
            pixel_values=pixels, vision_feature_layer=-1, vision_feature_select_strategy="default"
        ).pooler_output
    assert not torch.allclose(a, b)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"patch_size_px": 10, "image_size_px": 60}, "--patch-size 16"),
        ({"vision_hidden": 48}, "divisible by 32"),
        ({"image_size_px": 72}, "not a multiple"),
    ],
)
def test_sizes_the_conv_stem_cannot_build_are_refused(changes: dict, message: str, tmp_path: Path) -> None:
    from dataclasses import replace

    spec = replace(CONV, **changes)
    assert message in (vision_tower("conv-stem").check(spec) or "")
    with pytest.raises(ValueError, match=message.replace("-", r"\-")):
        build_tiny_vlm(tmp_path / "m", spec)
    assert vision_tower("clip").check(TinySpec()) is None


def test_an_unknown_tower_names_the_known_ones() -> None:
    with pytest.raises(ValueError, match="clip, conv-stem"):
        vision_tower("resnet")
    assert set(VISION_TOWERS) == {"clip", "conv-stem"}


def test_model_tiny_builds_a_conv_stem_model_from_the_command_line(tmp_path: Path) -> None:
    out = tmp_path / "m"
    assert (
        main(
            [
                "model",
                "tiny",
                "--out",
                str(out),
                "--vision-tower",
                "conv-stem",
                "--image-size",
                "32",
                "--patch-size",
                "16",
                "--vision-hidden",
                "32",
                "--text-hidden",
                "32",
                "--text-layers",
                "1",
                "--vocab-size",
                "500",
            ]
        )
        == 0
    )
    config = json.loads((out / "config.json").read_text())
    assert config["vision_config"]["model_type"] == "dpt" and config["vision_feature_layer"] == -1


def test_model_tiny_refuses_a_conv_stem_patch_size_with_one_line(tmp_path: Path, capsys) -> None:
    assert (
        main(["model", "tiny", "--out", str(tmp_path / "m"), "--vision-tower", "conv-stem", "--image-size", "60", "--patch-size", "10"])
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert "--patch-size 16" in err and "\n" not in err
    assert not (tmp_path / "m").exists()
