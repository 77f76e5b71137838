"""experiment table1's launchers: submitit's local executor runs real jobs, a failed job names its
cell and log, the SLURM job script asks for the options, and the options are checked."""

from __future__ import annotations

import json
import os
import stat
from dataclasses import dataclass
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.training.launchers import CellsFailedError, ClusterSettings, Launcher, SlurmLauncher, SubmititLocalLauncher
from tests.conftest import REPO

TINY_GRCONVNET = [
    "--archs",
    "grconvnet",
    "--grconvnet-input-px",
    "16",
    "--grconvnet-channels",
    "2",
    "--grconvnet-max-steps",
    "1",
    "--grconvnet-batch-size",
    "2",
    "--eval-limit",
    "1",
    "--sets",
    "original",
    "--decodings",
    "unconstrained",
]


@pytest.fixture(scope="module")
def rgbd_data(tmp_path_factory) -> Path:
    from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
    from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
    from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell

    root = tmp_path_factory.mktemp("rgbd")
    truth = write_synthetic_cornell(root / "cornell", objects=5, images_per_object=2)
    write_object_map(root / "map.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    build_dataset(
        root / "cornell", root / "data", root / "map.csv", BuildSettings(samples_per_image=1, workers=1, depth=True), progress=False
    )
    return root / "data"


