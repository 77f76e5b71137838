"""benchmarks/gpu_day.py runs end to end on shrunken shapes on a CPU, labels its figures as a CPU
stand-in's, and refuses the 7B shapes without a GPU."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from tests.conftest import REPO, run_child

SCRIPT = REPO / "benchmarks" / "gpu_day.py"


def cuda() -> bool:
    import torch

    return torch.cuda.is_available()


@pytest.mark.slow  # builds and trains the stand-in twice, then generates
def test_the_tiny_run_measures_both_strategies_and_the_pose_and_says_it_is_no_gpu(tmp_path: Path) -> None:
    out = tmp_path / "tiny.json"
    result = run_child(
        [
            sys.executable,
            str(SCRIPT),
            "--tiny",
            "--batch",
            "2",
            "--micro-batch",
            "1",
            "--steps",
            "1",
            "--repeats",
            "1",
            "--reasoning",
            "3",
            "--pose",
            "3",
            "--out",
            str(out),
        ],
    )
    assert result.returncode == 0, result.stderr[-4000:]
    figures = json.loads(out.read_text())
    assert [r["strategy"] for r in figures["training"]] == ["pretrain", "lora"]
    pretrain, lora = figures["training"]
    assert 0 < pretrain["trainable"] < lora["trainable"] < pretrain["parameters"], "LoRA trains the projector and its adapters"
    assert all(r["step_s"] > 0 and r["batch"] == 2 and r["estimate"]["memory_gib"] > 0 for r in figures["training"])
    assert figures["pose"]["new_tokens"] == 6 and figures["pose"]["time_to_pose_s"] > 0
    if not cuda():
        assert figures["gpu"] is False and figures["tiny"] is True
        assert all(r["peak_memory_gib"] is None for r in figures["training"]), "no GPU memory is claimed on a CPU"
        assert "tiny stand-in on a CPU: NOT GPU figures" in result.stdout


def test_without_a_gpu_the_7b_run_is_refused_in_one_line() -> None:
    if cuda():
        pytest.skip("this machine has CUDA")
    result = run_child([sys.executable, str(SCRIPT)])
    assert result.returncode == 2 and "no CUDA device here, so no GPU figures" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not result.stdout


def test_a_batch_that_the_micro_batch_does_not_divide_is_refused() -> None:
    result = run_child([sys.executable, str(SCRIPT), "--tiny", "--batch", "5", "--micro-batch", "2"])
    assert result.returncode == 2 and "--batch must be a multiple of --micro-batch" in result.stderr
