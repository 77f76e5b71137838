"""The shipped FSDP, DeepSpeed and accelerate configurations load into the libraries that use them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.training.train import CONFIGS_DIR

REPO = Path(__file__).resolve().parents[2]


def test_fsdp_config_becomes_an_fsdp2_plugin_that_wraps_our_layers(tmp_path: Path) -> None:
    from accelerate.utils import FullyShardedDataParallelPlugin
    from transformers import TrainingArguments

    from rtgrasp_robot.llava.tiny import build_tiny_vlm

    args = TrainingArguments(output_dir=str(tmp_path), fsdp=True, fsdp_config=str(CONFIGS_DIR / "fsdp.json"), use_cpu=True, report_to=[])
    plugin = FullyShardedDataParallelPlugin(**args.fsdp_plugin_args)
    assert plugin.fsdp_version == 2 and plugin.activation_checkpointing and "FULL_STATE_DICT" in str(plugin.state_dict_type)
    from transformers import LlavaForConditionalGeneration

    model = LlavaForConditionalGeneration.from_pretrained(build_tiny_vlm(tmp_path / "tiny"), local_files_only=True)
    classes = {type(m).__name__ for m in model.modules()}
    assert set(plugin.transformer_cls_names_to_wrap) <= classes


@pytest.mark.parametrize(
    ("name", "kind"), [("accelerate_ddp", "MULTI_GPU"), ("accelerate_fsdp", "FSDP"), ("accelerate_deepspeed", "DEEPSPEED")]
)
def test_accelerate_configs_load(name: str, kind: str) -> None:
    from accelerate.commands.config.config_args import load_config_from_file

    config = load_config_from_file(str(CONFIGS_DIR / f"{name}.yaml"))
    assert config.distributed_type.name == kind and not config.use_cpu
    if kind == "FSDP":
        assert config.fsdp_config["fsdp_version"] == 2
    if kind == "DEEPSPEED":
        assert (REPO / config.deepspeed_config["deepspeed_config_file"]).is_file()


@pytest.mark.parametrize("stage", [2, 3])
def test_deepspeed_configs_leave_batch_and_precision_to_the_trainer(stage: int) -> None:
    config = json.loads((CONFIGS_DIR / f"deepspeed_zero{stage}.json").read_text())
    assert config["zero_optimization"]["stage"] == stage
    for key in ("train_batch_size", "train_micro_batch_size_per_gpu", "gradient_accumulation_steps"):
        assert config[key] == "auto"  # the Trainer fills in the values of `train`, so the effective batch stays 32
    assert config["bf16"]["enabled"] == config["fp16"]["enabled"] == "auto"


def test_fsdp_alone_and_deepspeed_on_a_cpu_are_usage_errors(tmp_path: Path, capsys, monkeypatch) -> None:
    from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
    from rtgrasp_robot.dataset.shapes import write_shapes_cornell
    from rtgrasp_robot.llava.tiny import build_tiny_vlm

    write_shapes_cornell(tmp_path, objects_per_category=2, images_per_object=1)
    build_dataset(
        tmp_path / "cornell", tmp_path / "data", tmp_path / "objects.csv", BuildSettings(samples_per_image=1, workers=1), progress=False
    )
    build_tiny_vlm(tmp_path / "tiny")
    common = [
        "train",
        "--data",
        str(tmp_path / "data"),
        "--base",
        str(tmp_path / "tiny"),
        "--out",
        str(tmp_path / "run"),
        "--max-steps",
        "1",
    ]
    monkeypatch.delenv("WORLD_SIZE", raising=False)
    assert main([*common, "--fsdp"]) == 2  # one process: nothing to shard across (tests/training/test_fsdp_cpu.py runs two)
    assert "run it under torchrun" in capsys.readouterr().err
    assert main([*common, "--deepspeed", str(tmp_path / "nope.json")]) == 2
    assert "no such config file" in capsys.readouterr().err
    assert main([*common, "--deepspeed"]) == 2
    assert "DeepSpeed needs GPUs here" in capsys.readouterr().err


@pytest.mark.slow
def test_table1_hands_a_cell_to_accelerate_launch_with_a_config(tmp_path: Path, monkeypatch) -> None:
    from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
    from rtgrasp_robot.dataset.shapes import write_shapes_cornell
    from rtgrasp_robot.llava.tiny import build_tiny_vlm

    write_shapes_cornell(tmp_path, objects_per_category=2, images_per_object=2)
    build_dataset(
        tmp_path / "cornell", tmp_path / "data", tmp_path / "objects.csv", BuildSettings(samples_per_image=1, workers=1), progress=False
    )
    build_tiny_vlm(tmp_path / "tiny")
    config = tmp_path / "cpu.yaml"
    config.write_text(
        "compute_environment: LOCAL_MACHINE\ndistributed_type: 'NO'\nnum_processes: 1\nnum_machines: 1\nmachine_rank: 0\nuse_cpu: true\nmixed_precision: 'no'\n"
    )
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    args = [
        "experiment",
        "table1",
        "--data",
        str(tmp_path / "data"),
        "--base",
        str(tmp_path / "tiny"),
        "--out",
        str(tmp_path / "t1"),
        "--archs",
        "llava",
        "--strategies",
        "lora",
        "--variants",
        "no-reasoning-a",
        "--splits",
        "image-wise",
        "--folds",
        "0",
        "--max-steps",
        "1",
        "--batch-size",
        "2",
        "--per-device-batch",
        "2",
        "--eval-limit",
        "1",
    ]
    assert main([*args, "--accelerate-config", str(tmp_path / "missing.yaml")]) == 2
    assert main([*args, "--accelerate-config", str(config)]) == 0
    card = json.loads((tmp_path / "t1" / "lora" / "no-reasoning-a" / "image-wise" / "fold0" / "run_card.json").read_text())
    assert card["steps"] == 1 and card["processes"] == 1
