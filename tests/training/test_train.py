"""Reasoning Tuning on the tiny model: what each strategy trains, the loss mask, resume, end to end."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rtgrasp_robot.answer import read_variant_file
from rtgrasp_robot.answer.templates import TEMPLATES_FILE, TEMPLATES_PATH
from rtgrasp_robot.cli.main import main
from rtgrasp_robot.dataset.build import BuildSettings, build_dataset, load_fold
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.evaluation.evaluate import evaluate_entries
from rtgrasp_robot.llava.tiny import build_tiny_vlm
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor
from rtgrasp_robot.training.data import IGNORE, Collator, GraspSamples, training_entries
from rtgrasp_robot.training.strategies import apply_strategy
from rtgrasp_robot.training.train import TrainSettings, train


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("training")
    truth = write_synthetic_cornell(root / "cornell", objects=10, images_per_object=3)
    write_object_map(root / "map.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    build_dataset(
        root / "cornell", root / "data", root / "map.csv", BuildSettings(samples_per_image=4, workers=1, depth=True), progress=False
    )
    build_tiny_vlm(root / "tiny")
    return root


def load_model(workspace: Path):
    from transformers import AutoProcessor, LlavaForConditionalGeneration

    return (
        AutoProcessor.from_pretrained(workspace / "tiny", local_files_only=True),
        LlavaForConditionalGeneration.from_pretrained(workspace / "tiny", local_files_only=True),
    )


def a_batch(workspace: Path, processor, n: int = 2):
    samples = GraspSamples(training_entries(workspace / "data", "rt", "image-wise", 0)[:n], workspace / "data")
    return Collator(processor)([samples[i] for i in range(n)])


def steps(model, batch, count: int = 3) -> None:
    import torch

    optimiser = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=1e-2)
    with torch.enable_grad():
        for _ in range(count):
            loss = model(**batch).loss
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()


def snapshot(model) -> dict:
    return {name: p.detach().clone() for name, p in model.named_parameters()}


def test_pretraining_changes_only_the_projector(workspace: Path) -> None:
    import torch

    processor, model = load_model(workspace)
    before = snapshot(model)
    steps(apply_strategy(model, "pretrain"), a_batch(workspace, processor))
    for name, p in model.named_parameters():
        same = torch.equal(p, before[name])
        assert same != ("multi_modal_projector" in name), name


def test_lora_changes_only_lora_and_the_projector(workspace: Path) -> None:
    import torch

    processor, model = load_model(workspace)
    before = snapshot(model)
    peft_model = apply_strategy(model, "lora", lora_r=4, lora_alpha=8)
    steps(peft_model, a_batch(workspace, processor))
    changed = []
    for name, p in peft_model.named_parameters():
        base = name.replace("base_model.model.", "", 1).replace(".base_layer", "").replace(".original_module", "")
        if "lora_" in name or "modules_to_save" in name:
            changed.append(name)
            continue
        assert torch.equal(p, before[base]), f"{name} changed"
    assert any("lora_A" in n for n in changed) and any("modules_to_save" in n for n in changed)
    linear = {n.split(".")[-4] for n in changed if "lora_A" in n}
    assert linear == {"q_proj", "k_proj", "v_proj", "o_proj", "gate_proj", "up_proj", "down_proj"}


def test_full_training_changes_every_tensor_that_gets_a_gradient(workspace: Path) -> None:
    import torch

    processor, model = load_model(workspace)
    before = snapshot(model)
    steps(apply_strategy(model, "full"), a_batch(workspace, processor))
    unchanged = [n for n, p in model.named_parameters() if torch.equal(p, before[n])]
    # the vision tower's last layer feeds nothing (LLaVA takes the second-to-last layer's output)
    assert unchanged and all(".vision_tower." in n and ".layers.1." in n or "post_layernorm" in n for n in unchanged), unchanged
    assert all(p.requires_grad for p in model.parameters())


def test_a_full_run_saves_a_whole_model(workspace: Path) -> None:
    train(settings(workspace, "full", strategy="full", max_steps=1, save_steps=100, validate_every=0))
    config = RtGraspPredictorConfig(model=str(workspace / "full" / "model"), max_reasoning_tokens=2)
    RtGraspPredictor(config, model_dir=workspace / "full" / "model")


def test_a_model_trained_on_object_windows_records_the_window_its_predictor_cuts(workspace: Path) -> None:
    from rtgrasp_robot.geometry.windows import read_window_file

    build_dataset(
        workspace / "cornell",
        workspace / "data-window",
        workspace / "map.csv",
        BuildSettings(samples_per_image=1, workers=1, object_window_px=180),
        progress=False,
    )
    train(
        settings(workspace, "windowed", data=str(workspace / "data-window"), strategy="full", max_steps=1, save_steps=100, validate_every=0)
    )
    assert read_window_file(workspace / "windowed" / "model") == read_window_file(workspace / "windowed") == 180.0
    model = RtGraspPredictor(
        RtGraspPredictorConfig(model=str(workspace / "windowed" / "model")), model_dir=workspace / "windowed" / "model"
    )
    assert model.window_side_px == 180.0
    train(settings(workspace, "whole-crops", strategy="full", max_steps=1, save_steps=100, validate_every=0))
    assert read_window_file(workspace / "whole-crops" / "model") is None


def test_the_loss_covers_the_answer_tokens_only(workspace: Path) -> None:
    import torch

    processor, model = load_model(workspace)
    batch = a_batch(workspace, processor, n=1)
    labels = batch["labels"][0]
    ids = batch["input_ids"][0]
    answer = (labels != IGNORE).nonzero().flatten()
    assert (ids == model.config.image_token_id).sum() == 100 and torch.all(labels[ids == model.config.image_token_id] == IGNORE)
    assert torch.equal(labels[answer], ids[answer]) and answer.min() > (ids == model.config.image_token_id).nonzero().max()
    assert (
        processor.tokenizer.decode(ids[answer]).strip().endswith("]" + processor.tokenizer.eos_token)
        or ids[answer][-1] == processor.tokenizer.eos_token_id
    )
    with torch.no_grad():
        logits = model(**{k: v for k, v in batch.items() if k != "labels"}).logits[0]
        manual = torch.nn.functional.cross_entropy(logits[answer - 1], ids[answer])
        loss = model(**batch).loss
        assert loss.item() == pytest.approx(manual.item(), rel=1e-5), "prompt and image tokens add nothing to the loss"
        changed = batch["labels"].clone()
        changed[0, answer[3]] = (changed[0, answer[3]] + 1) % len(processor.tokenizer)
        assert model(**(batch | {"labels": changed})).loss.item() != pytest.approx(loss.item(), rel=1e-6)


def settings(workspace: Path, out: str, **extra) -> TrainSettings:
    values = {
        "data": str(workspace / "data"),
        "base": str(workspace / "tiny"),
        "out": str(workspace / out),
        "strategy": "lora",
        "max_steps": 6,
        "batch_size": 4,
        "per_device_batch": 2,
        "save_steps": 3,
        "validate_every": 3,
        "validation_samples": 2,
        "lora_r": 4,
        "lora_alpha": 8,
    }
    return TrainSettings(**(values | extra))


@pytest.mark.slow
def test_train_shows_one_bar_and_logs_every_step_to_the_run_folder(workspace: Path, capsys) -> None:
    rc = main(
        [
            "train",
            "--data",
            str(workspace / "data"),
            "--base",
            str(workspace / "tiny"),
            "--out",
            str(workspace / "quiet"),
            "--max-steps",
            "4",
            "--batch-size",
            "2",
            "--per-device-batch",
            "2",
            "--lora-r",
            "4",
            "--lora-alpha",
            "8",
            "--save-steps",
            "100",
            "--validate-every",
            "0",
            "--validation-samples",
            "2",
        ]
    )
    captured = capsys.readouterr()
    assert rc == 0
    console = captured.out + captured.err
    assert "{'loss'" not in console and "'learning_rate'" not in console and "train_runtime" not in console, console
    assert "train: step 4/4, loss " in captured.err and "samples/s" in captured.err
    records = [json.loads(line) for line in (workspace / "quiet" / "train_log.jsonl").read_text().splitlines()]
    steps = [r for r in records if "loss" in r]
    assert [r["step"] for r in steps] == [1, 2, 3, 4]
    assert all("learning_rate" in r and "grad_norm" in r for r in steps)
    card = json.loads((workspace / "quiet" / "run_card.json").read_text())
    assert [r["loss"] for r in steps] == card["losses"]
    assert any("train_runtime" in r for r in records), "the Trainer's closing summary is logged too"
    assert f"--model {workspace / 'tiny'} --adapter {workspace / 'quiet'}" in captured.out, "a LoRA run is used with its base"


@pytest.mark.slow
def test_a_full_run_says_to_use_its_whole_model(workspace: Path, capsys) -> None:
    rc = main(
        [
            "train",
            "--data",
            str(workspace / "data"),
            "--base",
            str(workspace / "tiny"),
            "--out",
            str(workspace / "whole-model"),
            "--strategy",
            "full",
            "--max-steps",
            "1",
            "--batch-size",
            "2",
            "--per-device-batch",
            "2",
            "--save-steps",
            "100",
            "--validate-every",
            "0",
            "--validation-samples",
            "2",
        ]
    )
    assert rc == 0
    out = capsys.readouterr().out
    assert f"--model {workspace / 'whole-model' / 'model'}" in out and "--adapter" not in out and "model export" in out


@pytest.fixture(scope="module")
def uninterrupted(workspace: Path) -> dict:
    """The run card of a whole 6-step run of :func:`settings`, the two resume tests' reference
    (they only read it: each resumes a run of its own)."""
    return train(settings(workspace, "whole"))


UNINTERRUPTED_GROUP = pytest.mark.xdist_group("uninterrupted-run")
"""The tests that share :func:`uninterrupted`, on one pytest-xdist worker so it is trained once."""


@pytest.mark.slow
@UNINTERRUPTED_GROUP
def test_resuming_gives_the_same_losses_as_an_uninterrupted_run(workspace: Path, uninterrupted: dict) -> None:
    from transformers import TrainerCallback

    whole = uninterrupted

    class StopAtThree(TrainerCallback):
        def on_step_end(self, args, state, control, **kwargs):
            if state.global_step == 3:
                control.should_training_stop = True
                control.should_save = True

    train(settings(workspace, "split"), callbacks=[StopAtThree()])
    with pytest.raises(Exception, match="--resume"):
        train(settings(workspace, "split"))
    resumed = train(settings(workspace, "split"), resume=True)
    assert resumed["steps"] == whole["steps"] == 6
    assert resumed["losses"] == pytest.approx(whole["losses"], rel=1e-5)
    run = workspace / "split"
    assert (run / "adapter" / "adapter_config.json").is_file() and (run / "validation.png").is_file()
    assert read_variant_file(run) == read_variant_file(run / "adapter") == "rt"
    assert (run / "adapter" / TEMPLATES_FILE).read_text() == TEMPLATES_PATH.read_text(), "an rt model carries the templates it recites"
    card = json.loads((run / "run_card.json").read_text())
    assert [r["step"] for r in card["validation"]] == [3, 6]
    assert card["resumed_from_step"] == 3 and whole["resumed_from_step"] is None
    assert card["cpu_seconds"] > 0 and whole["cpu_seconds"] > 0, "the run card records the CPU time spent"
    entries = training_entries(workspace / "data", "rt", "image-wise", 0)
    held = set(card["validation_images"])
    assert len(held) == card["validation_samples"] == 2
    assert card["train_samples"] == sum(e["source_image"] not in held for e in entries), "no sample of a validation image is trained on"


@pytest.mark.slow
@UNINTERRUPTED_GROUP
def test_resume_skips_a_half_written_checkpoint_and_continues_from_the_last_complete_one(
    workspace: Path, uninterrupted: dict, capsys
) -> None:
    import shutil

    from transformers import TrainerCallback

    from rtgrasp_robot.training.checkpoints import COMPLETE_MARK, is_complete

    class StopAtThree(TrainerCallback):
        def on_step_end(self, args, state, control, **kwargs):
            if state.global_step == 3:
                control.should_training_stop = True
                control.should_save = True

    whole = uninterrupted
    run = workspace / "torn"
    train(settings(workspace, "torn"), callbacks=[StopAtThree()])
    assert is_complete(run / "checkpoint-3")
    # a kill during the next save: checkpoint-6 has some of its files, half of one, and no mark
    shutil.copytree(run / "checkpoint-3", run / "checkpoint-6")
    (run / "checkpoint-6" / COMPLETE_MARK).unlink()
    (run / "checkpoint-6" / "trainer_state.json").write_text('{"global_st')
    assert not is_complete(run / "checkpoint-6")
    resumed = train(settings(workspace, "torn"), resume=True)
    assert "removed the incomplete checkpoint-6" in capsys.readouterr().out
    assert resumed["steps"] == whole["steps"] == 6
    assert resumed["losses"] == pytest.approx(whole["losses"], rel=1e-5), "it resumed from checkpoint-3, not the torn checkpoint-6"
    assert is_complete(run / "checkpoint-6"), "the step-6 checkpoint was written again, whole"


@pytest.mark.slow
@pytest.mark.parametrize("strategy", ["full", "pretrain"])
def test_a_whole_model_run_resumes_from_its_checkpoints_weights(workspace: Path, strategy: str) -> None:
    """The trainer's own resume loads a whole-model checkpoint under names the model does not use,
    so, unchecked, a resumed run would go on from the base's weights: its losses would part from
    the uninterrupted run's after the checkpoint."""
    from transformers import TrainerCallback

    class StopAtThree(TrainerCallback):
        def on_step_end(self, args, state, control, **kwargs):
            if state.global_step == 3:
                control.should_training_stop = True
                control.should_save = True

    whole = train(settings(workspace, f"whole-{strategy}", strategy=strategy, learning_rate=1e-2))
    split = settings(workspace, f"split-{strategy}", strategy=strategy, learning_rate=1e-2)
    train(split, callbacks=[StopAtThree()])
    resumed = train(split, resume=True)
    assert resumed["resumed_from_step"] == 3 and resumed["steps"] == whole["steps"] == 6
    assert resumed["losses"][3:] == pytest.approx(whole["losses"][3:], rel=1e-5)


