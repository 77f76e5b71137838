"""``rtgrasp-robot report`` on sessions that ``run`` wrote: the table, the files, and refusals."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from tests.conftest import write_objects


@pytest.fixture(scope="module")
def sessions(tmp_path_factory: pytest.TempPathFactory, household_doc: dict) -> list[Path]:
    """Two kinematic-world sessions of the screwdriver: a whole one and one that plans 3 trials."""
    root = tmp_path_factory.mktemp("report")
    objects = write_objects(root / "screwdriver.yaml", household_doc, ["screwdriver"])
    folders = []
    for logs, limit in ((root / "whole", []), (root / "cut", ["--limit", "3"])):
        assert (
            main(
                ["run", "--objects", str(objects), "--world", "kinematic", "--predictor", "geometric", "--out", str(logs), "--yes", *limit]
            )
            == 0
        )
        (folder,) = logs.iterdir()
        folders.append(folder)
    return folders


def test_report_prints_the_table_and_writes_its_files(sessions: list[Path], tmp_path: Path, capsys) -> None:
    whole, cut = sessions
    out = tmp_path / "report"
    assert main(["report", str(whole), str(cut), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    # two sessions of one method are told apart by folder name, or by path when both started in
    # the same second (their names are timestamps)
    folders = [whole.name, cut.name] if whole.name != cut.name else [str(whole), str(cut)]
    assert all(f"geometric ({folder})" in text for folder in folders)
    assert next(line for line in text.splitlines() if line.startswith("screwdriver")).split()[1:] == ["3/3", "3/3"]
    assert text.count("100.00% (3/3)") == 2 and "[43.9%, 100.0%]" in text
    assert f"{cut.name} plans 3 (--limit 3)" in text and "only the 3 trials every one planned are compared" in text
    sheets = (
        [f"contact_sheet_1_{whole.name}.png", f"contact_sheet_2_{cut.name}.png"]
        if whole.name == cut.name
        else [f"contact_sheet_{whole.name}.png", f"contact_sheet_{cut.name}.png"]
    )
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["per_object.png", "per_object.svg", "per_object.pdf", "report.csv", "report.txt", "table2.csv", "table2.tex", *sheets]
    )
    rows = list(csv.reader((out / "report.csv").open()))
    assert rows[1] == ["screwdriver", "3", "3", "3", "3"]
    assert (out / "report.txt").read_text().strip() == text.split("\nreport:")[0].strip()


def test_report_does_not_overwrite_without_force(sessions: list[Path], tmp_path: Path, capsys) -> None:
    out = tmp_path / "report"
    assert main(["report", str(sessions[0]), "--out", str(out)]) == 0
    before = (out / "report.txt").read_text()
    capsys.readouterr()
    assert main(["report", *map(str, sessions), "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and "exists; pass --force" in captured.err
    assert (out / "report.txt").read_text() == before
    assert main(["report", *map(str, sessions), "--out", str(out), "--force"]) == 0
    assert (out / "report.txt").read_text() != before


@pytest.mark.parametrize(
    ("args", "words"),
    [
        ([], "the following arguments are required: SESSION_DIR"),
        (["{tmp}"], "is not a session folder (no session.json); pass a folder under logs/"),
        (["{logs}"], "holds 1 session folder; pass them instead"),
        (["{session}", "{session}"], "is given twice"),
    ],
)
def test_bad_input_exits_2_with_one_line(sessions: list[Path], tmp_path: Path, capsys, args: list[str], words: str) -> None:
    names = {"tmp": str(tmp_path), "logs": str(sessions[0].parent), "session": str(sessions[0])}
    assert main(["report", *(a.format(**names) for a in args)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and words in captured.err and "Traceback" not in captured.err


def test_the_latex_table_and_table_ii_hold_the_report_s_counts_and_each_session_has_a_contact_sheet(
    sessions: list[Path], tmp_path: Path, capsys
) -> None:
    from PIL import Image

    from tests.figures.test_tables import tabular_rows

    whole, _cut = sessions
    out = tmp_path / "report"
    assert main(["report", str(whole), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    counts = next(line for line in text.splitlines() if line.startswith("screwdriver")).split()[1:]
    rows = tabular_rows((out / "table2.tex").read_text())
    assert rows[1] == ["screwdriver", *counts] and rows[2] == ["All objects", *counts]
    table2 = list(csv.DictReader((out / "table2.csv").open()))
    assert [(r["successes"], r["trials"]) for r in table2] == [tuple(counts[0].split("/"))]
    with Image.open(out / f"contact_sheet_{whole.name}.png") as sheet:
        assert sheet.width > 5 * 200, "five screwdriver trials in a row"


def test_without_matplotlib_report_out_names_the_extra_and_writes_nothing(
    sessions: list[Path], tmp_path: Path, capsys, monkeypatch
) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "matplotlib", None)  # importing it raises ImportError
    out = tmp_path / "report"
    assert main(["report", str(sessions[0]), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "pip install 'rtgrasp-robot[figures]'" in err and err.count("\n") == 1
    assert not out.exists()
