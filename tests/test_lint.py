"""The tools that hold the style: ruff's rules and its formatter pass on the tree, and mypy on the
package and the bridge, with the settings in pyproject.toml, so a lint break fails the suite as it
fails ``make lint``. The suite is CI's lint: mypy's minute of one core runs there beside the other
tests (pytest-xdist) instead of before them."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from tests.conftest import REPO, guard_s


def _lint_paths() -> list[str]:
    """The folders ``make lint`` hands ruff (the Makefile's LINT_PATHS: one list for both)."""
    (line,) = re.findall(r"^LINT_PATHS := (.+)$", (REPO / "Makefile").read_text(encoding="utf-8"), flags=re.MULTILINE)
    return line.split()


def _ruff(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ruff", *args], cwd=cwd, capture_output=True, check=False, text=True, timeout=guard_s(120))


def test_ruff_finds_nothing_in_the_tree() -> None:
    done = _ruff("check", "--no-cache", "--output-format", "concise", *_lint_paths())
    assert done.returncode == 0, f"ruff check (make lint) finds:\n{done.stdout[-4000:]}{done.stderr[-2000:]}"


def test_the_tree_is_as_the_formatter_writes_it() -> None:
    done = _ruff("format", "--check", "--no-cache", *_lint_paths())
    assert done.returncode == 0, f"ruff format would change these (run `ruff format`):\n{done.stdout[-4000:]}{done.stderr[-2000:]}"


def test_the_lint_paths_are_every_python_folder_of_the_tree() -> None:
    listed = subprocess.run(["git", "ls-files", "*.py"], cwd=REPO, capture_output=True, check=False, text=True, timeout=guard_s(60))
    if listed.returncode != 0:
        pytest.skip(f"not a git checkout: {listed.stderr.strip()}")
    tops = {Path(name).parts[0] for name in listed.stdout.split() if len(Path(name).parts) > 1}
    assert tops <= set(_lint_paths()), f"Python files outside make lint's LINT_PATHS: {sorted(tops - set(_lint_paths()))}"


@pytest.mark.parametrize(
    ("source", "code"),
    [
        ("import os\n", "F401"),  # pyflakes: an unused import
        ("value = 1\nprint(value)\nimport sys\n", "E402"),  # pycodestyle: an import below code (E4, added to the defaults)
        ("square = lambda x: x * x\n", "E731"),  # pycodestyle: a lambda assigned (E7, added to the defaults)
        ("import sys\nimport os\n\nprint(os, sys)\n", "I001"),  # isort: imports out of order
    ],
)
def test_the_configured_rules_catch_what_they_are_for(tmp_path: Path, source: str, code: str) -> None:
    sample = tmp_path / "sample.py"
    sample.write_text(source, encoding="utf-8")
    done = _ruff("check", "--no-cache", "--config", str(REPO / "pyproject.toml"), "--output-format", "concise", str(sample), cwd=tmp_path)
    assert done.returncode == 1 and f" {code} " in done.stdout, done.stdout + done.stderr


def test_the_formatter_holds_the_configured_line_length(tmp_path: Path) -> None:
    length = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["ruff"]["line-length"]
    call = "result = compute(" + ", ".join(f"argument_{i}" for i in range(40)) + ")\n"
    assert len(call) > length + 1
    sample = tmp_path / "sample.py"
    sample.write_text(call, encoding="utf-8")
    done = _ruff("format", "--no-cache", "--config", str(REPO / "pyproject.toml"), str(sample), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = sample.read_text(encoding="utf-8").splitlines()
    assert len(lines) > 1 and max(len(line) for line in lines) <= length


@pytest.mark.slow  # mypy in a subprocess: about a minute of one core on a fresh checkout
@pytest.mark.timeout(600)
def test_mypy_finds_nothing_in_the_package_and_the_bridge() -> None:
    """The ``make lint`` type check ([tool.mypy]'s files and settings), with its cache in the
    checkout's .mypy_cache as ``make lint`` keeps it."""
    done = subprocess.run([sys.executable, "-m", "mypy"], cwd=REPO, capture_output=True, check=False, text=True, timeout=guard_s(540))
    assert done.returncode == 0, f"mypy (make lint) finds:\n{done.stdout[-6000:]}{done.stderr[-2000:]}"


def test_make_lint_runs_ruff_the_formatter_and_mypy_and_the_suite_holds_all_three() -> None:
    makefile = (REPO / "Makefile").read_text(encoding="utf-8")
    (lint,) = re.findall(r"^lint:.*\n((?:\t.*\n)+)", makefile, flags=re.MULTILINE)
    assert "ruff check $(LINT_PATHS)" in lint and "ruff format --check $(LINT_PATHS)" in lint and "mypy" in lint
    here = Path(__file__).read_text(encoding="utf-8")
    for test in (
        "test_ruff_finds_nothing_in_the_tree",
        "test_the_tree_is_as_the_formatter_writes_it",
        "test_mypy_finds_nothing_in_the_package",
    ):
        assert f"def {test}" in here, f"the suite, CI's lint, lost {test}"
    assert re.search(r"^make test$", (REPO / ".ci" / "run").read_text(encoding="utf-8"), flags=re.MULTILINE), "CI runs the suite"
    dev = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"]["dev"]
    assert {re.split(r"[<>=]", spec)[0] for spec in dev} >= {"ruff", "mypy"}, "CI installs .[sim,dev]: the dev extra must bring the linters"