def test_train_resume_with_no_checkpoint_is_one_line(workspace: Path, capsys) -> None:
    rc = main(
        ["train", "--data", str(workspace / "data"), "--base", str(workspace / "tiny"), "--out", str(workspace / "never-run"), "--resume"]
    )
    err = capsys.readouterr().err
    assert rc == 2 and "holds no checkpoint, so there is nothing to resume" in err and len(err.strip().splitlines()) == 1, err


@pytest.fixture(scope="module")
def centred_sticks(tmp_path_factory) -> Path:
    """A dataset whose every grasp is the same pose, crossing a stick at the image centre: a model
    that learns anything gets it right, so it checks the chain, not what a tiny model can learn
    (benchmarks/learnability.py measures that)."""
    import math
    import random

    import cv2
    import numpy as np

    from rtgrasp_robot.dataset.augment import AugmentSettings
    from rtgrasp_robot.dataset.shapes import make_shape
    from rtgrasp_robot.dataset.synthetic import write_cornell_files

    root = tmp_path_factory.mktemp("sticks")
    rng = random.Random(0)
    entries = {}
    for k in range(20):
        shape = make_shape("stick", 320.0, 240.0, math.pi / 2 + rng.uniform(-0.05, 0.05), rng)  # grasp theta near 0
        image = np.full((480, 640, 3), rng.randint(170, 230), np.uint8)
        mask = np.zeros((480, 640), np.uint8)
        cv2.fillPoly(image, [np.round(shape.polygons[0]).astype(np.int32)], tuple(rng.randint(30, 150) for _ in range(3)))
        cv2.fillPoly(mask, [np.round(shape.polygons[0]).astype(np.int32)], 1)
        write_cornell_files(root / "cornell" / "01", f"{100 + k:04d}", image, list(shape.positives), list(shape.negatives), mask)
        entries[f"{100 + k:04d}"] = ObjectEntry(f"stick-{k}", "stick")
    write_object_map(root / "map.csv", entries)
    still = AugmentSettings(max_rotation_rad=0.0, zoom_range=(1.0, 1.0), max_shift_px=0.0)
    build_dataset(
        root / "cornell", root / "data", root / "map.csv", BuildSettings(samples_per_image=2, workers=1, augment=still), progress=False
    )
    return root / "data"


