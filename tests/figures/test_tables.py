"""Table II as CSV and the per-object table as LaTeX: the report's counts and intervals."""

from __future__ import annotations

import csv
from pathlib import Path

from rtgrasp_robot.figures.tables import TABLE2_COLUMNS, latex_escape, latex_table, write_table2_csv
from rtgrasp_robot.reports.comparison import wilson_interval
from tests.figures.test_report_figure import comparison  # noqa: F401 - the fixture


def tabular_rows(latex: str) -> list[list[str]]:
    """The cells of each row of the table's ``tabular``."""
    body = latex.split(r"\toprule", 1)[1].split(r"\bottomrule", 1)[0]
    return [[cell.strip() for cell in line.removesuffix(r"\\").split(" & ")] for line in body.splitlines() if line.endswith(r"\\")]


def test_the_latex_table_s_rows_are_the_report_s_counts(comparison) -> None:  # noqa: F811 - the fixture imported above
    latex = latex_table(comparison)
    assert latex.count(r"\begin{tabular}{lrr}") == 1 and latex.rstrip().endswith(r"\end{table}")
    rows = tabular_rows(latex)
    assert rows[0] == ["Object", "geometric", "grconvnet"]
    assert rows[1:3] == [["screwdriver", "5/5", "0/5"], [r"red\_mug", "1/2", "--"]]
    assert rows[3] == ["All objects", "6/7", "0/5"]
    assert rows[4] == [r"Success [\%]", "85.7", "0.0"]
    low, high = wilson_interval(6, 7)
    assert rows[5][1] == f"[{100 * low:.1f}, {100 * high:.1f}]"


def test_table_ii_holds_each_method_s_success_and_interval(tmp_path: Path, comparison) -> None:  # noqa: F811 - the fixture imported above
    rows = list(csv.DictReader(write_table2_csv(comparison, tmp_path / "table2.csv").open()))
    assert tuple(rows[0]) == TABLE2_COLUMNS
    assert [(r["method"], r["successes"], r["trials"], r["success_pct"]) for r in rows] == [
        ("geometric", "6", "7", "85.7"),
        ("grconvnet", "0", "5", "0.0"),
    ]
    low, high = wilson_interval(0, 5)
    assert (rows[1]["wilson_low_pct"], rows[1]["wilson_high_pct"]) == (f"{100 * low:.1f}", f"{100 * high:.1f}")


def test_latex_specials_are_escaped() -> None:
    assert latex_escape("a_b & 50% #1 {x} ~^\\") == r"a\_b \& 50\% \#1 \{x\} \textasciitilde{}\textasciicircum{}\textbackslash{}"
