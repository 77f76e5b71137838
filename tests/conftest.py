"""Shared fixtures: the real household objects, small object files, and recorded frames."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import settings

import rtgrasp_robot.workcell.backends  # noqa: F401 - fills the backend registries, as the command line does
from rtgrasp_robot.workcell.schema import PANDA_HOME_Q_RAD

os.environ.setdefault("MUJOCO_GL", "egl")

# A busy machine makes example times meaningless: no deadline, and a fixed example budget. CI
# (`CI` set, as .ci/run does) also draws the same examples every run, so a failure there repeats.
settings.register_profile("dev", deadline=None, max_examples=60, print_blob=True)
settings.register_profile("ci", settings.get_profile("dev"), derandomize=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))

REPO = Path(__file__).resolve().parents[1]
HOUSEHOLD = REPO / "household.yaml"
TIME_FACTOR_ENV = "RTGRASP_TEST_TIME_FACTOR"
HOME_Q_RAD = np.array(PANDA_HOME_Q_RAD)
HOME_Q_RAD.setflags(write=False)
"""The home joint configuration (7,) [rad] of every test: the workcell's default ``robot.home_q_rad``.
Read-only, so that no test can move another's home; ``HOME_Q_RAD + dq`` and ``.copy()`` are new arrays."""


def machine_time_factor() -> float:
    """How much longer than on an idle machine a test may take here: the runnable processes per
    core once this run's workers start (the 1-minute load average plus the pytest-xdist workers,
    over the cores), at least 1, times ``RTGRASP_TEST_TIME_FACTOR`` when that is set (e.g. 3 for
    a slow emulated machine).

    Raises:
        pytest.UsageError: The variable is not a number of at least 1.
    """
    text = os.environ.get(TIME_FACTOR_ENV, "1")
    try:
        asked = float(text)
    except ValueError:
        asked = float("nan")
    if not asked >= 1.0:  # also NaN
        raise pytest.UsageError(f"{TIME_FACTOR_ENV}={text!r} is not a number of at least 1; set it to e.g. 2, or unset it")
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    return asked * max(1.0, (os.getloadavg()[0] + workers) / cores)


# Measured once per test process (each pytest-xdist worker measures its own).
TIME_FACTOR = machine_time_factor()


def guard_s(idle_s: float) -> float:
    """A time guard [s] (a subprocess timeout, a wait for a line) sized for an idle machine,
    scaled by :data:`TIME_FACTOR` so that a loaded machine does not fire it: a guard against a
    hang, never a measure."""
    return idle_s * TIME_FACTOR


# How long a test waits on a child process before calling it hung [s]: a guard against a hang on a
# loaded machine, not a measure, and under pytest's timeout (both scale alike) so the failure names the wait.
HANG_GUARD_S = guard_s(240.0)


REAL_TIME_TESTS = ("tests/sim/test_physics_world.py", "tests/sim/test_physics_recovery.py", "tests/drivers/bridge/")
"""Tests that run franky-sim's 1 kHz loop and the bridge's watchdog in real time: on two cores,
two of them at once starve each other's control loop (the bridge brakes a motion whose client
was silent for 0.25 s), so they share one pytest-xdist group and run one after another."""


COVERED_BY = "covered_by"
"""The marker of a test left out of CI (``make test``; ``make test-all`` runs it) because another
test that CI runs proves the same behaviour: ``@pytest.mark.covered_by("tests/x.py::test_y[id]",
reason="...")`` names that test and says why."""


def covered_test_problem(test_id: str) -> str | None:
    """Why ``test_id`` (``tests/file.py::test_name``, with or without ``[params]``) names no test of
    this checkout, or ``None`` when it names one.

    Args:
        test_id: A test's id relative to the repository root, as pytest prints it.
    """
    path, sep, name = test_id.partition("::")
    function = name.split("[", 1)[0]
    if not sep or not function.startswith("test_"):
        return f"{test_id!r} is not a test id (tests/file.py::test_name[params])"
    file = REPO / path
    if not file.is_file():
        return f"{path} does not exist"
    if f"def {function}(" not in file.read_text(encoding="utf-8"):
        return f"{path} defines no {function}"
    return None


def _check_covered_by(items: list[pytest.Item]) -> None:
    """Each ``covered_by`` mark names, with a reason, a test of this checkout that has no such
    mark itself (a chain would leave the behaviour out of CI)."""
    covered = {item.nodeid for item in items if item.get_closest_marker(COVERED_BY)}
    for item in items:
        mark = item.get_closest_marker(COVERED_BY)
        if mark is None:
            continue
        if len(mark.args) != 1 or not mark.kwargs.get("reason"):
            raise pytest.UsageError(f'{item.nodeid}: write covered_by("tests/file.py::test_name", reason="why that test proves this one")')
        problem = covered_test_problem(mark.args[0]) or (f"{mark.args[0]} is left out of CI too" if mark.args[0] in covered else None)
        if problem:
            raise pytest.UsageError(f"{item.nodeid}: covered_by names no test that CI runs: {problem}; name the test that proves it")


