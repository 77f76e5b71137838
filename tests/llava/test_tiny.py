"""The tiny LLaVA built in code: its tokenizer writes one token per digit, and its vision tower
can start with sine-cosine patch positions."""

from __future__ import annotations

import math

import pytest

from rtgrasp_robot.llava.tiny import TinySpec, _sincos_positions, build_tiny_vlm


def test_tokenizer_writes_one_token_per_digit_and_round_trips(tmp_path) -> None:
    from transformers import AutoTokenizer

    tokenizer = AutoTokenizer.from_pretrained(build_tiny_vlm(tmp_path / "m", TinySpec(vocab_size=600)))
    text = "The object is a mug.\nGrasp: [x=0.512, y=0.433, theta=-1.285]"
    ids = tokenizer(text, add_special_tokens=False)["input_ids"]
    pieces = [tokenizer.decode([i]) for i in ids]
    numbers = [p for p in pieces if any(c.isdigit() for c in p)]
    assert numbers and all(len(p.strip(" =-.")) == 1 for p in numbers), pieces
    assert "".join(numbers).count("5") == 2
    assert tokenizer.decode(ids) == text


def test_sincos_positions_give_every_patch_its_own_code(tmp_path) -> None:
    import torch
    from transformers import LlavaForConditionalGeneration

    spec = TinySpec(image_size_px=80, patch_size_px=10, vision_hidden=32, sincos_positions=True)
    model = LlavaForConditionalGeneration.from_pretrained(build_tiny_vlm(tmp_path / "m", spec))
    table = model.model.vision_tower.embeddings.position_embedding.weight.detach()
    assert table.shape == (1 + 8 * 8, 32)
    assert torch.all(table[0] == 0)
    patches = table[1:]
    # a patch's first column encodes its column, sin(col * 1): rows repeat it, columns change it
    assert torch.allclose(patches[0:8, 0], torch.sin(torch.arange(8.0)), atol=1e-6)
    assert torch.allclose(patches[8:16, 0], patches[0:8, 0])
    distances = torch.cdist(patches, patches) + torch.eye(64) * 1e9
    assert distances.min() > 0.1  # no two patches share a code
    neighbour, far = torch.dist(patches[0], patches[1]), torch.dist(patches[0], patches[63])
    assert neighbour < far


def test_random_positions_stay_random_without_the_option(tmp_path) -> None:
    from transformers import LlavaForConditionalGeneration

    spec = TinySpec(image_size_px=80, patch_size_px=10, vision_hidden=32)
    model = LlavaForConditionalGeneration.from_pretrained(build_tiny_vlm(tmp_path / "m", spec))
    table = model.model.vision_tower.embeddings.position_embedding.weight.detach()
    assert not math.isclose(float(table[0].abs().sum()), 0.0)


def test_sincos_refuses_a_table_that_is_not_a_square_grid() -> None:
    import torch

    with pytest.raises(ValueError, match="square grid"):
        _sincos_positions(torch.zeros(1 + 10, 32))
    with pytest.raises(ValueError, match="divisible by 4"):
        _sincos_positions(torch.zeros(1 + 16, 30))


def test_fan_in_init_scales_the_language_model_and_projector_but_not_the_vision_tower(tmp_path) -> None:
    import torch
    from transformers import LlavaForConditionalGeneration

    def load(fan_in_init: bool):
        spec = TinySpec(image_size_px=80, patch_size_px=10, vision_hidden=32, text_hidden=64, fan_in_init=fan_in_init)
        return LlavaForConditionalGeneration.from_pretrained(build_tiny_vlm(tmp_path / str(fan_in_init), spec))

    default, scaled = load(False), load(True)
    q_proj = scaled.model.language_model.layers[0].self_attn.q_proj.weight
    assert abs(float(q_proj.std()) - 64**-0.5) < 0.02
    assert float(default.model.language_model.layers[0].self_attn.q_proj.weight.std()) < 0.03
    projector = scaled.model.multi_modal_projector.linear_1.weight
    assert abs(float(projector.std()) - 32**-0.5) < 0.03
    embeddings = scaled.model.language_model.embed_tokens
    assert abs(float(embeddings.weight.std()) - 1.0) < 0.1
    assert torch.all(embeddings.weight[embeddings.padding_idx] == 0)
    for (name, a), (_, b) in zip(default.model.vision_tower.named_parameters(), scaled.model.vision_tower.named_parameters()):
        assert torch.equal(a, b), name
