"""train --fsdp on CPUs: a real FSDP2 job, two torchrun processes over gloo, sharding the tiny
model by the shipped fsdp.json; both ranks hold half the parameters and step, and the saved model
loads."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.training.sharded_cpu import wrap_settings
from rtgrasp_robot.training.train import CONFIGS_DIR
from tests.training.workspaces import training_workspace


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    return training_workspace(tmp_path_factory.mktemp("fsdp"), objects=5)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.slow  # two torchrun processes load and shard the model (about a minute on a busy 2-core machine)
def test_two_gloo_ranks_shard_the_model_and_the_saved_model_loads(workspace: Path) -> None:
    import torch
    from safetensors.torch import load_file
    from transformers import LlavaForConditionalGeneration

    out = workspace / "run"
    result = run_sharded(workspace, out, "full")
    assert "step 2/2" in result.stdout and "FSDP2 on 2 CPU processes" in result.stdout
    card = json.loads((out / "run_card.json").read_text())
    sharding = card["sharding"]
    assert card["processes"] == 2 and card["steps"] == 2 and len(card["losses"]) == 2
    logged = [json.loads(line) for line in (out / "train_log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in logged] == [1, 2] and [r["loss"] for r in logged] == card["losses"]
    assert card["validation"][0]["step"] == 2 and 0.0 <= card["final_validation_accuracy"] <= 1.0 and (out / "validation.png").is_file()
    assert [r["rank"] for r in sharding["ranks"]] == [0, 1] and all(r["steps"] == 2 for r in sharding["ranks"]), "both ranks stepped"
    shares = [r["local_parameters"] for r in sharding["ranks"]]
    assert sum(shares) == sharding["total_parameters"] and all(0 < n < sharding["total_parameters"] for n in shares), (
        "each rank holds a part"
    )
    classes, _ = wrap_settings(CONFIGS_DIR / "fsdp.json")
    tiny = LlavaForConditionalGeneration.from_pretrained(workspace / "tiny", local_files_only=True)
    layers = sum(type(m).__name__ in classes for m in tiny.modules())
    assert sharding["units"] == layers + 1, "one unit per decoder and encoder layer, and the whole model"
    trained = LlavaForConditionalGeneration.from_pretrained(out / "model", local_files_only=True)
    saved, base = load_file(str(out / "model" / "model.safetensors")), load_file(str(workspace / "tiny" / "model.safetensors"))
    assert saved.keys() == base.keys() and all(saved[k].shape == base[k].shape for k in base), "the whole model, gathered from both shards"
    assert any(not torch.equal(saved[k], base[k]) for k in base), "the trained weights were saved"
    assert sum(p.numel() for p in trained.parameters()) == sum(p.numel() for p in tiny.parameters())


def run_sharded(workspace: Path, out: Path, strategy: str, *extra: str) -> subprocess.CompletedProcess:
    """``train --fsdp`` under torchrun with two CPU processes, 2 steps; asserts it succeeded."""
    from tests.conftest import run_child

    torchrun = Path(sys.executable).parent / "torchrun"
    result = run_child(
        [
            str(torchrun),
            "--nproc_per_node=2",
            f"--master_port={free_port()}",
            "--master_addr=127.0.0.1",
            "-m",
            "rtgrasp_robot",
            "train",
            "--data",
            str(workspace / "data"),
            "--base",
            str(workspace / "tiny"),
            "--out",
            str(out),
            "--strategy",
            strategy,
            "--fsdp",
            "--max-steps",
            "2",
            "--batch-size",
            "4",
            "--per-device-batch",
            "2",
            "--validate-every",
            "0",
            "--validation-samples",
            "1",
            *extra,
        ],
    )
    assert result.returncode == 0, result.stderr[-8000:]
    return result


@pytest.mark.slow  # two torchrun processes, as above
def test_a_sharded_lora_run_saves_its_trained_adapter_which_loads_with_its_base(workspace: Path) -> None:
    from safetensors.torch import load_file

    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor

    out = workspace / "lora"
    run_sharded(workspace, out, "lora", "--lora-r", "4", "--lora-alpha", "8")
    card = json.loads((out / "run_card.json").read_text())
    assert [r["rank"] for r in card["sharding"]["ranks"]] == [0, 1]
    adapter = load_file(str(out / "adapter" / "adapter_model.safetensors"))
    assert any(adapter[k].abs().max() > 0 for k in adapter if "lora_B" in k), "the gathered adapter holds the trained (non-zero) B matrices"
    config = RtGraspPredictorConfig(model=str(workspace / "tiny"), max_reasoning_tokens=2)
    predictor = RtGraspPredictor(config, model_dir=workspace / "tiny", adapter_dir=out)
    assert predictor.variant == "rt"


def test_fsdp_on_a_cpu_without_torchrun_is_a_one_line_error(workspace: Path, capsys, monkeypatch) -> None:
    import torch

    if torch.cuda.is_available():
        pytest.skip("CUDA here: --fsdp takes the Trainer's GPU path")
    monkeypatch.delenv("WORLD_SIZE", raising=False)
    rc = main(["train", "--data", str(workspace / "data"), "--base", str(workspace / "tiny"), "--out", str(workspace / "alone"), "--fsdp"])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "run it under torchrun --nproc_per_node=2" in err, err


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--report-to", "tensorboard"], "--fsdp on a CPU reports to no tracker"),
        (["--pose-weight", "2"], "--fsdp on a CPU takes no --pose-weight/--category-weight"),
    ],
)
def test_what_the_cpu_loop_does_not_do_is_refused(workspace: Path, capsys, monkeypatch, extra: list[str], message: str) -> None:
    import torch

    if torch.cuda.is_available():
        pytest.skip("CUDA here: --fsdp takes the Trainer's GPU path")
    monkeypatch.setenv("WORLD_SIZE", "2")  # as torchrun sets it; the refusal comes before any process group
    rc = main(
        [
            "train",
            "--data",
            str(workspace / "data"),
            "--base",
            str(workspace / "tiny"),
            "--out",
            str(workspace / "refused"),
            "--fsdp",
            *extra,
        ]
    )
    err = capsys.readouterr().err
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1, err


def test_the_wrap_settings_come_from_the_config(tmp_path: Path) -> None:
    assert wrap_settings(CONFIGS_DIR / "fsdp.json") == (("LlamaDecoderLayer", "CLIPEncoderLayer"), True)
    (tmp_path / "bad.json").write_text('{"version": 2}')
    with pytest.raises(Exception, match="not an FSDP config with transformer_layer_cls_to_wrap"):
        wrap_settings(tmp_path / "bad.json")
