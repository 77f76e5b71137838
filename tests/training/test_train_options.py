"""train's --workers and --quantize: the DataLoader gets the workers and the run card records
them; 4-bit QLoRA is refused where it cannot run (4-bit training itself needs a GPU and has not
run here)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import pytest

from rtgrasp_robot.cli.main import build_parser, main
from rtgrasp_robot.errors import MissingExtraError, UsageError
from rtgrasp_robot.training.quantize import FourBit, Quantization
from rtgrasp_robot.training.train import TrainSettings, train
from tests.training.workspaces import training_workspace


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    return training_workspace(tmp_path_factory.mktemp("train-options"), objects=5)


def tiny_run(workspace: Path, name: str, **settings: Any) -> TrainSettings:
    """A LoRA run of the workspace's tiny model, in batches of 2, without validation."""
    common: dict[str, Any] = {"strategy": "lora", "batch_size": 2, "per_device_batch": 2, "save_steps": 100, "validate_every": 0}
    common |= {"validation_samples": 1, "lora_r": 4, "lora_alpha": 8}
    return TrainSettings(data=str(workspace / "data"), base=str(workspace / "tiny"), out=str(workspace / name), **common | settings)


def test_a_two_step_run_loads_its_samples_in_one_worker_and_records_it(workspace: Path) -> None:
    from transformers import TrainerCallback

    seen: dict[str, int] = {}

    class Loader(TrainerCallback):
        def on_train_begin(self, args, state, control, train_dataloader=None, **kwargs):
            seen["workers"] = train_dataloader.num_workers

    card = train(tiny_run(workspace, "workers", max_steps=2, workers=1), callbacks=[Loader()])
    assert seen["workers"] == 1, "the Trainer's DataLoader runs one worker process"
    assert card["steps"] == 2 and len(card["losses"]) == 2
    assert json.loads((workspace / "workers" / "run_card.json").read_text())["settings"]["workers"] == 1


def test_workers_and_quantize_default_to_todays_behaviour_and_reach_the_settings() -> None:
    args = build_parser().parse_args(["train", "--data", "d", "--base", "b", "--out", "o"])
    assert (args.workers, args.quantize) == (0, "none")
    args = build_parser().parse_args(["train", "--data", "d", "--base", "b", "--out", "o", "--workers", "3", "--quantize", "4bit"])
    assert (args.workers, args.quantize) == (3, "4bit")
    assert (TrainSettings(data="d", base="b", out="o").workers, TrainSettings(data="d", base="b", out="o").quantize) == (0, "none")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--base", "b", "--workers", "-1"], "--workers"),
        (["--base", "b", "--quantize", "8bit"], "invalid choice: '8bit'"),
        (["--arch", "grconvnet", "--workers", "2"], "--workers does not apply to --arch grconvnet"),
        (["--base", "b", "--repeat-category", "mug"], "must be CATEGORY=N"),
        (["--base", "b", "--repeat-category", "mug=0"], "mug: must be a whole number, at least 1"),
    ],
)
def test_bad_workers_or_quantize_are_one_line_errors(tmp_path: Path, capsys, extra: list[str], message: str) -> None:
    rc = main(["train", "--data", str(tmp_path), "--out", str(tmp_path / "run"), *extra])
    err = capsys.readouterr().err
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1, err


def test_qlora_on_a_cpu_is_refused_before_anything_loads(workspace: Path, capsys) -> None:
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA: the refusal is for CPU-only machines")
    rc = main(
        [
            "train",
            "--data",
            str(workspace / "data"),
            "--base",
            str(workspace / "tiny"),
            "--out",
            str(workspace / "qlora"),
            "--quantize",
            "4bit",
        ]
    )
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert "--quantize 4bit needs a CUDA GPU" in err and "train without --quantize" in err
    assert not (workspace / "qlora" / "run_card.json").exists()


@pytest.mark.parametrize(
    ("strategy", "sharded", "merge", "message"),
    [
        ("pretrain", False, False, "needs --strategy lora, not pretrain"),
        ("full", False, False, "needs --strategy lora, not full"),
        ("lora", True, False, "leave out --fsdp/--deepspeed"),
        ("lora", False, True, "leave out --merge and use the base with --adapter RUN_DIR"),
    ],
)
def test_qlora_is_unmerged_lora_on_one_gpu(strategy: str, sharded: bool, merge: bool, message: str) -> None:
    with pytest.raises(UsageError, match=message):
        Quantization.named("4bit").check(strategy, sharded=sharded, merge=merge)


def test_without_bitsandbytes_the_error_names_the_gpu_extra(monkeypatch) -> None:
    import torch

    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)  # past the CPU refusal, to the import
    monkeypatch.setitem(sys.modules, "bitsandbytes", None)
    with pytest.raises(MissingExtraError, match=r"'bitsandbytes' is not installed; install it with: pip install 'rtgrasp-robot\[gpu\]'"):
        FourBit().check("lora", sharded=False)


def test_the_gpu_extra_carries_bitsandbytes() -> None:
    import tomllib

    from tests.conftest import REPO

    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert any(req.startswith("bitsandbytes") for req in extras["gpu"])


def test_the_full_precision_way_accepts_every_strategy() -> None:
    for strategy in ("pretrain", "lora", "full"):
        Quantization.named("none").check(strategy, sharded=True, merge=True)


def test_repeat_category_reaches_the_settings_as_a_map() -> None:
    args = build_parser().parse_args(["train", "--data", "d", "--base", "b", "--out", "o"])
    assert args.repeat_category == [] and TrainSettings(data="d", base="b", out="o").category_repeats is None
    args = build_parser().parse_args(
        ["train", "--data", "d", "--base", "b", "--out", "o", "--repeat-category", "mug=4", "--repeat-category", "cup=2"]
    )
    assert dict(args.repeat_category) == {"mug": 4, "cup": 2}


def test_a_repeated_category_is_trained_on_more_often_and_the_card_says_so(workspace: Path) -> None:
    from rtgrasp_robot.training.data import training_entries

    plain = train(tiny_run(workspace, "plain", max_steps=1))
    category = training_entries(workspace / "data", "rt", "image-wise", 0)[0]["category"]
    repeated = train(tiny_run(workspace, "repeated", max_steps=1, category_repeats={category: 3}))
    held_out = set(plain["validation_images"])
    entries = [e for e in training_entries(workspace / "data", "rt", "image-wise", 0) if e["source_image"] not in held_out]
    assert repeated["train_samples"] == plain["train_samples"] + 2 * sum(e["category"] == category for e in entries)
    assert repeated["settings"]["category_repeats"] == {category: 3}