@pytest.mark.slow
def test_train_then_load_through_the_predictor_beats_the_untrained_model(workspace: Path, centred_sticks: Path) -> None:
    data = centred_sticks
    test_set = load_fold(data, "image-wise", 0, "no-reasoning-a")
    untrained = RtGraspPredictorConfig(model=str(workspace / "tiny"), variant="no-reasoning-a")
    before, total = evaluate_entries(RtGraspPredictor(untrained, model_dir=workspace / "tiny"), test_set, data)
    rc = main(
        [
            "train",
            "--data",
            str(data),
            "--variant",
            "no-reasoning-a",
            "--base",
            str(workspace / "tiny"),
            "--out",
            str(workspace / "e2e"),
            "--strategy",
            "full",
            "--max-steps",
            "100",
            "--batch-size",
            "8",
            "--per-device-batch",
            "8",
            "--lr",
            "3e-3",
            "--save-steps",
            "1000",
            "--validate-every",
            "0",
            "--validation-samples",
            "4",
        ]
    )
    assert rc == 0
    trained = workspace / "e2e" / "model"
    loaded = RtGraspPredictor(RtGraspPredictorConfig(model=str(trained)), model_dir=trained)
    assert loaded.variant == "no-reasoning-a", "the trained model's answer variant is found without being set"
    after, _ = evaluate_entries(loaded, test_set, data)
    print(f"accuracy {before}/{total} before training, {after}/{total} after")
    assert after >= before + total // 2, f"{after}/{total} after training vs {before}/{total} before"
    card = json.loads((workspace / "e2e" / "run_card.json").read_text())
    assert card["dataset_sha256"] and card["base_model"].endswith("tiny")
    assert card["base_model_info"]["projector"].startswith("MLP") and "LLaVA-7B v0" in card["base_model_info"]["paper_base_model"]
    assert card["losses"][-1] < 0.5 * card["losses"][0]


