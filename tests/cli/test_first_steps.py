"""First steps in an empty folder: ``run`` says how to get an object file, the built-in example
runs by name, and the shipped models are named by id, in a checkout and in the wheel."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.config.builtin import HOUSEHOLD_OBJECTS, builtin_file
from rtgrasp_robot.config.shipped_models import MODELS_DATA_DIR, resolve_model, shipped_models
from rtgrasp_robot.errors import UsageError
from rtgrasp_robot.record.machine import machine_record
from tests.conftest import REPO, one_line_error

HINT = ("`rtgrasp-robot init .`", "--objects builtin:household.yaml")


@pytest.fixture
def empty_folder(tmp_path: Path, monkeypatch) -> Path:
    folder = tmp_path / "empty"
    folder.mkdir()
    monkeypatch.chdir(folder)
    return folder


@pytest.mark.parametrize("args", [["--objects", "household.yaml"], [], ["--objects", "cells/household.yaml"]])
def test_run_without_an_object_file_says_how_to_get_one(capsys, empty_folder: Path, args: list[str]) -> None:
    line = one_line_error(capsys, "run", *args)
    assert all(hint in line for hint in HINT), line
    assert list(empty_folder.iterdir()) == [], "nothing was written"


def test_the_built_in_example_runs_by_name_from_an_empty_folder(capsys, empty_folder: Path) -> None:
    assert main(["run", "--objects", "builtin:household", "--limit", "1", "--world", "kinematic", "--yes"]) == 0
    (session,) = (empty_folder / "logs").iterdir()
    meta = json.loads((session / "session.json").read_text())
    assert meta["objects_path"] == str(builtin_file(HOUSEHOLD_OBJECTS).resolve())
    assert meta["machine"] == machine_record(), "the session records the machine it ran on"
    capsys.readouterr()
    assert "no built-in object file 'builtin:kitchen'" in one_line_error(capsys, "run", "--objects", "builtin:kitchen")


def test_a_shipped_model_is_named_by_id() -> None:
    assert resolve_model("rt-sim-tiny") == REPO / "models" / "rt-sim-tiny"
    assert set(shipped_models()) >= {"rt-sim-tiny", "no-reasoning-a-sim-tiny"}


def test_a_folder_of_that_name_wins_over_the_id(tmp_path: Path, monkeypatch) -> None:
    (tmp_path / "rt-sim-tiny").mkdir()
    monkeypatch.chdir(tmp_path)
    assert resolve_model("rt-sim-tiny") == tmp_path / "rt-sim-tiny"


def test_an_unknown_id_names_the_shipped_ones(capsys, empty_folder: Path) -> None:
    with pytest.raises(UsageError, match=r"--model rt-sim-huge: no such folder, and no shipped model has that id \(shipped: .*rt-sim-tiny"):
        resolve_model("rt-sim-huge")
    assert "no shipped model has that id" in one_line_error(capsys, "run", "--objects", "builtin:household.yaml", "--model", "rt-sim-huge")


def test_every_shipped_model_travels_in_the_wheel() -> None:
    """pyproject's data files hold every file of every shipped model (the wheel test installs them)."""
    data_files = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["data-files"]
    models = sorted(p.name for p in (REPO / "models").iterdir() if (p / "config.json").is_file())
    assert models and sorted(Path(target).name for target in data_files) == models
    for model in models:
        assert data_files[str(MODELS_DATA_DIR / model)] == [f"models/{model}/*"]
        assert not [p for p in (REPO / "models" / model).iterdir() if p.is_dir()], "a glob takes no sub-folders"


def test_the_summary_names_the_model_by_its_folder_and_run_card(tmp_path: Path, screwdriver_objects: Path, capsys) -> None:
    assert (
        main(
            [
                "run",
                "--objects",
                str(screwdriver_objects),
                "--model",
                "rt-sim-tiny",
                "--limit",
                "1",
                "--world",
                "kinematic",
                "--yes",
                "--out",
                str(tmp_path / "logs"),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    folder = REPO / "models" / "rt-sim-tiny"
    assert next(line for line in out.splitlines() if line.startswith("rtgrasp")).split()[:2] == ["rtgrasp", "rt-sim-tiny"]
    steps = json.loads((folder / "run_card.json").read_text())["steps"]
    assert f"model rt-sim-tiny: {folder}; run card {folder / 'run_card.json'} (variant rt, strategy full, {steps} steps" in out
    (session,) = (tmp_path / "logs").iterdir()
    assert "run card" in (session / "summary.txt").read_text()
