"""Outputs are atomic (issue 28): written under a temporary name in their folder and renamed when
complete, so an error, a Ctrl-C, a kill or a full disk leaves the old output or none, never a
half-written one that looks whole."""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.config.outputs import atomic_file, atomic_folder, write_text_atomic
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.errors import OutputWriteError
from tests.conftest import HANG_GUARD_S, popen_at_a_terminal, python_cli, subprocess_env


def entries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# --------------------------------------------------------------------------- the two primitives


@pytest.mark.parametrize("failure", [RuntimeError("a bug"), KeyboardInterrupt()], ids=["error", "ctrl-c"])
def test_a_file_that_fails_half_way_leaves_the_old_one(tmp_path: Path, failure: BaseException) -> None:
    target = tmp_path / "report.txt"
    target.write_text("the old report\n")
    with pytest.raises(type(failure)), atomic_file(target) as partial:
        partial.write_text("half of a new")
        raise failure
    assert target.read_text() == "the old report\n" and entries(tmp_path) == ["report.txt"]


@pytest.mark.parametrize("failure", [RuntimeError("a bug"), KeyboardInterrupt()], ids=["error", "ctrl-c"])
def test_a_folder_that_fails_half_way_leaves_none(tmp_path: Path, failure: BaseException) -> None:
    with pytest.raises(type(failure)), atomic_folder(tmp_path / "model") as partial:
        (partial / "weights.bin").write_bytes(b"half")
        raise failure
    assert entries(tmp_path) == []


def test_a_finished_folder_replaces_the_old_one_whole(tmp_path: Path) -> None:
    (tmp_path / "model").mkdir()
    (tmp_path / "model" / "old.bin").write_text("old")
    with atomic_folder(tmp_path / "model") as partial:
        (partial / "new.bin").write_text("new")
        assert entries(tmp_path / "model") == ["old.bin"], "the old folder stays whole until the new one is done"
    assert entries(tmp_path) == ["model"] and entries(tmp_path / "model") == ["new.bin"]


def test_a_killed_runs_leftover_is_removed_by_the_next(tmp_path: Path) -> None:
    gone = _a_finished_pid()
    (tmp_path / f".model.partial-{gone}").mkdir()
    (tmp_path / f".model.partial-{gone}" / "weights.bin").write_text("half")
    with atomic_folder(tmp_path / "model") as partial:
        (partial / "w.bin").write_text("whole")
    assert entries(tmp_path) == ["model"]


def _a_finished_pid() -> int:
    process = subprocess.Popen(["true"])
    process.wait()
    return process.pid


# --------------------------------------------------------------------------- a full disk


@pytest.fixture
def small_disk(tmp_path: Path):
    """Mount a tmpfs of a given size (root only); yields a function that makes one."""
    if os.geteuid() != 0:
        pytest.skip("a full disk is tested on a small tmpfs, and mounting one needs root")
    mounted: list[Path] = []

    def make(size: str) -> Path:
        folder = tmp_path / f"disk{len(mounted)}"
        folder.mkdir()
        result = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)], capture_output=True, check=False, text=True
        )
        if result.returncode:
            pytest.skip(f"cannot mount a tmpfs here: {result.stderr.strip()}")
        mounted.append(folder)
        return folder

    yield make
    for folder in mounted:
        subprocess.run(["umount", str(folder)], check=False)


def full_disk_error(capsys, *args: str) -> str:
    rc = main(list(args))
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "could not be written (no space left on the device)" in err, err
    return err


def test_a_full_disk_during_model_tiny_leaves_no_model(capsys, small_disk) -> None:
    disk = small_disk("256k")  # the tiny model's weights alone are about 1.3 MB
    full_disk_error(capsys, "model", "tiny", "--out", str(disk / "model"))
    assert entries(disk) == []


