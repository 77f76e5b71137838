"""The weighted loss: which tokens are the pose and which name the category, the weights the
collator gives them, the loss they make, and ``train --pose-weight`` and ``--category-weight``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.answer import Pose, answer_format
from rtgrasp_robot.cli.main import main
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
from rtgrasp_robot.training.data import IGNORE, Collator
from rtgrasp_robot.training.loss import LOSS_WEIGHTS, pose_start, token_weights, weighted_token_loss
from rtgrasp_robot.training.train import TrainSettings, train
from tests.training.workspaces import training_workspace

IMAGE = np.zeros((400, 400, 3), np.uint8)
INSTRUCTION = "Predict a grasp pose for the object in the image."
REASONING = "The object is a mug. Grasp it by the handle, never the rim."


@pytest.fixture(scope="module", params=["byte-level", "llama"])
def processor(request, tmp_path_factory):
    from transformers import AutoProcessor

    spec = TinySpec(tokenizer=request.param, image_size_px=40, patch_size_px=10, text_hidden=32, text_layers=1)
    return AutoProcessor.from_pretrained(build_tiny_vlm(tmp_path_factory.mktemp(request.param) / "m", spec))


def rt_answer(x: float = 0.512) -> str:
    return answer_format("rt").format(Pose(x, 0.433, -0.785), REASONING)


def test_the_pose_starts_at_its_marker_or_is_the_whole_answer() -> None:
    answer = rt_answer()
    assert answer[pose_start(answer) :].startswith("Grasp: [x=0.512")
    bare = answer_format("no-reasoning-a").format(Pose(0.5, 0.5, 0.0), "")
    assert pose_start(bare) == 0


def test_pose_tokens_weigh_more_and_unsupervised_tokens_nothing(processor) -> None:
    samples = [
        {"image": IMAGE, "instruction": INSTRUCTION, "answer": rt_answer()},
        {"image": IMAGE, "instruction": INSTRUCTION, "answer": answer_format("rt").format(Pose(0.1, 0.2, 0.3), "A bowl.")},
    ]
    assert LOSS_WEIGHTS not in Collator(processor)(samples), "weight 1 leaves the batch as it was"
    batch = Collator(processor, pose_weight=4.0)(samples)
    weights, labels, ids = batch[LOSS_WEIGHTS], batch["labels"], batch["input_ids"]
    assert weights.shape == labels.shape
    assert bool((weights[labels == IGNORE] == 0).all()) and bool((weights[labels != IGNORE] > 0).all())
    tokenizer = processor.tokenizer
    for i, sample in enumerate(samples):
        pose = tokenizer.decode(ids[i][weights[i] == 4.0])
        reasoning = tokenizer.decode(ids[i][weights[i] == 1.0])
        answer = sample["answer"]
        assert pose.replace(" ", "") == (answer[pose_start(answer) :] + tokenizer.eos_token).replace(" ", "")
        assert reasoning.strip() == answer[: pose_start(answer)].strip()


def test_the_loss_is_the_model_loss_at_weight_1_and_shifts_towards_the_pose_above_it(tmp_path: Path) -> None:
    import torch
    from transformers import AutoProcessor, LlavaForConditionalGeneration

    folder = build_tiny_vlm(tmp_path / "model", TinySpec(image_size_px=40, patch_size_px=10, text_hidden=32, text_layers=1))
    model, own = LlavaForConditionalGeneration.from_pretrained(folder), AutoProcessor.from_pretrained(folder)
    samples = [{"image": IMAGE, "instruction": INSTRUCTION, "answer": rt_answer(x)} for x in (0.512, 0.25)]
    plain = Collator(own)(samples)
    heavy = Collator(own, pose_weight=8.0)(samples)
    counts = [int((heavy[LOSS_WEIGHTS][i] == 8.0).sum()) for i in range(2)]
    inputs = {k: v for k, v in plain.items() if k != "labels"}
    with torch.no_grad():
        logits = model(**inputs).logits
        reference = model(**inputs, labels=plain["labels"]).loss
        ones = token_weights(plain["labels"], plain["attention_mask"], counts, 1.0)
        assert weighted_token_loss(logits, plain["labels"], ones).item() == pytest.approx(reference.item(), rel=1e-5)
        losses = torch.nn.functional.cross_entropy(
            logits[:, :-1].reshape(-1, logits.shape[-1]), plain["labels"][:, 1:].reshape(-1), ignore_index=IGNORE, reduction="none"
        )
        w = heavy[LOSS_WEIGHTS][:, 1:].reshape(-1)
        got = weighted_token_loss(logits, heavy["labels"], heavy[LOSS_WEIGHTS])
        assert got.item() == pytest.approx(((losses * w).sum() / w.sum()).item(), rel=1e-5)
        assert got.item() != pytest.approx(reference.item(), rel=1e-3)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    spec = TinySpec(image_size_px=40, patch_size_px=10, text_hidden=32, text_layers=1)
    return training_workspace(tmp_path_factory.mktemp("pose-weight"), objects=10, spec=spec)


def first_losses(workspace: Path, name: str, pose_weight: float, category_weight: float = 1.0) -> list[float]:
    settings = TrainSettings(
        data=str(workspace / "data"),
        base=str(workspace / "tiny"),
        out=str(workspace / name),
        strategy="full",
        max_steps=2,
        batch_size=4,
        per_device_batch=2,
        save_steps=100,
        validate_every=0,
        validation_samples=1,
        learning_rate=1e-3,
        pose_weight=pose_weight,
        category_weight=category_weight,
    )
    card = train(settings)
    assert card["settings"]["pose_weight"] == pose_weight and card["settings"]["category_weight"] == category_weight
    return card["losses"]


def test_train_with_a_pose_weight_trains_on_the_weighted_loss(workspace: Path) -> None:
    plain, weighted = first_losses(workspace, "plain", 1.0), first_losses(workspace, "weighted", 8.0)
    assert len(plain) == len(weighted) == 2 and all(np.isfinite(weighted))
    # the same model and the same first batch: only the weighting differs
    assert weighted[0] != pytest.approx(plain[0], rel=1e-3)
    named = first_losses(workspace, "named", 1.0, category_weight=8.0)
    assert all(np.isfinite(named)) and named[0] != pytest.approx(plain[0], rel=1e-6), (
        "a random model's losses differ little from token to token"
    )


TEMPLATES = {"mug": ("This is a mug with a handle. Grasp the handle.",), "bowl": ("This is a bowl. Grasp the rim.",)}


def test_the_tokens_that_name_the_category_weigh_the_category_weight(processor) -> None:
    answers = [answer_format("rt").format(Pose(0.5, 0.5, 0.0), text) for text in (*TEMPLATES["mug"], *TEMPLATES["bowl"], REASONING)]
    samples = [{"image": IMAGE, "instruction": INSTRUCTION, "answer": a} for a in answers]
    batch = Collator(processor, pose_weight=4.0, category_weight=16.0, templates=TEMPLATES)(samples)
    weights, ids = batch[LOSS_WEIGHTS], batch["input_ids"]
    tokenizer = processor.tokenizer
    named = [tokenizer.decode(ids[i][weights[i] == 16.0]).replace(" ", "") for i in range(3)]
    assert named[0] and "mug".startswith(named[0]), named
    assert named[1] and "bowl".startswith(named[1]), named
    assert named[2] == "", "a reasoning that follows no template names nothing"
    for i in range(3):
        assert int((weights[i] == 4.0).sum()) == int(
            (Collator(processor, pose_weight=4.0)(samples[i : i + 1])[LOSS_WEIGHTS][0] == 4.0).sum()
        )


@pytest.mark.parametrize("option", ["--pose-weight", "--category-weight"])
@pytest.mark.parametrize("value", ["0", "-1"])
def test_a_weight_that_is_not_positive_exits_2_with_one_line(tmp_path: Path, capsys, value: str, option: str) -> None:
    rc = main(["train", "--data", str(tmp_path), "--base", str(tmp_path), "--out", str(tmp_path / "run"), option, value])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and option in err and "\n" not in err
