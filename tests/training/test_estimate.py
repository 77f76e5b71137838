"""model estimate: the parameter counts from the shapes match the built models (the tiny one,
a LLaVA-7B built on the meta device), the trainable counts match what each strategy trains, and
the memory and time follow from them as the docstring says."""

from __future__ import annotations

from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.training.estimate import BF16_BYTES, NF4_BYTES, TRAINABLE_BYTES, Shapes, estimate, lora_parameters, parameter_counts


def llava7b_config():
    from transformers import CLIPVisionConfig, LlamaConfig, LlavaConfig

    vision = CLIPVisionConfig(
        hidden_size=1024, intermediate_size=4096, num_hidden_layers=24, num_attention_heads=16, image_size=336, patch_size=14
    )
    text = LlamaConfig(
        vocab_size=32064, hidden_size=4096, intermediate_size=11008, num_hidden_layers=32, num_attention_heads=32, num_key_value_heads=32
    )
    return LlavaConfig(
        vision_config=vision, text_config=text, image_token_id=32000, vision_feature_select_strategy="default", vision_feature_layer=-2
    )


@pytest.fixture(scope="module", params=[False, True], ids=["mlp-projector", "linear-projector"])
def tiny(request, tmp_path_factory) -> Path:
    from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm

    folder = tmp_path_factory.mktemp("tiny")
    build_tiny_vlm(folder, TinySpec(linear_projector=request.param))
    return folder


def trainable_count(model) -> int:
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


def test_the_counts_from_the_shapes_are_the_built_tiny_models(tiny: Path) -> None:
    from transformers import LlavaForConditionalGeneration

    from rtgrasp_robot.training.strategies import apply_strategy

    model = LlavaForConditionalGeneration.from_pretrained(tiny, local_files_only=True)
    shapes = Shapes.from_config(model.config)
    counts = parameter_counts(shapes)
    assert counts["vision"] == sum(p.numel() for p in model.model.vision_tower.parameters())
    assert counts["projector"] == sum(p.numel() for p in model.model.multi_modal_projector.parameters())
    text = sum(p.numel() for p in model.model.language_model.parameters()) + sum(p.numel() for p in model.lm_head.parameters())
    assert counts["text_linear"] + counts["text_other"] == text
    assert estimate(shapes, "full").parameters == sum(p.numel() for p in model.parameters())
    assert estimate(shapes, "pretrain").trainable == trainable_count(apply_strategy(model, "pretrain"))
    lora = apply_strategy(LlavaForConditionalGeneration.from_pretrained(tiny, local_files_only=True), "lora", lora_r=8)
    assert estimate(shapes, "lora", lora_r=8).trainable == trainable_count(lora), "LoRA on every linear layer, and the projector"
    assert estimate(shapes, "lora", lora_r=8).parameters == sum(p.numel() for p in lora.parameters()), "with peft's copy of the projector"


def test_the_llava7b_count_is_the_meta_built_models() -> None:
    import torch
    from transformers import LlavaForConditionalGeneration

    config = llava7b_config()
    with torch.device("meta"):
        model = LlavaForConditionalGeneration(config)
    shapes = Shapes.from_config(config)
    assert estimate(shapes, "full").parameters == sum(p.numel() for p in model.parameters()) == 7_063_427_072
    assert shapes.image_tokens == 576
    # LoRA r 64 on q, k, v, o (4096 -> 4096) and gate, up (4096 -> 11008), down (11008 -> 4096), 32 layers
    assert lora_parameters(shapes, 64) == 32 * 64 * (4 * 8192 + 3 * (4096 + 11008))


def test_memory_and_time_follow_from_the_counts() -> None:
    shapes = Shapes.from_config(llava7b_config())
    counts = parameter_counts(shapes)
    total = sum(v for k, v in counts.items() if k != "projector_trained")
    pre = estimate(shapes, "pretrain", per_device_batch=2, batch=8, prompt_tokens=10, answer_tokens=20, sustained_tflops=100)
    assert pre.weights_bytes == total * BF16_BYTES and pre.trainable_bytes == counts["projector"] * TRAINABLE_BYTES
    assert pre.tokens_per_sample == 1 + 576 + 10 + 20
    double = estimate(shapes, "pretrain", per_device_batch=4, batch=8, prompt_tokens=10, answer_tokens=20, sustained_tflops=100)
    assert double.activations_bytes == 2 * pre.activations_bytes, "activations scale with the samples a pass"
    assert double.step_s == pre.step_s, "the step's compute does not"
    text = counts["text_linear"] + counts["text_other"]
    assert pre.step_flops == (2 * total + 4 * text + 2 * counts["projector"]) * pre.tokens_per_sample * 8
    assert pre.step_s == pytest.approx(pre.step_flops / 100e12)
    qlora, lora = estimate(shapes, "lora", quantize="4bit"), estimate(shapes, "lora")
    assert lora.weights_bytes - qlora.weights_bytes == pytest.approx(counts["text_linear"] * (BF16_BYTES - NF4_BYTES))
    assert qlora.trainable == lora.trainable and qlora.total_bytes < lora.total_bytes
    with pytest.raises(ValueError, match="LoRA only"):
        estimate(shapes, "pretrain", quantize="4bit")


def test_model_estimate_prints_each_strategy_marked_as_an_estimate(tmp_path: Path, capsys) -> None:
    llava7b_config().save_pretrained(tmp_path / "llava7b")  # a config alone: no weights are read
    assert main(["model", "estimate", "--base", str(tmp_path / "llava7b")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("ESTIMATES, not measurements") and "7.06 B parameters" in out and "749 tokens a sample" in out
    rows = {line.split()[0]: line for line in out.splitlines()[2:]}
    assert set(rows) == {"pretrain", "lora", "qlora", "full"}
    assert "21.0 M" in rows["pretrain"] and "7063.4 M" in rows["full"]
    assert main(["model", "estimate", "--base", str(tmp_path / "llava7b"), "--strategy", "qlora"]) == 0
    assert len(capsys.readouterr().out.strip().splitlines()) == 3


def test_model_estimate_of_a_folder_without_a_llava_config_is_one_line(tmp_path: Path, capsys) -> None:
    (tmp_path / "empty").mkdir()
    assert main(["model", "estimate", "--base", str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err
    assert "has no LLaVA config.json the estimate can read" in err and len(err.strip().splitlines()) == 1, err
