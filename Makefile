# Two commands on a fresh machine:
#   make run    a whole grasping session in the simulated workcell (no hardware, no weights)
#   make test   the test suite, the lint included (make test-fast: all but the `slow` ones, in a few minutes)
# Both create the virtual environment in .venv on first use.

VENV ?= .venv
PY := $(VENV)/bin/python
# The CPU set-up path pins torch, so pip does not fetch a multi-GB CUDA build.
TORCH_SPEC ?= torch==2.13.0
# pytest-xdist workers: one per core by default (tests that must not overlap share an xdist_group).
TEST_WORKERS ?= auto
PYTEST := $(PY) -m pytest -n $(TEST_WORKERS) --dist loadgroup
# What the linter and the formatter hold (their rules: pyproject.toml's [tool.ruff]); mypy's files are in [tool.mypy].
LINT_PATHS := rtgrasp_robot drivers benchmarks tests docs

.PHONY: run test test-fast lint install clean-logs

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "$(TORCH_SPEC)"
	$(PY) -m pip install --quiet -e ".[sim,dev]"
	touch $@

install: $(VENV)/.installed

run: $(VENV)/.installed
	$(VENV)/bin/rtgrasp-robot run --objects household.yaml

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check $(LINT_PATHS)
	$(VENV)/bin/ruff format --check $(LINT_PATHS)
	$(VENV)/bin/mypy

# The suite holds the lint too (tests/test_lint.py: ruff, the formatter, mypy), run beside the other tests.
test: $(VENV)/.installed
	$(PYTEST)

test-fast: $(VENV)/.installed
	$(PYTEST) -m "not slow"

clean-logs:
	find logs -mindepth 1 -not -name .gitkeep -delete
