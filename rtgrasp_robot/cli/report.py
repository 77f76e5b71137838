"""``rtgrasp-robot report``: sessions side by side, as the paper's Table II and per-object figure."""

from __future__ import annotations

import argparse
from pathlib import Path

from rtgrasp_robot.cli.options import force_option

REPORT_TXT, REPORT_CSV = "report.txt", "report.csv"
FIGURE_STEM, TABLE2_CSV, TABLE_TEX = "per_object", "table2.csv", "table2.tex"
FIGURES = tuple(f"{FIGURE_STEM}.{fmt}" for fmt in ("png", "svg", "pdf"))


def contact_sheet_names(session_names: list[str]) -> list[str]:
    """The file names of the sessions' contact sheets in the report folder: by session name, and
    numbered in the order given where two sessions share one."""
    return [
        f"contact_sheet_{name}.png" if session_names.count(name) == 1 else f"contact_sheet_{k}_{name}.png"
        for k, name in enumerate(session_names, start=1)
    ]


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``report`` verb."""
    parser = verbs.add_parser(
        "report",
        help="compare sessions: success per object and per method, with 95%% Wilson intervals",
        description="Put sessions written by `run` side by side: one row per object, one column per session, each "
        "method's success with a 95% Wilson interval, and failures by reason. Only finished trials count, and only "
        "the trials every session planned alike.",
        parents=[force_option("overwrite a report already in --out")],
    )
    parser.add_argument("sessions", nargs="+", type=Path, metavar="SESSION_DIR", help="session folders under logs/")
    parser.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help=f"also write {REPORT_TXT}, {REPORT_CSV}, the figure ({', '.join(FIGURES)}), Table II ({TABLE2_CSV}, {TABLE_TEX}) "
        "and each session's contact sheet (contact_sheet_SESSION.png: every trial's crop with its grasp) into DIR",
    )
    parser.add_argument(
        "--reevaluation",
        action="append",
        default=[],
        type=Path,
        metavar="DIR",
        help="add a `reevaluate` output as a column: its grasps' matches of the executed grasps that lifted (repeatable)",
    )
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run ``report``."""
    from dataclasses import replace

    from rtgrasp_robot.config.outputs import atomic_file, check_output_file, check_output_folder, write_text_atomic
    from rtgrasp_robot.errors import OutputWriteError, UsageError
    from rtgrasp_robot.figures.report_figure import require_matplotlib
    from rtgrasp_robot.reports.comparison import compare, format_report, open_sessions, read_reevaluation, write_csv

    sessions = open_sessions(args.sessions)
    names = (REPORT_TXT, REPORT_CSV, *FIGURES, TABLE2_CSV, TABLE_TEX, *contact_sheet_names([s.name for s in sessions]))
    if args.out is not None:
        require_matplotlib()
        check_output_folder(args.out, force=None)  # a report folder may hold other reports
        if args.out.is_dir():
            for name in names:
                check_output_file(args.out / name, force=args.force)
    offline = [read_reevaluation(path) for path in args.reevaluation]
    labels = [o.label for o in offline]
    offline = [replace(o, label=f"{o.label} ({path})") if labels.count(o.label) > 1 else o for o, path in zip(offline, args.reevaluation)]
    comparison = compare(sessions)
    text = format_report(comparison, offline)
    print(text)
    if args.out is None:
        return 0
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(args.out / REPORT_TXT, text + "\n")
        with atomic_file(args.out / REPORT_CSV) as partial:
            write_csv(comparison, partial, offline)
        _write_figures(comparison, args.out)
    except OutputWriteError as err:
        raise UsageError(f"cannot write the report into {args.out}: {err.reason}") from None
    except OSError as err:
        raise UsageError(f"cannot write the report into {args.out}: {err.strerror or err}") from None
    print(f"\nreport: {args.out}  ({', '.join(names)})")
    return 0


def _write_figures(comparison, out: Path) -> None:
    """Write the figure, Table II and the contact sheets into ``out``, each file whole or not at all."""
    from contextlib import ExitStack

    from rtgrasp_robot.config.outputs import atomic_file, write_text_atomic
    from rtgrasp_robot.figures.contact_sheet import write_contact_sheet
    from rtgrasp_robot.figures.report_figure import FORMATS, comparison_figure, write_figure
    from rtgrasp_robot.figures.tables import latex_table, write_table2_csv

    with ExitStack() as stack:
        partials = {fmt: stack.enter_context(atomic_file(out / f"{FIGURE_STEM}.{fmt}")) for fmt in FORMATS}
        write_figure(comparison_figure(comparison), partials)
    with atomic_file(out / TABLE2_CSV) as partial:
        write_table2_csv(comparison, partial)
    write_text_atomic(out / TABLE_TEX, latex_table(comparison))
    sheets = contact_sheet_names([c.session.name for c in comparison.columns])
    for column, name in zip(comparison.columns, sheets):
        with atomic_file(out / name) as partial:
            write_contact_sheet(column.session, partial, column.label)
