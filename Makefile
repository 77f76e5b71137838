# Two commands on a fresh machine:
#   make run    a whole grasping session in the simulated workcell (no hardware, no weights)
#   make test   the test suite, the lint included, as CI runs it (make test-fast: all but the `slow` ones, in a few
#               minutes; make test-all: also the `covered_by` ones, further cases of what a test in CI proves)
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

.PHONY: run test test-fast test-all lint install clean-logs

# pip byte-compiles every file it installs (15,553 here), on one core; Python compiles the few it
# imports (3,835 for the suite's libraries) on first use instead. Measured on the shared 2-core
# machine (fresh venvs in turn, load about 3): torch plus .[sim,dev] installed in 152 s compiled,
# 53 s with --no-compile; the first import of the suite's libraries then took 16 s longer, once.
# Where PYTHONDONTWRITEBYTECODE is set, nothing would keep what an import compiles, so the install
# compiles: the venv's packages, as pip would but on every core (a fresh install, page cache dropped:
# 97 s with pip compiling, 73 s so), and the checkout's own files, which pip never compiles (each
# test process compiled what it imported of them). pip skips the few third-party files written in a
# newer Python than 3.11 (torch's py312 test helpers); so does this, hence the `|| true`.
BYTECODE := $(if $(PYTHONDONTWRITEBYTECODE),$(PY) -m compileall -qq -j 0 $(VENV)/lib $(LINT_PATHS) || true,true)

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --no-compile "$(TORCH_SPEC)"
	$(PY) -m pip install --quiet --no-compile -e ".[sim,dev]"
	$(BYTECODE)
	touch $@

install: $(VENV)/.installed

run: $(VENV)/.installed
	$(VENV)/bin/rtgrasp-robot run --objects household.yaml

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check $(LINT_PATHS)
	$(VENV)/bin/ruff format --check $(LINT_PATHS)
	$(VENV)/bin/mypy

# The suite holds the lint too (tests/test_lint.py: ruff, the formatter, mypy), run beside the other tests.
# A test marked covered_by names the test in this run that proves its behaviour (tests/conftest.py checks it).
test: $(VENV)/.installed
	$(PYTEST) -m "not covered_by"

test-fast: $(VENV)/.installed
	$(PYTEST) -m "not slow and not covered_by"

test-all: $(VENV)/.installed
	$(PYTEST)

clean-logs:
	find logs -mindepth 1 -not -name .gitkeep -delete