IK_WARMUP = (
    "from rtgrasp_robot.planning.ik import solve_ik; from rtgrasp_robot.robot.model import load_robot; "
    "from rtgrasp_robot.workcell.schema import PANDA_HOME_Q_RAD; import numpy as np; "
    "arm = load_robot('panda'); q = np.array(PANDA_HOME_Q_RAD); solve_ik(arm, arm.fk(q), q)"
)
"""One IK solve: numba compiles the closest-solution search (about 8 s of one core) and caches it on disk."""


def pytest_sessionstart(session: pytest.Session) -> None:
    """On a fresh checkout, compile the IK search once in the background while the xdist workers
    collect; otherwise each test process that plans before the cache exists compiles it too, at
    the same time. A run of a single process, or one whose cache is warm, starts nothing."""
    config = session.config
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    cache = Path(os.environ.get("NUMBA_CACHE_DIR") or REPO / "rtgrasp_robot" / "planning" / "__pycache__")
    if any(cache.rglob("ik_closest.closest_solutions-*.nbi")):
        return
    env = os.environ | {"OMP_NUM_THREADS": "1"}
    config.stash[_IK_WARMUP_KEY] = subprocess.Popen([sys.executable, "-c", IK_WARMUP], cwd=REPO, env=env, stdout=subprocess.DEVNULL)


def pytest_sessionfinish(session: pytest.Session) -> None:
    warmup = session.config.stash.get(_IK_WARMUP_KEY, None)
    if warmup is not None and warmup.poll() is None:
        warmup.kill()
        warmup.wait()


_IK_WARMUP_KEY = pytest.StashKey[subprocess.Popen]()


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Scale every test's pytest-timeout (its own ``timeout`` mark, or the configured default) by
    :data:`TIME_FACTOR`, put the real-time tests in one xdist group, and check every ``covered_by``
    mark (:func:`_check_covered_by`)."""
    _check_covered_by(items)
    option = config.getoption("timeout", None)
    default_s = float(option if option is not None else (config.getini("timeout") or 0))
    for item in items:
        path = getattr(item, "path", None)
        if (
            path is not None
            and Path(path).resolve().is_relative_to(REPO)
            and Path(path).resolve().relative_to(REPO).as_posix().startswith(REAL_TIME_TESTS)
        ):
            item.add_marker(pytest.mark.xdist_group("real-time"))
        mark = item.get_closest_marker("timeout")
        base_s = float(mark.args[0] if mark and mark.args else (mark.kwargs.get("timeout", default_s) if mark else default_s))
        if base_s > 0:
            kept = {k: v for k, v in (mark.kwargs if mark else {}).items() if k != "timeout"}  # e.g. method
            item.add_marker(pytest.mark.timeout(guard_s(base_s), **kept), append=False)


BRIDGE_PACKAGE_ROOT = REPO / "drivers" / "franka_bridge"
if str(BRIDGE_PACKAGE_ROOT) not in sys.path:
    sys.path.append(str(BRIDGE_PACKAGE_ROOT))  # franka_bridge, when the checkout is not pip-installed


def python_cli() -> list[str]:
    """The command that runs ``rtgrasp-robot`` with this interpreter."""
    return [sys.executable, "-m", "rtgrasp_robot"]


def subprocess_env() -> dict[str, str]:
    """Environment for CLI subprocesses: unbuffered, and the repo importable."""
    env = dict(os.environ)
    env["PYTHONUNBUFFERED"] = "1"
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(BRIDGE_PACKAGE_ROOT), env.get("PYTHONPATH", "")])
    return env


def run_child(command: list[str], **kwargs) -> subprocess.CompletedProcess[str]:
    """Run a child program to its end, within the hang guard, with its output captured as text and
    the repo importable (``env`` may be given instead); its exit code is the test's to check."""
    kwargs.setdefault("env", subprocess_env())
    return subprocess.run(command, capture_output=True, check=False, text=True, timeout=HANG_GUARD_S, **kwargs)