@pytest.mark.slow
def test_a_lora_run_reloads_through_the_predictor_as_its_merged_model(workspace: Path) -> None:
    import torch

    card = train(
        settings(
            workspace,
            "lora-e2e",
            max_steps=4,
            lora_r=32,
            lora_alpha=64,
            learning_rate=2e-2,
            save_steps=100,
            validate_every=0,
            merge=True,
            variant="no-reasoning-b",
        )
    )
    assert card["settings"]["lora_r"] == 32 and card["dataset_sha256"]
    assert read_variant_file(workspace / "lora-e2e" / "merged") == "no-reasoning-b"
    assert not (workspace / "lora-e2e" / "merged" / TEMPLATES_FILE).exists(), "a variant without templates carries none"
    processor, _ = load_model(workspace)
    batch = a_batch(workspace, processor, n=1)
    config = RtGraspPredictorConfig(model=str(workspace / "tiny"), max_reasoning_tokens=0)
    adapted = RtGraspPredictor(config, model_dir=workspace / "tiny", adapter_dir=workspace / "lora-e2e").vlm.model
    base = RtGraspPredictor(config, model_dir=workspace / "tiny").vlm.model
    merged = RtGraspPredictor(config, model_dir=workspace / "lora-e2e" / "merged").vlm.model
    inputs = {k: batch[k] for k in ("input_ids", "attention_mask", "pixel_values")}
    with torch.no_grad():
        a, b, m = (model(**inputs).logits for model in (adapted, base, merged))
    assert (a - b).abs().max() > 1e-2, "the adapter changed nothing"
    torch.testing.assert_close(a, m, atol=1e-4, rtol=1e-4)