@pytest.fixture
def cornell(tmp_path: Path) -> tuple[Path, Path]:
    truth = write_synthetic_cornell(tmp_path / "cornell", objects=2, images_per_object=2)
    write_object_map(tmp_path / "map.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    return tmp_path / "cornell", tmp_path / "map.csv"


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_full_disk_during_dataset_build_leaves_no_dataset(capsys, small_disk, cornell, workers: str) -> None:
    root, object_map = cornell
    disk = small_disk("64k")
    full_disk_error(
        capsys,
        "dataset",
        "build",
        str(root),
        "--object-map",
        str(object_map),
        "--out",
        str(disk / "data"),
        "--samples-per-image",
        "4",
        "--workers",
        workers,
    )
    assert entries(disk) == []


def test_a_full_disk_during_calibrate_board_keeps_the_old_board(capsys, small_disk) -> None:
    disk = small_disk("16k")
    write_text_atomic(disk / "board.png", "the old board\n")
    full_disk_error(capsys, "calibrate", "board", "--out", str(disk / "board.png"), "--force")
    assert entries(disk) == ["board.png"] and (disk / "board.png").read_text() == "the old board\n"


def test_write_text_atomic_on_a_full_disk_is_an_output_write_error(small_disk) -> None:
    disk = small_disk("8k")
    with pytest.raises(OutputWriteError, match="no space left") as caught:
        write_text_atomic(disk / "table1.txt", "x" * 100_000)
    assert caught.value.path == str(disk / "table1.txt") and entries(disk) == []


# --------------------------------------------------------------------------- a kill at a random point


def _wait_until(condition, what: str) -> None:
    deadline = time.monotonic() + HANG_GUARD_S
    while not condition():
        assert time.monotonic() < deadline, f"gave up waiting for {what}"
        time.sleep(0.01)


def _stop_build(command: list[str], tmp_path: Path, images_written: int, how: signal.Signals) -> tuple[subprocess.Popen, str]:
    """Start a build, send it ``how`` once ``images_written`` images are in its partial folder."""
    process = popen_at_a_terminal(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=subprocess_env(), text=True)
    try:

        def far_enough() -> bool:
            assert process.poll() is None, f"the build ended before {images_written} images: {process.communicate()}"
            return sum(len(list(p.glob("images/*.png"))) for p in tmp_path.glob(".data.partial-*")) >= images_written

        _wait_until(far_enough, f"{images_written} images")
        process.send_signal(how)
        _, err = process.communicate(timeout=HANG_GUARD_S)
    finally:
        if process.poll() is None:
            process.kill()
    return process, err


def _is_whole(out: Path) -> bool:
    """Whether a dataset folder is a finished build: its report, and every sample it counts."""
    report = out / "build.json"
    if not report.is_file():
        return False
    samples = (out / "samples.jsonl").read_text().splitlines() if (out / "samples.jsonl").is_file() else []
    return json.loads(report.read_text())["samples"] == len(samples)


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGINT], ids=["kill", "ctrl-c"])
def test_dataset_build_stopped_at_a_random_point_leaves_no_dataset_and_runs_again(cornell, tmp_path: Path, how: signal.Signals) -> None:
    root, object_map = cornell
    out = tmp_path / "data"
    command = [
        *python_cli(),
        "dataset",
        "build",
        str(root),
        "--object-map",
        str(object_map),
        "--out",
        str(out),
        "--samples-per-image",
        "20",
        "--workers",
        "1",
    ]
    rng = random.Random()
    for _ in range(3):  # on a loaded machine the build may finish between the count and the signal
        images_written = rng.randint(1, 60)  # of the 4 x 21 the build writes
        process, err = _stop_build(command, tmp_path, images_written, how)
        if not out.exists():
            break
        assert _is_whole(out), f"stopped after {images_written} images, the build left a dataset that looks whole"
        shutil.rmtree(out)
    else:
        pytest.fail("each of 3 builds finished before its stop arrived")
    leftovers = list(tmp_path.glob(".data.partial-*"))
    if how == signal.SIGINT:
        assert process.returncode == 130 and leftovers == [], err
    again = subprocess.run(command, capture_output=True, check=False, text=True, env=subprocess_env(), timeout=HANG_GUARD_S)
    assert again.returncode == 0, again.stderr
    assert (out / "build.json").is_file() and list(tmp_path.glob(".data.partial-*")) == [], "the next run removes a killed run's leftovers"
