"""Options several verbs share, as argparse parent parsers (``parents=[...]``).

Each function returns a fresh parent, so a verb can take it without sharing state with another.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rtgrasp_robot.net.urls import server_url


def _parent() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(add_help=False)


class RenamedOption(argparse.Action):
    """Stores the value like ``store``; given by its old spelling, it also prints a one-line note
    on stderr naming the new one. The old spelling stays an alias for one release.

    Use as ``add_argument("--out", "--logs", action=RenamedOption, ...)``: the first option string
    is the name, the others its old names.
    """

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values, option_string: str | None = None) -> None:
        import sys

        if option_string is not None and option_string != self.option_strings[0]:
            print(
                f"note: {option_string} is now {self.option_strings[0]} (same meaning); {option_string} goes in the next release",
                file=sys.stderr,
            )
        setattr(namespace, self.dest, values)


def workcell_options(set_example: str = "motion.speed_scale=0.3") -> argparse.ArgumentParser:
    """``--config``, ``--driver``, ``--camera``, ``--set``, ``--sim-truth`` and ``--yes``: the workcell a verb builds.

    Args:
        set_example: The ``KEY=VALUE`` the ``--set`` help shows.
    """
    parser = _parent()
    parser.add_argument("--config", type=Path, metavar="FILE", help="workcell YAML (default: the built-in simulated workcell)")
    parser.add_argument("--driver", metavar="NAME", help="driver backend (overrides driver.type)")
    parser.add_argument("--camera", metavar="NAME", help="camera backend (overrides camera.type)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"override one workcell value, e.g. --set {set_example} (repeatable)",
    )
    parser.add_argument(
        "--sim-truth",
        action="store_true",
        help="in the simulator, keep the camera where the built-in workcell's calibration puts it (its ground truth), so a calibration "
        "written there is tried against it; the same as --set camera.truth=<that file>, which an explicit --set overrides",
    )
    parser.add_argument("--yes", action="store_true", help="answer operator prompts with yes (unattended runs)")
    return parser


def model_options(*, implies: bool = True, workcell: bool = True) -> argparse.ArgumentParser:
    """``--predictor``, ``--model``, ``--adapter``, ``--model-server``, ``--model-name`` and ``--model-variant``: which predictor runs.

    Args:
        implies: Say in the help that ``--model`` and ``--model-server`` choose their predictor.
        workcell: The verb reads a workcell file, whose ``predictor.type`` ``--predictor`` overrides.
    """
    from rtgrasp_robot.answer.variants import ANSWER_FORMATS
    from rtgrasp_robot.workcell.schema import DEFAULT_PREDICTOR

    parser = _parent()
    local = " (implies --predictor rtgrasp)" if implies else ""
    served = " (implies --predictor rtgrasp-server)" if implies else ""
    default = f"the workcell's predictor.type; built in: {DEFAULT_PREDICTOR}" if workcell else DEFAULT_PREDICTOR
    parser.add_argument("--predictor", metavar="NAME", help=f"predictor backend (default: {default})")
    parser.add_argument(
        "--model", metavar="DIR|ID", help=f"model folder for the rtgrasp predictor, or a shipped model's id, e.g. rt-sim-tiny{local}"
    )
    parser.add_argument("--adapter", metavar="DIR", help="with --predictor rtgrasp: a LoRA adapter folder (sets predictor.adapter)")
    parser.add_argument("--model-server", type=server_url, metavar="URL", help=f"an OpenAI-compatible server running RT-Grasp{served}")
    parser.add_argument("--model-name", metavar="NAME", help="with --model-server: the served model's name")
    parser.add_argument(
        "--model-variant",
        choices=sorted(ANSWER_FORMATS),
        metavar="VARIANT",
        help=f"the answer variant the model writes ({', '.join(sorted(ANSWER_FORMATS))}; sets predictor.variant): "
        "a served model's, which the server cannot tell (default rt); a local model records its own",
    )
    return parser


def threads_option() -> argparse.ArgumentParser:
    """``--threads N``: torch's intra-op threads, for the verbs that run models (:mod:`rtgrasp_robot.threads`)."""
    from rtgrasp_robot.cli.numbers import COUNT

    parser = _parent()
    parser.add_argument(
        "--threads",
        type=COUNT,
        metavar="N",
        help="torch threads for the model (default: OMP_NUM_THREADS if set, else the CPUs this process may use that the "
        "machine's load leaves free, at least 1)",
    )
    return parser


def force_option(help_text: str = "replace what an earlier run wrote") -> argparse.ArgumentParser:
    """``--force``: allow replacing what an earlier run wrote (nothing is replaced without it).

    Args:
        help_text: What it replaces, for ``--help``, e.g. "replace an existing calibration/NAME.yaml".
    """
    parser = _parent()
    parser.add_argument("--force", action="store_true", help=help_text)
    return parser


def predictor_overrides(args: argparse.Namespace, default: str | None = None) -> tuple[str | None, list[str]]:
    """The predictor :func:`model_options` choose, and the workcell overrides they set.

    ``--model`` or ``--adapter`` imply the ``rtgrasp`` predictor, ``--model-server`` or
    ``--model-name`` the ``rtgrasp-server`` one; an explicit ``--predictor`` wins.

    Args:
        args: Parsed arguments with :func:`model_options`.
        default: The predictor when nothing chooses one (``None``: the workcell's).

    Returns:
        The predictor backend's name (or ``None``), and ``predictor.KEY=VALUE`` overrides.

    Raises:
        UsageError: Both a local model and a model server.
    """
    from rtgrasp_robot.errors import UsageError

    if (args.model or args.adapter) and args.model_server:
        raise UsageError("choose a local model (--model) or a model server (--model-server), not both")
    implied = "rtgrasp" if args.model or args.adapter else "rtgrasp-server" if args.model_server or args.model_name else None
    from rtgrasp_robot.config.shipped_models import resolve_model

    flags = [f"predictor.model={resolve_model(args.model)}"] if args.model else []
    flags += [f"predictor.adapter={Path(args.adapter).resolve()}"] if args.adapter else []
    named = (("url", args.model_server), ("model_name", args.model_name), ("variant", getattr(args, "model_variant", None)))
    flags += [f"predictor.{name}={value}" for name, value in named if value]
    return args.predictor or implied or default, flags


def sim_truth_overrides(args: argparse.Namespace) -> list[str]:
    """``camera.truth`` set to the built-in simulated workcell's calibration where ``--sim-truth`` asks for it.

    Args:
        args: Parsed arguments with ``sim_truth``.

    Returns:
        The ``KEY=VALUE`` overrides to put before the user's ``--set`` ones (none without the flag).
    """
    return [f"camera.truth={sim_truth_file()}"] if args.sim_truth else []


def sim_truth_file() -> Path:
    """The built-in simulated workcell's calibration: where its camera really is."""
    from rtgrasp_robot.workcell.schema import load_workcell

    defaults = load_workcell({}, "<built-in workcell>")
    return Path(defaults.resolve(defaults.camera.calibration)).resolve()
