"""The report's tables for a paper: Table II (success per method, with its 95% Wilson interval) as
CSV, and the per-object table with the same totals as a LaTeX ``tabular`` (booktabs rules).

The counts and intervals are the report's own (:class:`rtgrasp_robot.reports.comparison.Tally`).
"""

from __future__ import annotations

import csv
from pathlib import Path

from rtgrasp_robot.reports.comparison import Comparison, Tally

TABLE2_COLUMNS = ("method", "successes", "trials", "success_pct", "wilson_low_pct", "wilson_high_pct")
LATEX_SPECIALS = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}
NO_TRIALS = "--"


def latex_escape(text: str) -> str:
    """``text`` with LaTeX's special characters escaped."""
    return "".join(LATEX_SPECIALS.get(ch, ch) for ch in text)


def _pct(value: float | None) -> str:
    return "" if value is None else f"{100 * value:.1f}"


def write_table2_csv(comparison: Comparison, path: Path) -> Path:
    """Write Table II: one row per session, its finished trials' successes, rate and Wilson interval [%].

    Returns:
        ``path``.
    """
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(TABLE2_COLUMNS)
        for column in comparison.columns:
            tally = comparison.overall(column)
            low, high = tally.interval or (None, None)
            writer.writerow([column.label, tally.successes, tally.trials, _pct(tally.rate), _pct(low), _pct(high)])
    return path


def _count(tally: Tally) -> str:
    return f"{tally.successes}/{tally.trials}" if tally.trials else NO_TRIALS


def row(cells: list[str]) -> str:
    """One ``tabular`` row."""
    return " & ".join(cells) + r" \\"


def latex_table(comparison: Comparison) -> str:
    """The per-object table and the totals as a LaTeX ``table`` (needs ``\\usepackage{booktabs}``)."""
    columns = comparison.columns
    overall = [comparison.overall(c) for c in columns]
    lines = [
        "% Grasp success per object and per method, written by `rtgrasp-robot report`; needs \\usepackage{booktabs}",
        r"\begin{table}[t]",
        r"\centering",
        r"\caption{Grasp success per object (successes/finished trials) and per method, with 95\% Wilson score intervals.}",
        r"\label{tab:grasp-success}",
        r"\begin{tabular}{l" + "r" * len(columns) + "}",
        r"\toprule",
        row(["Object"] + [latex_escape(c.label) for c in columns]),
        r"\midrule",
    ]
    lines += [row([latex_escape(name)] + [_count(comparison.per_object(c, name)) for c in columns]) for name in comparison.object_names()]
    lines += [
        r"\midrule",
        row(["All objects"] + [_count(t) for t in overall]),
        row([r"Success [\%]"] + [_pct(t.rate) or NO_TRIALS for t in overall]),
        row([r"95\% CI [\%]"] + [f"[{_pct(t.interval[0])}, {_pct(t.interval[1])}]" if t.interval else NO_TRIALS for t in overall]),
        r"\bottomrule",
        r"\end{tabular}",
        r"\end{table}",
    ]
    return "\n".join(lines) + "\n"
