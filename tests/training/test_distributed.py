"""A distributed training process leaves its process group before it exits."""

from __future__ import annotations

from pathlib import Path

import pytest

from rtgrasp_robot.training.distributed import leave_process_group


@pytest.fixture
def one_rank_group(tmp_path: Path):
    """A gloo process group of one rank, as torchrun would start, torn down if a test leaves it up."""
    import torch.distributed as dist

    dist.init_process_group("gloo", init_method=f"file://{tmp_path / 'store'}", rank=0, world_size=1)
    yield dist
    if dist.is_initialized():
        dist.destroy_process_group()


def test_a_single_process_run_has_no_group_to_leave() -> None:
    assert leave_process_group() is False


def test_a_rank_leaves_its_group(one_rank_group) -> None:
    assert leave_process_group() is True
    assert not one_rank_group.is_initialized()


def test_the_train_verb_leaves_the_group_when_training_fails(one_rank_group, tmp_path: Path, monkeypatch) -> None:
    import rtgrasp_robot.training.train as train_module
    from rtgrasp_robot.cli.main import main

    def failing_train(settings, resume=False):
        raise RuntimeError("training failed on this rank")

    monkeypatch.setattr(train_module, "train", failing_train)
    (tmp_path / "data").mkdir()
    (tmp_path / "base").mkdir()
    with pytest.raises(RuntimeError, match="training failed on this rank"):
        main(["train", "--data", str(tmp_path / "data"), "--base", str(tmp_path / "base"), "--out", str(tmp_path / "run")])
    assert not one_rank_group.is_initialized(), "the rank left its group on the way out"