def popen_at_a_terminal(command: list[str], **kwargs) -> subprocess.Popen:
    """Start a child with SIGINT at its default, as at a terminal, so a Ctrl-C the test sends stops it.

    A shell's background job (``cmd &``, a CI runner's) inherits SIGINT ignored, and an ignored
    signal stays ignored across exec (the app then leaves it ignored, by design): with a handler
    installed here while the child starts, it starts with the default instead. No ``preexec_fn``,
    which is unsafe in a parent with threads.
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return subprocess.Popen(command, **kwargs)
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="session")
def household_doc() -> dict:
    """The parsed household.yaml."""
    return yaml.safe_load(HOUSEHOLD.read_text())


def five_placements(first):
    """Five distinct placements (as the object schema wants), the first one given."""
    from rtgrasp_robot.objects.object_set import Placement

    return (first, *(Placement(x=first.x + 0.02 * k, y=first.y, yaw=first.yaw + 0.1 * k) for k in range(1, 5)))


def write_objects(path: Path, household_doc: dict, names: list[str]) -> Path:
    """Write an object file holding the named household objects."""
    by_name = {o["name"]: o for o in household_doc["objects"]}
    path.write_text(yaml.safe_dump({"objects": [by_name[n] for n in names]}, sort_keys=False))
    return path


@pytest.fixture
def screwdriver_objects(tmp_path: Path, household_doc: dict) -> Path:
    """An object file with only the screwdriver (5 trials, all graspable)."""
    return write_objects(tmp_path / "screwdriver.yaml", household_doc, ["screwdriver"])


def build_cell(world: str):
    from rtgrasp_robot.workcell.build import build_workcell
    from rtgrasp_robot.workcell.schema import load_workcell

    return build_workcell(load_workcell({"driver": {"world": {"type": world}}, "predictor": {"type": "geometric"}}, "<test>"), "<test>")


@pytest.fixture(scope="session")
def sim_cell():
    """The built-in simulated workcell (MuJoCo world), built once."""
    return build_cell("mujoco")


@pytest.fixture(scope="session")
def kinematic_cell():
    """The simulated workcell with the kinematic world, built once."""
    return build_cell("kinematic")


def place(cell, obj, placement) -> None:
    """Put an object in the cell's world with the hand at home, out of the camera's view."""
    import numpy as np

    cell.world.place(obj, placement, cell.robot.fk(np.array(cell.config.robot.home_q_rad)), 0.08)


def record_frames(cell, objects_path: Path, folder: Path, count: int) -> list[str]:
    """Render the first ``count`` trials of an object file with the cell's sim camera into a
    ``files``-camera folder. Returns the trial ids."""
    from rtgrasp_robot.cameras.files.files_camera import write_frame
    from rtgrasp_robot.objects.object_set import load_objects
    from rtgrasp_robot.trials.listing import all_trials

    trials = all_trials(load_objects(objects_path))[:count]
    with cell.camera as camera:
        for trial in trials:
            place(cell, trial.obj, trial.placement)
            write_frame(folder / trial.trial_id, camera.capture())
    return [t.trial_id for t in trials]


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator."""
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def trial_sessions(tmp_path_factory: pytest.TempPathFactory, household_doc: dict) -> tuple[Path, Path]:
    """Two short sessions on the mock driver: the scissors' first 3 trials in the MuJoCo world
    (slipped, lifted, lifted), and the red mug's first in the kinematic world (no grasp)."""
    from rtgrasp_robot.cli.main import main

    root = tmp_path_factory.mktemp("trial_sessions")
    folders = []
    for name, world, limit in (("scissors", "mujoco", "3"), ("red_mug", "kinematic", "1")):
        objects = write_objects(root / f"{name}.yaml", household_doc, [name])
        assert (
            main(
                [
                    "run",
                    "--objects",
                    str(objects),
                    "--world",
                    world,
                    "--limit",
                    limit,
                    "--predictor",
                    "geometric",
                    "--yes",
                    "--out",
                    str(root / name),
                ]
            )
            == 0
        )
        (folder,) = (root / name).iterdir()
        folders.append(folder)
    return folders[0], folders[1]


@pytest.fixture(autouse=True)
def _seeded_global_generators() -> None:
    """Every test starts from the same state of the global generators (``random``, NumPy's and,
    once something has imported it, torch's), so nothing a test draws from them differs between runs."""
    import random

    random.seed(0)
    np.random.seed(0)
    if "torch" in sys.modules:
        sys.modules["torch"].manual_seed(0)


def wait_for_motion(logs: Path, trial_id: str = "*", timeout_s: float = HANG_GUARD_S) -> str:
    """Wait until a trial of the session running under ``logs`` is in its motion: its log shows
    ``planned`` and not yet ``executed`` (a trial log is flushed at every phase boundary, so a
    reader sees each as it happens).

    Args:
        logs: The session's parent folder (``run --out``).
        trial_id: Only this trial, e.g. ``"blue_cup-2"`` (any trial by default).
        timeout_s: A guard against a hung session, not a measure [s].

    Returns:
        The id of the trial in motion.
    """
    import time

    from rtgrasp_robot.errors import TrialLogError
    from rtgrasp_robot.record.reader import read_trial_log

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for rrd in logs.glob(f"*/{trial_id}.rrd"):
            try:
                events = read_trial_log(rrd).summary()["events"]
            except TrialLogError:  # created, and nothing flushed yet
                continue
            if any(e.startswith("planned") for e in events) and not any(e.startswith("executed") for e in events):
                return rrd.stem
        time.sleep(0.02)
    pytest.fail(f"no trial {trial_id!r} under {logs} was in its motion within {timeout_s:g} s")


def one_line_error(capsys, *args: str) -> str:
    """Run the CLI with ``args``; it must exit 2 with one line on stderr and no traceback. Returns that line."""
    from rtgrasp_robot.cli.main import main

    rc = main(list(args))
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err