@pytest.mark.slow
def test_a_pretraining_run_saves_and_reloads_its_projector(workspace: Path) -> None:
    card = train(settings(workspace, "pre", strategy="pretrain", max_steps=2, save_steps=100, validate_every=0, merge=True))
    run = workspace / "pre"
    assert (run / "projector.safetensors").is_file() and (run / "merged" / "config.json").is_file()
    assert card["settings"]["learning_rate"] == 2e-3 and card["settings"]["batch_size"] == 4
    config = RtGraspPredictorConfig(model=str(workspace / "tiny"), max_reasoning_tokens=2)
    predictor = RtGraspPredictor(config, model_dir=workspace / "tiny", adapter_dir=run)
    assert predictor.variant == "rt"
    import torch
    from safetensors.torch import load_file

    saved = load_file(str(run / "projector.safetensors"))
    for name, value in predictor.vlm.model.model.multi_modal_projector.state_dict().items():
        assert torch.equal(value, saved[name])


def cell_files(out: Path) -> dict[Path, int]:
    """Every file the experiment's cells wrote under ``out``, with its modification time [ns]
    (the table, which every run writes again, left out)."""
    table = {out / "table1.txt", out / "table1.json"}
    return {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file() and p not in table}


# The test's grid: GR-ConvNet and both strategies x two variants, on both splits, one fold (10
# cells). The experiment runs every variant alike; the third, no-reasoning-b, trains and answers
# end to end in test_a_lora_run_reloads_through_the_predictor_as_its_merged_model. The paper's full
# grid (3 variants, 5 folds: 70 cells) is `benchmarks/table1_grid.py`.
TEST_FOLD = 3
TEST_VARIANTS = "rt,no-reasoning-a"
TABLE1_TINY = [
    "--max-steps",
    "1",
    "--batch-size",
    "2",
    "--per-device-batch",
    "2",
    "--eval-limit",
    "1",
    "--grconvnet-input-px",
    "16",
    "--grconvnet-channels",
    "2",
    "--grconvnet-max-steps",
    "1",
    "--grconvnet-batch-size",
    "2",
]


