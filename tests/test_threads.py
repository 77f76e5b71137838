"""torch's intra-op threads fit the machine: --threads, then OMP_NUM_THREADS, then the CPUs this
process may use that the machine's load leaves free."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import torch

from rtgrasp_robot.errors import UsageError
from rtgrasp_robot.threads import OMP_VARIABLE, ThreadSource, apply_threads, choose_threads, free_cpus, usable_cpus
from tests.conftest import guard_s, one_line_error, subprocess_env


@pytest.fixture
def torch_threads():
    """Put torch's thread count and OMP_NUM_THREADS back as they were."""
    before, env = torch.get_num_threads(), os.environ.get(OMP_VARIABLE)
    yield
    torch.set_num_threads(before)
    if env is None:
        os.environ.pop(OMP_VARIABLE, None)
    else:
        os.environ[OMP_VARIABLE] = env


@pytest.mark.parametrize(
    ("usable", "load", "online", "free"),
    [
        (2, 0.0, 2, 2),  # an idle machine: every CPU
        (2, 1.0, 2, 1),  # one CPU-bound process beside it: the other CPU
        (2, 3.6, 2, 1),  # overloaded: still one thread
        (16, 0.4, 16, 16),
        (16, 4.0, 16, 12),
        (4, 8.0, 32, 3),  # 4 of 32 CPUs: their share of the load is 1
        (1, 0.0, 8, 1),
    ],
)
def test_the_free_cpus_are_the_usable_ones_less_their_share_of_the_load(usable: int, load: float, online: int, free: int) -> None:
    assert free_cpus(usable, load, online) == free


def test_the_usable_cpus_are_the_affinity_mask() -> None:
    assert usable_cpus() == len(os.sched_getaffinity(0))


def test_the_option_beats_the_environment_which_beats_the_machine() -> None:
    assert choose_threads(3, {OMP_VARIABLE: "5"}) == (choice := choose_threads(3, {}))
    assert (choice.count, choice.source) == (3, ThreadSource.OPTION)
    from_env = choose_threads(None, {OMP_VARIABLE: " 5 "})
    assert (from_env.count, from_env.source) == (5, ThreadSource.ENVIRONMENT)
    machine = choose_threads(None, {})
    assert machine.source is ThreadSource.MACHINE and 1 <= machine.count <= usable_cpus()


@pytest.mark.parametrize("text", ["0", "-2", "two", "1.5"])
def test_an_omp_num_threads_that_is_no_count_is_a_usage_error(text: str) -> None:
    with pytest.raises(UsageError, match=f"OMP_NUM_THREADS={text!r} is not a thread count"):
        choose_threads(None, {OMP_VARIABLE: text})


def test_a_loaded_torch_gets_the_count_at_once(torch_threads) -> None:
    assert apply_threads(3).count == 3
    assert torch.get_num_threads() == 3
    assert apply_threads(1).count == 1
    assert torch.get_num_threads() == 1


@pytest.mark.skipif(usable_cpus() < 2, reason="torch's own default is one thread here")
def test_before_torch_loads_the_count_reaches_it_through_the_environment() -> None:
    """One thread, below torch's default of one per core (torch caps an OMP_NUM_THREADS above the cores it sees)."""
    env = subprocess_env()
    env.pop(OMP_VARIABLE, None)
    code = (
        "import sys; from rtgrasp_robot.threads import apply_threads; apply_threads(1); "
        "assert 'torch' not in sys.modules; import torch; print(torch.get_num_threads())"
    )
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=guard_s(120), check=True)
    assert out.stdout.strip() == "1"


@pytest.mark.parametrize(
    "verb",
    [
        ["run"],
        ["eval", "--data", "d", "--split", "image-wise", "--fold", "0"],
        ["reevaluate", "s"],
        ["train", "--data", "d", "--out", "o"],
        ["experiment", "table1", "--data", "d", "--out", "o"],
    ],
)
def test_every_verb_that_runs_models_takes_threads(capsys, verb: list[str]) -> None:
    assert "argument --threads: must be a whole number, at least 1, got '0'" in one_line_error(capsys, *verb, "--threads", "0")


def test_run_applies_threads_before_its_handler(capsys, torch_threads) -> None:
    torch.set_num_threads(1)
    # --interactive without a terminal is refused by the handler, after the options are applied
    one_line_error(capsys, "run", "--threads", "2", "--interactive", "--objects", "household.yaml")
    assert torch.get_num_threads() == 2
