"""How ``experiment table1`` runs its cells: in this process, or as jobs of a scheduler.

Launchers are pluggable: one abstract base, one class per way, chosen by name from the registry.
``inline`` trains and scores each cell here, one after another; ``accelerate`` does the same but
hands each LLaVA training to ``accelerate launch``; ``slurm`` submits every cell as a SLURM job
through submitit and ``submitit-local`` runs the same jobs as local processes (submitit's local
executor: the same code path without a cluster, to try a sweep or to test it). Each job trains
and scores one cell and writes its ``eval.json``; the table is built from those, so cells that
finished before are never submitted again.
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from rtgrasp_robot.errors import ConfigError, MissingExtraError, RtGraspError, UnknownBackendError

CellJob = Callable[[Any], dict[str, Any]]
"""Trains and scores one cell (a :class:`~rtgrasp_robot.training.experiment.Cell`); returns its result."""


class CellsFailedError(RtGraspError):
    """Jobs of cells failed; the others' results are kept, so running again retries only these.

    Attributes:
        failures: ``(cell key, log file)`` of each failed cell.
    """

    def __init__(self, failures: Sequence[tuple[str, str]], total: int) -> None:
        self.failures = tuple(failures)
        listed = "; ".join(f"{key} (log: {log})" for key, log in self.failures)
        super().__init__(
            f"{len(self.failures)} of {total} cells failed: {listed}; fix the cause and run the same command again (finished cells are skipped)"
        )


@dataclass(frozen=True, kw_only=True)
class ClusterSettings:
    """What each cell's job asks the scheduler for."""

    log_dir: str
    """Where submitit writes each job's script, pickles and logs."""
    partition: str | None = None
    gpus_per_cell: int = 0
    cpus_per_cell: int | None = None
    mem_gb_per_cell: int | None = None
    time_limit_min: int = 240
    account: str | None = None
    setup: tuple[str, ...] = ()
    """Shell lines each job runs first, e.g. ``module load cuda`` or ``source .venv/bin/activate``."""
    max_parallel: int | None = None
    """Jobs in flight at once; ``None``: every cell at once."""


class Launcher(abc.ABC):
    """Runs cells and returns their results.

    Args:
        cluster: What each job asks for (only the scheduler launchers read it).
    """

    registry: ClassVar[dict[str, type[Launcher]]] = {}

    def __init__(self, cluster: ClusterSettings) -> None:
        self.cluster = cluster

    @classmethod
    def register(cls, name: str) -> Callable[[type[Launcher]], type[Launcher]]:
        """Class decorator: make a launcher available as ``--launcher name``."""

        def decorate(launcher: type[Launcher]) -> type[Launcher]:
            cls.registry[name] = launcher
            return launcher

        return decorate

    @classmethod
    def named(cls, name: str) -> type[Launcher]:
        """The launcher registered as ``name``.

        Raises:
            UnknownBackendError: No such launcher, naming the registered ones.
        """
        if name not in cls.registry:
            raise UnknownBackendError("<command line>", "--launcher", "launcher", name, sorted(cls.registry))
        return cls.registry[name]

    @abc.abstractmethod
    def run(self, cells: Sequence[Any], job: CellJob, *, progress: bool) -> dict[str, dict[str, Any]]:
        """Run ``job`` on every cell; returns each cell's result by its key.

        Raises:
            CellsFailedError: A scheduler's job failed (an inline cell's error propagates as it is).
        """


@Launcher.register("inline")
class InlineLauncher(Launcher):
    """Every cell in this process, one after another."""

    def run(self, cells: Sequence[Any], job: CellJob, *, progress: bool) -> dict[str, dict[str, Any]]:
        from tqdm import tqdm

        return {cell.key: job(cell) for cell in tqdm(cells, unit="cell", desc="table1", disable=not progress)}


@Launcher.register("accelerate")
class AccelerateLauncher(InlineLauncher):
    """As ``inline``, with each LLaVA training run by ``accelerate launch`` (the row reads the setting)."""


class SubmititLauncher(Launcher):
    """Every cell as a submitit job; at most ``max_parallel`` in flight, waited for in order."""

    @abc.abstractmethod
    def executor(self, submitit: Any) -> Any:
        """The submitit executor, its parameters set from :attr:`cluster`."""

    def run(self, cells: Sequence[Any], job: CellJob, *, progress: bool) -> dict[str, dict[str, Any]]:
        from tqdm import tqdm

        executor = self.executor(_import_submitit())
        window = self.cluster.max_parallel or len(cells)
        results: dict[str, dict[str, Any]] = {}
        failures: list[tuple[str, str]] = []
        in_flight: list[tuple[Any, Any]] = []
        bar = tqdm(total=len(cells), unit="cell", desc="table1", disable=not progress)
        for cell in cells:
            in_flight.append((cell, executor.submit(job, cell)))
            if len(in_flight) >= window:
                self._collect(in_flight.pop(0), results, failures, bar)
        while in_flight:
            self._collect(in_flight.pop(0), results, failures, bar)
        bar.close()
        if failures:
            raise CellsFailedError(failures, len(cells))
        return results

    @staticmethod
    def _collect(submitted: tuple[Any, Any], results: dict[str, dict[str, Any]], failures: list[tuple[str, str]], bar: Any) -> None:
        """Wait for one job; keep its result or its failure."""
        from submitit.core.utils import UncompletedJobError

        cell, job = submitted
        try:
            results[cell.key] = job.result()
        except UncompletedJobError:
            failures.append((cell.key, str(job.paths.stderr)))
        bar.update(1)


@Launcher.register("slurm")
class SlurmLauncher(SubmititLauncher):
    """Every cell as a SLURM job (``sbatch`` through submitit), with the cluster settings' resources."""

    def executor(self, submitit: Any) -> Any:
        """The SLURM executor.

        Raises:
            ConfigError: No ``srun`` here: not a SLURM login node.
        """
        import shutil

        if shutil.which("srun") is None:
            raise ConfigError(
                "<command line>",
                "--launcher",
                "slurm needs SLURM's srun and sbatch on PATH: run this on the cluster's login node, or try the sweep here with --launcher submitit-local",
            )
        c = self.cluster
        executor = submitit.SlurmExecutor(folder=c.log_dir, max_num_timeout=0)
        optional = {
            "partition": c.partition,
            "cpus_per_task": c.cpus_per_cell,
            "account": c.account,
            "mem": f"{c.mem_gb_per_cell}GB" if c.mem_gb_per_cell else None,
        }
        executor.update_parameters(
            job_name="rtgrasp-table1",
            time=c.time_limit_min,
            gpus_per_node=c.gpus_per_cell or None,
            ntasks_per_node=1,
            setup=list(c.setup),
            **{k: v for k, v in optional.items() if v is not None},
        )
        return executor


@Launcher.register("submitit-local")
class SubmititLocalLauncher(SubmititLauncher):
    """Every cell as a local process through submitit's local executor: a sweep without a cluster."""

    def executor(self, submitit: Any) -> Any:
        c = self.cluster
        executor = submitit.LocalExecutor(folder=c.log_dir)
        executor.update_parameters(timeout_min=c.time_limit_min, gpus_per_node=c.gpus_per_cell, setup=list(c.setup))
        return executor


def _import_submitit() -> Any:
    """submitit, or an error naming the extra that installs it."""
    try:
        import submitit
    except ImportError:
        raise MissingExtraError("submitit", "cluster") from None
    return submitit
