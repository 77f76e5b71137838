"""``rtgrasp-robot report``: sessions side by side, as the paper's Table II and per-object figure."""

from __future__ import annotations

import argparse
from pathlib import Path

from rtgrasp_robot.cli.options import force_option

REPORT_TXT, REPORT_CSV, CHART_PNG, CHART_SVG = "report.txt", "report.csv", "per_object.png", "per_object.svg"


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``report`` verb."""
    parser = verbs.add_parser(
        "report", help="compare sessions: success per object and per method, with 95%% Wilson intervals",
        description="Put sessions written by `run` side by side: one row per object, one column per session, each "
        "method's success with a 95% Wilson interval, and failures by reason. Only finished trials count, and only "
        "the trials every session planned alike.",
        parents=[force_option("overwrite a report already in --out")],
    )
    parser.add_argument("sessions", nargs="+", type=Path, metavar="SESSION_DIR", help="session folders under logs/")
    parser.add_argument("--out", type=Path, metavar="DIR", help=f"also write {REPORT_TXT}, {REPORT_CSV}, {CHART_PNG} and {CHART_SVG} into DIR")
    parser.add_argument("--reevaluation", action="append", default=[], type=Path, metavar="DIR",
                        help="add a `reevaluate` output as a column: its grasps' matches of the executed grasps that lifted (repeatable)")
    parser.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run ``report``."""
    from dataclasses import replace

    from rtgrasp_robot.errors import OutputWriteError, UsageError
    from rtgrasp_robot.config.outputs import atomic_file, check_output_file, check_output_folder, write_text_atomic
    from rtgrasp_robot.trials.report import compare, format_report, open_sessions, read_reevaluation, write_csv
    from rtgrasp_robot.trials.report_chart import plot_comparison

    names = (REPORT_TXT, REPORT_CSV, CHART_PNG, CHART_SVG)
    if args.out is not None:
        check_output_folder(args.out, force=None)  # a report folder may hold other reports
        if args.out.is_dir():
            for name in names:
                check_output_file(args.out / name, force=args.force)
    offline = [read_reevaluation(path) for path in args.reevaluation]
    labels = [o.label for o in offline]
    offline = [replace(o, label=f"{o.label} ({path})") if labels.count(o.label) > 1 else o for o, path in zip(offline, args.reevaluation)]
    comparison = compare(open_sessions(args.sessions))
    text = format_report(comparison, offline)
    print(text)
    if args.out is None:
        return 0
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(args.out / REPORT_TXT, text + "\n")
        with atomic_file(args.out / REPORT_CSV) as partial:
            write_csv(comparison, partial, offline)
        with atomic_file(args.out / CHART_PNG) as png, atomic_file(args.out / CHART_SVG) as svg:
            plot_comparison(comparison, png, svg)
    except OutputWriteError as err:
        raise UsageError(f"cannot write the report into {args.out}: {err.reason}") from None
    except OSError as err:
        raise UsageError(f"cannot write the report into {args.out}: {err.strerror or err}") from None
    print(f"\nreport: {args.out}  ({', '.join(names)})")
    return 0
