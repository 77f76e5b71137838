"""``rtgrasp-robot init``: the example files copied out, nothing replaced without --force, and a
session run from such a folder, with each path resolved where it was given."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from rtgrasp_robot.cli.init import COPIES
from rtgrasp_robot.cli.main import EXIT_USAGE, main
from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file


def test_init_copies_the_example_files_and_says_what_to_run_next(tmp_path: Path, capsys) -> None:
    assert main(["init", str(tmp_path / "lab")]) == 0
    for inside, name in COPIES.items():
        assert (tmp_path / "lab" / inside).read_bytes() == builtin_file(name).read_bytes()
    out = capsys.readouterr().out
    assert out.count("wrote ") == len(COPIES)
    assert f"next: cd {tmp_path / 'lab'} && rtgrasp-robot run --objects household.yaml --config workcell.yaml" in out


def test_init_replaces_nothing_without_force(tmp_path: Path, capsys) -> None:
    edited = tmp_path / "workcell.yaml"
    edited.write_text("name: mine\n")
    assert main(["init", str(tmp_path)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "workcell.yaml already exist" in err and "--force" in err
    assert edited.read_text() == "name: mine\n"
    assert not (tmp_path / "household.yaml").exists()
    assert main(["init", str(tmp_path), "--force"]) == 0
    assert edited.read_bytes() == builtin_file("workcell.yaml").read_bytes()


@pytest.mark.parametrize("make", ["file", "folder in the way"])
def test_init_refuses_a_target_it_cannot_write(tmp_path: Path, capsys, make: str) -> None:
    target = tmp_path / "lab"
    if make == "file":
        target.write_text("")
    else:
        (target / "household.yaml").mkdir(parents=True)
    assert main(["init", str(target), "--force"]) == EXIT_USAGE
    assert capsys.readouterr().err.count("\n") == 1


def test_a_session_runs_from_any_folder_with_paths_resolved_where_they_were_given(tmp_path: Path, monkeypatch) -> None:
    """The workcell file is elsewhere and minimal; --objects and --set name files of the current folder."""
    assert main(["init", str(tmp_path / "cells")]) == 0
    here = tmp_path / "here"
    here.mkdir()
    shutil.copy(tmp_path / "cells" / "household.yaml", here / "household.yaml")
    shutil.copy(builtin_file(BUILTIN_CALIBRATION), here / "cal.yaml")
    monkeypatch.chdir(here)
    rc = main(
        [
            "run",
            "--objects",
            "household.yaml",
            "--config",
            "../cells/workcell.yaml",
            "--set",
            "camera.calibration=cal.yaml",
            "--limit",
            "1",
            "--yes",
        ]
    )
    assert rc == 0
    (session,) = (here / "logs").iterdir()
    meta = json.loads((session / "session.json").read_text())
    assert meta["workcell"]["camera"]["calibration"] == str(here / "cal.yaml")
    assert meta["workcell"]["base_dir"] == str(tmp_path / "cells")
    assert meta["objects_path"] == str(here / "household.yaml")
    assert [json.loads(line)["status"] for line in (session / "journal.jsonl").read_text().splitlines()] == ["success"]
