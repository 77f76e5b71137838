"""``model export``: a run's whole model becomes a checked, self-contained model folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.llava.checksums import CHECKSUMS_FILE, verify_checksums
from rtgrasp_robot.llava.loading import load_vlm
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A run folder as `train --strategy full` leaves it: model/ and run_card.json."""
    run = tmp_path_factory.mktemp("run")
    build_tiny_vlm(run / "model", TinySpec(image_size_px=40, patch_size_px=10))
    (run / "run_card.json").write_text(json.dumps({"format": "rtgrasp-run/1", "steps": 3}))
    return run


def test_export_copies_the_model_and_card_and_checks_them(tmp_path, run_dir) -> None:
    out = tmp_path / "models" / "m"
    assert main(["model", "export", str(run_dir), "--out", str(out)]) == 0
    assert json.loads((out / "run_card.json").read_text())["steps"] == 3
    assert (out / CHECKSUMS_FILE).is_file() and verify_checksums(out) >= 3
    assert load_vlm(out).model is not None


def test_export_refuses_an_occupied_folder_without_force(tmp_path, run_dir, capsys) -> None:
    out = tmp_path / "m"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    assert main(["model", "export", str(run_dir), "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err and (out / "keep.txt").read_text() == "mine"
    assert main(["model", "export", str(run_dir), "--out", str(out), "--force"]) == 0
    assert not (out / "keep.txt").exists() and (out / "config.json").is_file()


@pytest.mark.parametrize("broken", ["no-card", "no-model"])
def test_export_needs_a_finished_run_with_a_whole_model(tmp_path, broken, capsys) -> None:
    run = tmp_path / "run"
    run.mkdir()
    if broken == "no-model":
        (run / "run_card.json").write_text("{}")
    assert main(["model", "export", str(run), "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err.strip()
    assert ("run_card.json" if broken == "no-card" else "no whole model") in err and "\n" not in err