@pytest.mark.slow
def test_table1_runs_every_cell_end_to_end_and_resumes(workspace: Path, capsys) -> None:
    args = [
        "experiment",
        "table1",
        "--data",
        str(workspace / "data"),
        "--base",
        str(workspace / "tiny"),
        "--out",
        str(workspace / "table1"),
        "--folds",
        str(TEST_FOLD),
        "--variants",
        TEST_VARIANTS,
        *TABLE1_TINY,
    ]
    assert main(args) == 0
    out = capsys.readouterr().out
    for row in ("GR-ConvNet", "RT-Grasp (Pre-training)", "RT-Grasp (LoRA)", "No reasoning A (LoRA)", "No reasoning A (Pre-training)"):
        assert row in out
    assert "No reasoning B" not in out, "only the variants asked for"
    assert "Image-Wise (IW)" in out and "Object-Wise (OW)" in out
    results = json.loads((workspace / "table1" / "table1.json").read_text())
    assert len(results) == (1 + 2 * 2) * 2, "GR-ConvNet and each strategy x variant, on both splits"
    fold = f"fold{TEST_FOLD}"
    grconvnet = workspace / "table1" / "grconvnet" / "object-wise" / fold
    assert json.loads((grconvnet / "run_card.json").read_text())["settings"]["fold"] == TEST_FOLD
    assert (
        results[f"grconvnet/object-wise/{fold}"]["figures"]["original, constrained"]
        == results[f"grconvnet/object-wise/{fold}"]["figures"]["original, unconstrained"]
    )
    figures = ["augmented, unconstrained", "augmented, constrained", "original, unconstrained", "original, constrained"]
    assert all(list(r["figures"]) == figures and all(f["total"] == 1 for f in r["figures"].values()) for r in results.values())
    assert out.index("augmented, unconstrained  (the figure that matches the paper's Table I)") < out.index("original, constrained")
    assert all(r["figures"]["augmented, constrained"]["unparseable"] == 0 for r in results.values()), "constrained answers always parse"
    for variant in TEST_VARIANTS.split(","):
        assert read_variant_file(workspace / "table1" / "lora" / variant / "image-wise" / fold / "adapter") == variant
    assert (workspace / "table1" / "lora" / "rt" / "object-wise" / fold / "adapter" / "adapter_config.json").is_file()
    assert (workspace / "table1" / "pretrain" / "no-reasoning-a" / "image-wise" / fold / "projector.safetensors").is_file()
    cells = cell_files(workspace / "table1")
    assert main(args) == 0
    assert cell_files(workspace / "table1") == cells, "a finished experiment resumes without retraining: no cell's file is new or rewritten"
    table = (workspace / "table1" / "table1.txt").read_text().strip()
    assert table in capsys.readouterr().out and table in out


