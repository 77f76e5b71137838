"""``dataset sim`` on the command line: bad input exits 2 with one line; a small run writes a tree."""

from __future__ import annotations

from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.dataset.sim_catalogue import families


def one_line_error(capsys, *args: str) -> str:
    assert main(["dataset", "sim", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err and err.startswith("error: ")
    return err


@pytest.mark.parametrize("flag", ["--objects-per-category", "--images-per-object", "--workers"])
def test_zero_of_anything_is_refused(capsys, tmp_path: Path, flag: str) -> None:
    err = one_line_error(capsys, "--out", str(tmp_path / "out"), flag, "0")
    assert flag in err and "at least 1" in err
    assert not (tmp_path / "out").exists()


def test_an_unknown_category_lists_the_known_ones(capsys, tmp_path: Path) -> None:
    err = one_line_error(capsys, "--out", str(tmp_path / "out"), "--categories", "mug,teapot")
    assert "unknown teapot" in err and ", ".join(families()) in err


def test_an_output_that_is_a_file_or_a_full_folder_is_refused(capsys, tmp_path: Path) -> None:
    file = tmp_path / "file.txt"
    file.write_text("x")
    assert "is a file" in one_line_error(capsys, "--out", str(file))
    full = tmp_path / "full"
    full.mkdir()
    (full / "notes.txt").write_text("mine")
    assert "not empty" in one_line_error(capsys, "--out", str(full)) and "--force" in one_line_error(capsys, "--out", str(full))
    assert "no `dataset sim` output" in one_line_error(capsys, "--out", str(full), "--force")
    assert (full / "notes.txt").read_text() == "mine"


def test_a_missing_held_out_file_is_named(capsys, tmp_path: Path) -> None:
    err = one_line_error(capsys, "--out", str(tmp_path / "out"), "--held-out", str(tmp_path / "none.yaml"))
    assert "none.yaml" in err


def test_a_small_run_writes_the_tree_and_says_so(capsys, tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert (
        main(
            [
                "dataset",
                "sim",
                "--out",
                str(out),
                "--categories",
                "cup",
                "--objects-per-category",
                "1",
                "--images-per-object",
                "2",
                "--workers",
                "1",
            ]
        )
        == 0
    )
    assert "wrote 2 images of 1 objects" in capsys.readouterr().out
    assert sorted(p.name for p in (out / "01").iterdir()) == [
        "pcd0100box.txt",
        "pcd0100cneg.txt",
        "pcd0100cneg_kinds.txt",
        "pcd0100cpos.txt",
        "pcd0100r.png",
        "pcd0101box.txt",
        "pcd0101cneg.txt",
        "pcd0101cneg_kinds.txt",
        "pcd0101cpos.txt",
        "pcd0101r.png",
    ]
    assert (out / "objects.csv").read_text().splitlines()[-1] == "0101,cup_000,cup"
