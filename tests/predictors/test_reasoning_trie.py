"""Reasoning held to the templates: the token trie, its logits processor, and the rtgrasp
predictor with ``predictor.reasoning=templates`` on tiny models built in code."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from rtgrasp_robot.answer import POSE_MARKER, split_answer
from rtgrasp_robot.answer.templates import TEMPLATES_FILE, TEMPLATES_FORMAT, TEMPLATES_PATH, load_templates
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.reasoning_trie import TemplateConstraint, TemplateTrie
from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor, model_templates
from tests.predictors.test_rtgrasp import observation

TEMPLATES = {
    "mug": ("This is a mug with a handle. Grasp the handle.", "A mug is a cup with a handle; grasp the handle."),
    "bowl": ("This is a bowl, open and round. Grasp the rim.",),
    "box": ("This is a box. Grasp across its narrow sides.",),
}
PROMPT = "USER: <image>\nWhere should the gripper grasp? ASSISTANT:"


@pytest.fixture(scope="module", params=["byte-level", "llama"])
def tokenizer(request, tmp_path_factory):
    from transformers import AutoProcessor

    spec = TinySpec(tokenizer=request.param, image_size_px=40, patch_size_px=10, text_hidden=32, text_layers=1)
    return AutoProcessor.from_pretrained(build_tiny_vlm(tmp_path_factory.mktemp(request.param) / "m", spec)).tokenizer


def greedy_walk(trie: TemplateTrie, eos: int, vocabulary: int, seed: int) -> list[int]:
    """Decode random scores under the constraint, as the lean decoder does, until the end token."""
    import torch

    constraint = TemplateConstraint(trie, eos)
    state, ids = constraint.start(), []
    generator = torch.Generator().manual_seed(seed)
    for _ in range(trie.depth + 1):
        scores = torch.randn((vocabulary,), generator=generator)
        allowed = constraint.allowed(state)
        token = int(allowed[scores[allowed].argmax()])
        if token == eos:
            return ids
        ids.append(token)
        state = constraint.advance(state, token)
    raise AssertionError("the end token was never allowed within the trie's depth")


def test_each_templates_tokens_are_those_of_the_training_text(tokenizer) -> None:
    trie = TemplateTrie.from_templates(tokenizer, PROMPT, TEMPLATES)
    for template, ids in trie.sequences.items():
        whole = tokenizer(PROMPT + " " + template + "\n" + POSE_MARKER, add_special_tokens=False)["input_ids"]
        start = len(tokenizer(PROMPT, add_special_tokens=False)["input_ids"])
        assert whole[start : start + len(ids)] == ids
        assert template in tokenizer.decode(ids).replace("\n", "")


def test_decoding_under_the_processor_writes_one_whole_template(tokenizer) -> None:
    trie = TemplateTrie.from_templates(tokenizer, PROMPT, TEMPLATES)
    written = set()
    for seed in range(12):
        ids = greedy_walk(trie, tokenizer.eos_token_id, len(tokenizer), seed)
        matches = [t for t, seq in trie.sequences.items() if seq == ids]
        assert len(matches) == 1, tokenizer.decode(ids)
        written.add(matches[0])
    assert len(written) > 1, "random scores choose among the templates"


def test_the_constraint_allows_only_template_tokens_and_the_end_only_at_a_template_end(tokenizer) -> None:
    trie = TemplateTrie.from_templates(tokenizer, PROMPT, TEMPLATES)
    eos = tokenizer.eos_token_id
    constraint = TemplateConstraint(trie, eos)
    state = constraint.start()
    assert set(constraint.allowed(state).tolist()) == {seq[0] for seq in trie.sequences.values()}
    sequence = trie.sequences[TEMPLATES["box"][0]]
    for token in sequence:
        assert eos not in constraint.allowed(state).tolist()
        state = constraint.advance(state, token)
    assert eos in constraint.allowed(state).tolist() and state.template == TEMPLATES["box"][0]
    assert trie.template_of(sequence) == trie.template_of([*sequence, eos]) == TEMPLATES["box"][0]
    assert trie.template_of(sequence[:-1]) is None
    stray = next(t for t in range(len(tokenizer)) if t not in {seq[0] for seq in trie.sequences.values()} and t != eos)
    with pytest.raises(ValueError, match="leaves the templates"):
        constraint.advance(constraint.start(), stray)


def test_as_a_logits_processor_the_constraint_masks_what_it_does_not_allow(tokenizer) -> None:
    import torch

    trie = TemplateTrie.from_templates(tokenizer, PROMPT, TEMPLATES)
    processor = TemplateConstraint(trie, tokenizer.eos_token_id).logits_processor()
    scores = processor(torch.zeros((1, 3), dtype=torch.long), torch.zeros((1, len(tokenizer))))
    assert set(torch.isfinite(scores[0]).nonzero().flatten().tolist()) == {seq[0] for seq in trie.sequences.values()}


def test_the_deciding_tokens_are_where_the_categories_part(tokenizer) -> None:
    trie = TemplateTrie.from_templates(tokenizer, PROMPT, TEMPLATES)
    for category, templates in TEMPLATES.items():
        for template in templates:
            ids = trie.sequences[template]
            positions = trie.deciding_positions(ids)
            decided = ids[: positions[-1] + 1]
            others = [trie.sequences[t] for c, ts in TEMPLATES.items() if c != category for t in ts]
            assert not any(o[: len(decided)] == decided for o in others), "after the last deciding token one category is left"
            undecided = ids[: positions[-1]]
            assert any(o[: len(undecided)] == undecided for o in others), "before it, another category was still open"
    assert trie.deciding_positions([]) == []


@pytest.fixture(scope="module")
def tiny_rt(tmp_path_factory) -> Path:
    model = build_tiny_vlm(tmp_path_factory.mktemp("tiny-rt") / "model")
    doc = {"format": TEMPLATES_FORMAT, "categories": {k: list(v) for k, v in TEMPLATES.items()}}
    (model / TEMPLATES_FILE).write_text(yaml.safe_dump(doc))
    return model


@pytest.mark.parametrize("decoder", ["lean", "generate"])
def test_a_random_model_held_to_the_templates_answers_with_one_of_them(tiny_rt: Path, decoder: str) -> None:
    model = RtGraspPredictor(RtGraspPredictorConfig(model=str(tiny_rt), reasoning="templates", decoder=decoder), model_dir=tiny_rt)
    assert model_templates(model.vlm) == tiny_rt / TEMPLATES_FILE
    known = {t for ts in TEMPLATES.values() for t in ts}
    free = RtGraspPredictor(RtGraspPredictorConfig(model=str(tiny_rt), max_reasoning_tokens=24, decoder=decoder), vlm=model.vlm)
    for seed in range(3):
        image = np.random.default_rng(seed).integers(0, 256, (400, 400, 3), dtype=np.uint8)
        held = model.predict(observation(image))
        assert split_answer(held.text)[0] in known, held.text
        assert split_answer(free.predict(observation(image)).text)[0] not in known, "a random model decoding freely writes no template"


def test_without_a_templates_file_the_model_is_held_to_the_shipped_templates(tiny_rt: Path, tmp_path: Path) -> None:
    bare = tmp_path / "model"
    shutil.copytree(tiny_rt, bare)
    (bare / TEMPLATES_FILE).unlink()
    model = RtGraspPredictor(RtGraspPredictorConfig(model=str(bare), reasoning="templates", variant="rt"), model_dir=bare)
    assert model_templates(model.vlm) == TEMPLATES_PATH
    shipped = {t for ts in load_templates().by_category.values() for t in ts}
    assert split_answer(model.predict(observation(np.zeros((400, 400, 3), np.uint8))).text)[0] in shipped


def test_templates_for_a_variant_whose_reasoning_is_more_than_a_template_is_refused(tiny_rt: Path) -> None:
    with pytest.raises(ConfigError, match="predictor.reasoning=free"):
        RtGraspPredictor(RtGraspPredictorConfig(model=str(tiny_rt), reasoning="templates", variant="rt-located"), model_dir=tiny_rt)
