"""The same tokens at training and inference, for every variant, with a byte-level BPE and a
Llama-style (SentencePiece-like) tokenizer: the training labels start where generation starts,
and the tokens the model is taught are the tokens constrained decoding allows."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.answer import ANSWER_FORMATS, Pose, answer_format
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.constrained import regex_index, token_texts
from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, Turn
from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor, pose_phase
from rtgrasp_robot.training.data import IGNORE, Collator, GraspSamples, hold_out_images, repeat_categories, source_image

INSTRUCTION = "Predict a grasp pose for the object in the image."
REASONING = "The object is a mug. Grasp it by the handle, never the rim."
REFINEMENT = "grasp the handle instead"
IMAGE = np.zeros((400, 400, 3), np.uint8)


@pytest.fixture(scope="module", params=["byte-level", "llama"])
def tiny_folder(request, tmp_path_factory) -> Path:
    return build_tiny_vlm(tmp_path_factory.mktemp(request.param) / "model", TinySpec(tokenizer=request.param))


@pytest.fixture(scope="module")
def processor(tiny_folder: Path):
    from transformers import AutoProcessor

    return AutoProcessor.from_pretrained(tiny_folder, local_files_only=True)


def ids_of(processor, text: str) -> list[int]:
    return processor(images=IMAGE, text=text, return_tensors="pt")["input_ids"][0].tolist()


@pytest.mark.parametrize("variant", list(ANSWER_FORMATS))
def test_training_tokens_are_the_tokens_inference_continues_with(processor, variant: str) -> None:
    from outlines_core import Guide

    fmt = answer_format(variant)
    answer = fmt.format(Pose(0.512, 0.433, -0.785), REASONING if fmt.reasoning else "")
    collator = Collator(processor)
    batch = collator([{"image": IMAGE, "instruction": INSTRUCTION, "answer": answer}])
    ids, labels = batch["input_ids"][0].tolist(), batch["labels"][0].tolist()
    first_label = next(i for i, label in enumerate(labels) if label != IGNORE)
    prompt = collator.prompt(INSTRUCTION)
    assert prompt.endswith("ASSISTANT:")
    assert ids[:first_label] == ids_of(processor, prompt), "the labels start where generation starts"
    assert ids[-1] == processor.tokenizer.eos_token_id and labels[first_label:] == ids[first_label:]

    continued, regex = pose_phase(fmt, prompt, fmt.split(answer) if fmt.reasoning else "")
    prefix = ids_of(processor, continued)
    assert ids[: len(prefix)] == prefix, "what the constrained phase continues is a prefix of the training text"
    guide = Guide(regex_index(processor.tokenizer, regex))
    for token in ids[len(prefix) : -1]:
        assert token in guide.get_tokens(), f"{processor.tokenizer.convert_ids_to_tokens(token)!r} was taught but is not allowed"
        guide.advance(token)
    assert guide.is_finished()


def test_a_refinement_dialogue_is_trained_on_the_prompt_the_predictor_refines_with(tiny_folder: Path, processor) -> None:
    """Two turns: the whole conversation is the prompt, the last answer the only label."""
    fmt = answer_format("rt")
    wrong, right = fmt.format(Pose(0.301, 0.52, 1.2), REASONING), fmt.format(Pose(0.512, 0.433, -0.785), REASONING)
    conversation = Conversation(IMAGE, [Turn("user", INSTRUCTION)])
    conversation.add("assistant", wrong)
    conversation.add("user", REFINEMENT)
    inference = RtGraspPredictor(RtGraspPredictorConfig(model=str(tiny_folder)), model_dir=tiny_folder).prompt(conversation)
    collator = Collator(processor)
    sample = {"image": IMAGE, "history": conversation.turns[:2], "instruction": REFINEMENT, "answer": right}
    batch = collator([sample, {"image": IMAGE, "instruction": INSTRUCTION, "answer": right}])
    ids, labels = batch["input_ids"][0].tolist(), batch["labels"][0].tolist()
    first_label = next(i for i, label in enumerate(labels) if label != IGNORE)
    assert collator.prompt(REFINEMENT, conversation.turns[:2]) == inference
    assert inference.count("<image>") == 1 and inference.index(wrong) < inference.index(REFINEMENT)
    assert ids[:first_label] == ids_of(processor, inference), "the labels start where the refined answer's generation starts"
    taught = [token for token, label in zip(ids, labels) if label != IGNORE]
    assert processor.tokenizer.decode(taught, skip_special_tokens=True).strip() == right, "only the last answer is taught"


def test_samples_read_a_refinement_dialogue_as_history_and_last_turns(tmp_path: Path) -> None:
    import cv2

    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((8, 8, 3), np.uint8))
    turns = [("human", "<image>\n" + INSTRUCTION), ("gpt", "first"), ("human", REFINEMENT), ("gpt", "second")]
    entry = {"id": "a", "image": "a.png", "conversations": [{"from": who, "value": text} for who, text in turns]}
    sample = GraspSamples([entry], tmp_path)[0]
    assert sample["history"] == [Turn("user", INSTRUCTION), Turn("assistant", "first")]
    assert (sample["instruction"], sample["answer"]) == (REFINEMENT, "second")
    assert GraspSamples([entry | {"conversations": entry["conversations"][2:]}], tmp_path)[0]["history"] == []


def test_a_prompt_that_ends_in_the_separator_would_not_be_a_prefix_of_the_training_text(processor) -> None:
    """What the predictor did before: generate after ``ASSISTANT: `` (a lone space token)."""
    collator = Collator(processor)
    prompt = collator.prompt(INSTRUCTION)
    training = ids_of(processor, collator.text(prompt, answer_format("no-reasoning-a").format(Pose(0.5, 0.5, 0.0))))
    spaced = ids_of(processor, prompt + " ")
    assert training[: len(spaced)] != spaced


def test_a_sentencepiece_word_token_reads_with_its_space(tmp_path: Path) -> None:
    from transformers import AutoTokenizer

    tokenizer = AutoTokenizer.from_pretrained(build_tiny_vlm(tmp_path / "llama", TinySpec(tokenizer="llama")))
    word = tokenizer.convert_tokens_to_ids("▁y=")
    assert word != tokenizer.unk_token_id and tokenizer.convert_tokens_to_string(["▁y="]) == "y=", "decoded alone it loses its space"
    assert word in token_texts(tokenizer)[" y="]


def test_validation_holds_out_whole_source_images() -> None:
    entries = [{"id": f"{i:04d}_{k:03d}", "source_image": f"{i:04d}"} for i in range(20) for k in range(5)]
    train, validation = hold_out_images(entries, 4, seed=3)
    held = {source_image(e) for e in validation}
    assert len(validation) == len(held) == 4, "one sample from each held-out image"
    assert not held & {source_image(e) for e in train} and len(train) == 80
    assert train == [e for e in entries if source_image(e) not in held]
    assert hold_out_images(entries, 4, seed=3) == (train, validation)
    assert source_image({"id": "0123_004"}) == "0123", "datasets built before source_image was recorded"


def test_a_repeated_category_appears_that_many_times_and_the_others_once() -> None:
    entries = [{"id": f"{i:04d}_000", "category": category} for i, category in enumerate(["mug", "box", "mug", "ball"])]
    repeated = repeat_categories(entries, {"mug": 3, "ball": 1})
    assert [e["id"] for e in repeated] == ["0000_000"] * 3 + ["0001_000"] + ["0002_000"] * 3 + ["0003_000"]
    assert repeat_categories(entries, {}) == entries


def test_repeating_a_category_the_data_lacks_names_the_categories_it_has() -> None:
    with pytest.raises(ConfigError, match="--repeat-category.*ball, box, mug"):
        repeat_categories([{"category": c} for c in ("mug", "box", "ball")], {"mugs": 4})