@pytest.mark.slow  # submitit starts each job as a process
def test_submitit_local_runs_each_cell_as_a_job_and_a_rerun_submits_none(rgbd_data: Path, tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    out = tmp_path / "t1"
    args = [
        "experiment",
        "table1",
        "--data",
        str(rgbd_data),
        "--out",
        str(out),
        *TINY_GRCONVNET,
        "--splits",
        "image-wise",
        "--folds",
        "0",
        "--launcher",
        "submitit-local",
        "--time-limit",
        "0:10",
    ]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "GR-ConvNet" in printed and "Image-Wise (IW)" in printed
    cell = out / "grconvnet" / "image-wise" / "fold0"
    assert json.loads((cell / "run_card.json").read_text())["steps"] == 1
    results = list((out / "jobs").glob("*_result.pkl"))
    assert len(results) == 1, "the cell ran as one submitit job, in its own process"
    assert json.loads((out / "table1.json").read_text())["grconvnet/image-wise/fold0"] == json.loads((cell / "eval.json").read_text())
    jobs_before = sorted(p.name for p in (out / "jobs").iterdir())
    assert main(args) == 0
    assert sorted(p.name for p in (out / "jobs").iterdir()) == jobs_before, "a finished cell is not submitted again"
    assert (out / "table1.txt").read_text().strip() in capsys.readouterr().out


@dataclass(frozen=True)
class FakeCell:
    key: str


def fail_on_b(cell: FakeCell) -> dict:
    """A job: the cell ``b`` fails."""
    if cell.key == "b":
        raise ValueError("cell b cannot train")
    return {"figures": {"key": cell.key}}


@pytest.mark.slow  # submitit starts each job as a process
def test_a_failed_job_names_its_cell_and_log_and_the_others_finish(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    launcher = SubmititLocalLauncher(ClusterSettings(log_dir=str(tmp_path / "jobs"), time_limit_min=5))
    with pytest.raises(CellsFailedError, match=r"1 of 2 cells failed: b \(log: .*_log.err\); fix the cause") as failed:
        launcher.run([FakeCell("a"), FakeCell("b")], fail_on_b, progress=False)
    ((key, log),) = failed.value.failures
    assert key == "b" and "cell b cannot train" in Path(log).read_text()
    assert len(list((tmp_path / "jobs").glob("*_result.pkl"))) == 2, "cell a ran to the end beside it"


def test_the_slurm_job_asks_for_the_partition_gpus_time_and_setup(tmp_path: Path, monkeypatch) -> None:
    import submitit

    srun = tmp_path / "bin" / "srun"  # only looked up on PATH: no job is submitted here
    srun.parent.mkdir()
    srun.write_text("#!/bin/sh\nexit 1\n")
    srun.chmod(srun.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("PATH", f"{srun.parent}{os.pathsep}{os.environ['PATH']}")
    cluster = ClusterSettings(
        log_dir=str(tmp_path / "jobs"),
        partition="gpu-a100",
        gpus_per_cell=2,
        cpus_per_cell=8,
        mem_gb_per_cell=64,
        time_limit_min=90,
        account="robots",
        setup=("source /shared/venv/bin/activate",),
    )
    script = SlurmLauncher(cluster).executor(submitit)._make_submission_file_text("python -m submitit.core._submit", "uid")
    for line in (
        "#SBATCH --partition=gpu-a100",
        "#SBATCH --gpus-per-node=2",
        "#SBATCH --cpus-per-task=8",
        "#SBATCH --mem=64GB",
        "#SBATCH --time=90",
        "#SBATCH --account=robots",
        "source /shared/venv/bin/activate",
    ):
        assert line in script
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    with pytest.raises(ConfigError, match="slurm needs SLURM's srun and sbatch on PATH.*--launcher submitit-local"):
        SlurmLauncher(cluster).executor(submitit)


def test_the_launchers_are_registered_by_name() -> None:
    assert {"inline", "accelerate", "slurm", "submitit-local"} <= set(Launcher.registry)
    with pytest.raises(ConfigError, match="unknown launcher 'pbs'; choose one of: accelerate, inline"):
        Launcher.named("pbs")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--archs", "grconvnet", "--partition", "gpu"], "--partition applies to --launcher slurm or submitit-local, not inline"),
        (["--archs", "llava"], "--base MODEL_DIR is needed for the LLaVA rows"),
        (["--archs", "grconvnet", "--launcher", "submitit-local", "--time-limit", "soon"], "--time-limit: minutes (e.g. 90) or H:MM[:SS]"),
        (["--archs", "grconvnet", "--max-steps", "3"], "--max-steps applies to the llava rows, which --archs grconvnet leaves out"),
        (["--archs", "llava", "--base", "m", "--grconvnet-channels", "4"], "--grconvnet-channels applies to the grconvnet rows"),
        (
            ["--archs", "llava", "--base", "m", "--launcher", "slurm", "--accelerate-config", "a.yaml"],
            "does not combine with --launcher slurm",
        ),
    ],
)
def test_bad_launcher_options_are_one_line_errors(tmp_path: Path, capsys, extra: list[str], message: str) -> None:
    assert main(["experiment", "table1", "--data", str(tmp_path), "--out", str(tmp_path / "t1"), *extra]) == 2
    assert message in capsys.readouterr().err


def test_the_grconvnet_row_checks_its_data_and_sizes_before_any_cell(tmp_path: Path, capsys) -> None:
    args = ["experiment", "table1", "--data", str(tmp_path / "data"), "--out", str(tmp_path / "t1"), "--archs", "grconvnet"]
    (tmp_path / "data" / "depth").mkdir(parents=True)
    assert main(args) == 2
    assert "the GR-ConvNet row trains on RGB-D: build the dataset with `dataset build --depth`" in capsys.readouterr().err
    (tmp_path / "data" / "depth" / "0100_0.png").write_bytes(b"")
    assert main([*args, "--grconvnet-input-px", "30"]) == 2
    assert "--grconvnet-input-px/--grconvnet-channels: " in capsys.readouterr().err
    assert not list((tmp_path / "t1").rglob("run_card.json")), "no cell ran"


def test_without_submitit_the_error_names_the_extra(tmp_path: Path, monkeypatch) -> None:
    import sys

    from rtgrasp_robot.errors import MissingExtraError

    monkeypatch.setitem(sys.modules, "submitit", None)
    with pytest.raises(MissingExtraError, match=r"pip install 'rtgrasp-robot\[cluster\]'"):
        SubmititLocalLauncher(ClusterSettings(log_dir=str(tmp_path))).run([FakeCell("a")], fail_on_b, progress=False)
