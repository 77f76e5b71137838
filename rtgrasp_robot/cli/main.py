"""``rtgrasp-robot``: the command-line entry point.

Exit codes: 0 success; 1 a runtime failure; 2 a usage or configuration error (one line, no
traceback); 130 interrupted by Ctrl-C; 143 and 129 stopped by SIGTERM and SIGHUP (``run``).

Stop signals are recorded from the first line of :func:`main` (:mod:`rtgrasp_robot.stops`), before
the backends are imported: ``run`` raises a stop at its checkpoints, so none is lost however early
it comes; the other verbs get the previous handlers back once their options are read.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from rtgrasp_robot import __version__
from rtgrasp_robot.cli.exit_codes import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE
from rtgrasp_robot.errors import ConfigError, MissingExtraError, RtGraspError, SessionError, TrialLogError, UsageError
from rtgrasp_robot.stops import StopSignals

USAGE_ERRORS = (ConfigError, MissingExtraError, SessionError, TrialLogError)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def build_parser() -> argparse.ArgumentParser:
    """The parser with every verb."""
    from rtgrasp_robot.cli import calibrate, config, dataset, evaluate, experiment, init, model, reevaluate, replay, report, run, train

    parser = _Parser(
        prog="rtgrasp-robot",
        description="RT-Grasp on a Franka arm: predict, plan, execute and log grasping trials.",
    )
    parser.add_argument("--version", action="version", version=f"rtgrasp-robot {__version__}")
    verbs = parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)
    verbs.required = True
    run.add_parser(verbs)
    calibrate.add_parser(verbs)
    replay.add_parser(verbs)
    model.add_parser(verbs)
    dataset.add_parser(verbs)
    evaluate.add_parser(verbs)
    train.add_parser(verbs)
    experiment.add_parser(verbs)
    report.add_parser(verbs)
    reevaluate.add_parser(verbs)
    init.add_parser(verbs)
    config.add_parser(verbs)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    with StopSignals() as stops:
        try:
            import rtgrasp_robot.workcell.backends  # noqa: F401 - the composition root: fills the backend registries

            parser = build_parser()
            args = parser.parse_args(argv)
            if hasattr(args, "threads"):  # a verb that runs models (cli/options.py threads_option)
                from rtgrasp_robot.threads import apply_threads

                apply_threads(args.threads)
            if not getattr(args, "stops_at_checkpoints", False):
                stops.restore()  # a verb without checkpoints: a signal raises (or ends it) where it lands
            return int(args.handler(args) or EXIT_OK)
        except UsageError as err:
            print(f"error: {err}", file=sys.stderr)
            return EXIT_USAGE
        except USAGE_ERRORS as err:
            print(f"error: {err}", file=sys.stderr)
            return EXIT_USAGE
        except RtGraspError as err:
            print(f"error: {err}", file=sys.stderr)
            return EXIT_FAILURE
        except KeyboardInterrupt as interrupt:  # Ctrl-C, or a stop signal (rtgrasp_robot/stops.py)
            code = getattr(interrupt, "exit_code", EXIT_INTERRUPTED)
            print("interrupted" if code == EXIT_INTERRUPTED else f"stopped by {interrupt}", file=sys.stderr)
            return code


def entry() -> None:
    """The program's entry point (``rtgrasp-robot``, ``python -m rtgrasp_robot``): run :func:`main`
    and exit with its code.

    Where a trial log's Rerun stream stopped answering (a full disk), the Rerun SDK's own exit
    handler would wait on it forever, so the process leaves through :func:`os._exit` once its
    output is flushed: the journal is already on disk and the arm already at rest by then.
    """
    code = main()
    trial_log = sys.modules.get("rtgrasp_robot.record.trial_log")
    if trial_log is not None and trial_log.wedged_recordings():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    raise SystemExit(code)


if __name__ == "__main__":
    entry()