def test_table1_grid_is_the_papers_five_folds_of_both_splits_by_default() -> None:
    from rtgrasp_robot.cli.main import build_parser

    args = build_parser().parse_args(["experiment", "table1", "--data", "d", "--out", "o"])
    assert (tuple(args.splits), tuple(args.folds)) == (("image-wise", "object-wise"), (0, 1, 2, 3, 4))
    assert tuple(args.variants) == ("rt", "no-reasoning-a", "no-reasoning-b") and tuple(args.strategies) == ("pretrain", "lora")


@pytest.mark.slow
def test_ddp_with_two_cpu_processes_matches_one_process_with_the_same_effective_batch(workspace: Path) -> None:
    import socket
    import subprocess
    import sys

    import torch
    from safetensors.torch import load_file

    from tests.conftest import HANG_GUARD_S, subprocess_env

    common = [
        "--data",
        str(workspace / "data"),
        "--base",
        str(workspace / "tiny"),
        "--strategy",
        "lora",
        "--lora-r",
        "4",
        "--lora-alpha",
        "8",
        "--max-steps",
        "3",
        "--batch-size",
        "4",
        "--validate-every",
        "0",
        "--save-steps",
        "1000",
        "--validation-samples",
        "2",
    ]
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    torchrun = Path(sys.executable).parent / "torchrun"
    result = subprocess.run(
        [
            str(torchrun),
            "--nproc_per_node=2",
            f"--master_port={port}",
            "--master_addr=127.0.0.1",
            "-m",
            "rtgrasp_robot",
            "train",
            "--out",
            str(workspace / "ddp"),
            "--per-device-batch",
            "2",
            *common,
        ],
        capture_output=True,
        check=False,
        text=True,
        env=subprocess_env(),
        timeout=HANG_GUARD_S,
    )
    assert result.returncode == 0, result.stderr[-8000:]  # the ranks' own lines come before torchrun's report
    assert main(["train", "--out", str(workspace / "one"), "--per-device-batch", "4", *common]) == 0
    ddp = json.loads((workspace / "ddp" / "run_card.json").read_text())
    one = json.loads((workspace / "one" / "run_card.json").read_text())
    assert ddp["processes"] == 2 and one["processes"] == 1
    assert ddp["losses"] == pytest.approx(one["losses"], rel=1e-4)
    a = load_file(str(workspace / "ddp" / "adapter" / "adapter_model.safetensors"))
    b = load_file(str(workspace / "one" / "adapter" / "adapter_model.safetensors"))
    assert a.keys() == b.keys()
    # Adam normalises each update to about the learning rate, so an element whose gradient is
    # nearly zero can move by up to lr per step in one run and not the other: compare weights
    # within steps * lr (3 * 5e-4), after the losses matched to 1e-4.
    for key in a:
        torch.testing.assert_close(a[key], b[key], atol=3 * 5e-4, rtol=0.0)
    mean_gap = sum((a[k] - b[k]).abs().mean().item() for k in a) / len(a)
    assert mean_gap < 1e-4, "on average the weights agree far more closely than one update"
