"""``rtgrasp-robot experiment table1``: train and evaluate the paper's Table I grid."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rtgrasp_robot.cli.numbers import COUNT, POSITIVE, Whole
from rtgrasp_robot.cli.options import threads_option
from rtgrasp_robot.dataset.splits import FOLDS, SPLITS
from rtgrasp_robot.dataset.templates import ALL_VARIANTS, VARIANTS
from rtgrasp_robot.training.launchers import Launcher
from rtgrasp_robot.training.strategies import PAPER_STRATEGIES

ARCHS = ("grconvnet", "llava")
CLUSTER_OPTIONS = (
    "partition",
    "gpus_per_cell",
    "cpus_per_cell",
    "mem_per_cell",
    "time_limit",
    "account",
    "slurm_setup",
    "slurm_log_dir",
    "max_parallel",
)
"""Options of the scheduler launchers (slurm, submitit-local)."""
GRCONVNET_OPTIONS = {
    "grconvnet_input_px": "input_px",
    "grconvnet_channels": "channels",
    "grconvnet_max_steps": "max_steps",
    "grconvnet_batch_size": "batch_size",
}
"""Options of the GR-ConvNet row, and the ``GrConvNetSettings`` field each sets."""
LLAVA_OPTIONS = ("base", "max_steps", "epochs", "batch_size", "per_device_batch", "accelerate_config")
"""Options of the LLaVA rows."""


def _names(choices: tuple[str, ...]):
    def parse(text: str) -> tuple[str, ...]:
        names = tuple(n.strip() for n in text.split(",") if n.strip())
        bad = [n for n in names if n not in choices]
        if bad or not names:
            raise argparse.ArgumentTypeError(f"choose from {', '.join(choices)}")
        return names

    return parse


def _folds(text: str) -> tuple[int, ...]:
    try:
        folds = tuple(int(k) for k in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError("a comma-separated list of folds, e.g. 0,1,2") from None
    if not folds or any(not 0 <= k < FOLDS for k in folds):
        raise argparse.ArgumentTypeError(f"folds are 0..{FOLDS - 1}")
    return folds


def _minutes(text: str) -> int:
    """A time limit as minutes (``90``) or hours and minutes (``1:30``, ``1:30:00``)."""
    parts = text.split(":")
    try:
        numbers = [int(p) for p in parts]
    except ValueError:
        numbers = []
    if not 1 <= len(numbers) <= 3 or any(n < 0 for n in numbers):
        raise argparse.ArgumentTypeError("minutes (e.g. 90) or H:MM[:SS] (e.g. 1:30:00)")
    hours, minutes, seconds = (0, numbers[0], 0) if len(numbers) == 1 else (*numbers, 0)[:3]
    total = hours * 60 + minutes + (1 if seconds else 0)
    if total < 1:
        raise argparse.ArgumentTypeError("at least one minute")
    return total


def _at_least(low: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = low - 1
        if value < low:
            raise argparse.ArgumentTypeError(f"a whole number, at least {low}")
        return value

    return parse


_positive = _at_least(1)


def _add_cluster_options(table: argparse.ArgumentParser) -> None:
    group = table.add_argument_group("--launcher slurm / submitit-local (each cell one job)")
    group.add_argument("--partition", help="SLURM partition of the jobs")
    group.add_argument("--gpus-per-cell", type=_at_least(0), default=0, metavar="N", help="GPUs of each job (default 0)")
    group.add_argument("--cpus-per-cell", type=_positive, metavar="N", help="CPUs of each job (default: the scheduler's)")
    group.add_argument("--mem-per-cell", type=_positive, metavar="GB", help="memory of each job [GB] (default: the scheduler's)")
    group.add_argument("--time-limit", type=_minutes, default=240, metavar="MIN|H:MM", help="wall-time limit of each job (default 4:00)")
    group.add_argument("--account", help="SLURM account to charge")
    group.add_argument(
        "--slurm-setup",
        action="append",
        default=[],
        metavar="LINE",
        help="a shell line each job runs first, e.g. 'source /shared/venv/bin/activate' (repeatable)",
    )
    group.add_argument("--slurm-log-dir", type=Path, metavar="DIR", help="job scripts and logs (default OUT/jobs)")
    group.add_argument("--max-parallel", type=_positive, metavar="N", help="jobs in flight at once (default: every cell)")


def add_parser(verbs: argparse._SubParsersAction) -> None:
    """Register the ``experiment`` verb."""
    parser = verbs.add_parser("experiment", help="reproduce the paper's experiments")
    actions = parser.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    table = actions.add_parser(
        "table1",
        help="GR-ConvNet and both strategies x three variants, x two splits x five folds, each on original and augmented crops, decoded freely and constrained; resumable",
        parents=[threads_option()],
    )
    table.add_argument("--data", type=Path, required=True, metavar="DIR", help="a folder written by `dataset build`")
    table.add_argument("--base", type=Path, metavar="MODEL_DIR", help="the LLaVA base model (needed unless --archs grconvnet)")
    table.add_argument(
        "--out",
        type=Path,
        required=True,
        metavar="DIR",
        help="the experiment folder: each cell's run and predictions, and the table (resumable)",
    )
    table.add_argument(
        "--archs",
        type=_names(ARCHS),
        default=ARCHS,
        help="the rows: GR-ConvNet and/or the LLaVA strategies x variants (default: both, as the paper's Table I)",
    )
    table.add_argument(
        "--strategies",
        type=_names(PAPER_STRATEGIES),
        default=PAPER_STRATEGIES,
        help=f"the LLaVA strategies, comma-separated (default: {','.join(PAPER_STRATEGIES)})",
    )
    table.add_argument("--variants", type=_names(ALL_VARIANTS), default=VARIANTS, help=f"default: the paper's {','.join(VARIANTS)}")
    table.add_argument("--splits", type=_names(SPLITS), default=SPLITS, help=f"the splits, comma-separated (default: {','.join(SPLITS)})")
    table.add_argument(
        "--folds", type=_folds, default=tuple(range(FOLDS)), help=f"the held-out folds, comma-separated (default: all {FOLDS})"
    )
    table.add_argument("--max-steps", type=COUNT, help="training steps per LLaVA cell (default: one epoch)")
    table.add_argument("--epochs", type=POSITIVE, help="training epochs per LLaVA cell (default: train's)")
    table.add_argument("--batch-size", type=COUNT, help="effective batch of each LLaVA cell (default: train's, 32)")
    table.add_argument("--per-device-batch", type=COUNT, help="samples per device per step of each LLaVA cell (default: train's)")
    table.add_argument("--eval-limit", type=COUNT, help="evaluate only the first N samples of each fold")
    table.add_argument(
        "--sets",
        type=_names(("augmented", "original")),
        default=("augmented", "original"),
        help="score each fold's augmented crops and/or original images (default: both)",
    )
    table.add_argument(
        "--decodings",
        type=_names(("unconstrained", "constrained")),
        default=("unconstrained", "constrained"),
        help="decode freely and/or under the answer's regex (default: both)",
    )
    table.add_argument(
        "--launcher",
        choices=sorted(Launcher.registry),
        default="inline",
        help="inline: each cell here; accelerate: LLaVA trainings under `accelerate launch`; slurm: each cell a SLURM job (submitit); "
        "submitit-local: the same jobs as local processes, to try a sweep without a cluster",
    )
    table.add_argument(
        "--accelerate-config",
        type=Path,
        metavar="FILE",
        help="config for `accelerate launch`, e.g. rtgrasp_robot/training/configs/accelerate_fsdp.yaml (implies --launcher accelerate)",
    )
    grconvnet = table.add_argument_group("the GR-ConvNet row")
    grconvnet.add_argument("--grconvnet-input-px", type=Whole(ge=4), help="its input size (default 224, the paper's)")
    grconvnet.add_argument("--grconvnet-channels", type=COUNT, help="its base channels (default 32)")
    grconvnet.add_argument("--grconvnet-max-steps", type=COUNT, help="its training steps per cell (default: one epoch)")
    grconvnet.add_argument("--grconvnet-batch-size", type=COUNT, help="its batch (default 8)")
    _add_cluster_options(table)
    table.set_defaults(handler=handle, cluster_defaults={name: table.get_default(name) for name in CLUSTER_OPTIONS})


def handle(args: argparse.Namespace) -> int:
    """Run ``experiment table1``."""
    from rtgrasp_robot.config.outputs import check_output_folder
    from rtgrasp_robot.dataset.build import SampleSet
    from rtgrasp_robot.errors import UsageError
    from rtgrasp_robot.training.experiment import run_table1
    from rtgrasp_robot.training.experiment_settings import ExperimentSettings
    from rtgrasp_robot.training.launchers import ClusterSettings, SubmititLauncher

    check_output_folder(args.out, force=None)  # a second run skips the finished cells
    if "llava" in args.archs and args.base is None:
        raise UsageError("--base MODEL_DIR is needed for the LLaVA rows; give it, or run only GR-ConvNet with --archs grconvnet")
    for arch, options in (("grconvnet", tuple(GRCONVNET_OPTIONS)), ("llava", LLAVA_OPTIONS)):
        unused = [name for name in options if arch not in args.archs and getattr(args, name) is not None]
        if unused:
            raise UsageError(
                f"--{unused[0].replace('_', '-')} applies to the {arch} rows, which --archs {','.join(args.archs)} leaves out; drop it"
            )
    scheduled = issubclass(Launcher.named(args.launcher), SubmititLauncher)
    given = [name for name in CLUSTER_OPTIONS if getattr(args, name) != args.cluster_defaults[name]]
    if given and not scheduled:
        raise UsageError(f"--{given[0].replace('_', '-')} applies to --launcher slurm or submitit-local, not {args.launcher}")
    if args.accelerate_config and args.launcher not in ("inline", "accelerate"):
        raise UsageError(
            f"--accelerate-config runs the trainings here under `accelerate launch`; it does not combine with --launcher {args.launcher}"
        )
    if args.accelerate_config and not args.accelerate_config.is_file():
        raise UsageError(f"--accelerate-config: no such file {args.accelerate_config}; shipped ones are in rtgrasp_robot/training/configs/")
    train = {
        k: v
        for k, v in (
            ("max_steps", args.max_steps),
            ("epochs", args.epochs),
            ("batch_size", args.batch_size),
            ("per_device_batch", args.per_device_batch),
        )
        if v is not None
    }
    grconvnet = {field: getattr(args, option) for option, field in GRCONVNET_OPTIONS.items() if getattr(args, option) is not None}
    cluster = ClusterSettings(
        log_dir=str(args.slurm_log_dir or args.out / "jobs"),
        partition=args.partition,
        gpus_per_cell=args.gpus_per_cell,
        cpus_per_cell=args.cpus_per_cell,
        mem_gb_per_cell=args.mem_per_cell,
        time_limit_min=args.time_limit,
        account=args.account,
        setup=tuple(args.slurm_setup),
        max_parallel=args.max_parallel,
    )
    settings = ExperimentSettings(
        data=str(args.data),
        base=str(args.base or ""),
        out=str(args.out),
        archs=args.archs,
        strategies=args.strategies,
        variants=args.variants,
        splits=args.splits,
        folds=args.folds,
        train=train | {"validate_every": 0, "save_steps": 10_000},
        eval_limit=args.eval_limit,
        sample_sets=tuple(SampleSet(name) for name in args.sets),
        decodings=args.decodings,
        launcher="accelerate" if args.accelerate_config else args.launcher,
        accelerate_config=str(args.accelerate_config) if args.accelerate_config else None,
        grconvnet=grconvnet,
        cluster=cluster,
    )
    print(run_table1(settings, progress=sys.stderr.isatty()))
    print(f"\nsaved: {args.out / 'table1.txt'}")
    return 0
