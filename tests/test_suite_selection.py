"""What CI runs: ``make test`` leaves out the tests marked ``covered_by``, and each such mark names,
with its reason, a test of this checkout that CI runs (tests/conftest.py checks it at collection)."""

from __future__ import annotations

import re

import pytest

from tests import conftest

PROVEN = "tests/cli/test_run_sessions.py::test_sigterm_and_sighup_stop_the_session_as_ctrl_c_does[1-129]"


class _Item:
    def __init__(self, nodeid: str, *marks) -> None:
        self.nodeid = nodeid
        self.marks = [m.mark for m in marks]

    def get_closest_marker(self, name):
        return next((m for m in self.marks if m.name == name), None)


def test_a_test_id_of_this_checkout_names_a_test_with_or_without_its_parameters() -> None:
    assert conftest.covered_test_problem(PROVEN) is None
    assert conftest.covered_test_problem(PROVEN.split("[")[0]) is None


@pytest.mark.parametrize(
    ("test_id", "problem"),
    [
        ("tests/cli/test_gone.py::test_x", "tests/cli/test_gone.py does not exist"),
        ("tests/cli/test_run_sessions.py::test_nothing_here", "tests/cli/test_run_sessions.py defines no test_nothing_here"),
        ("tests/cli/test_run_sessions.py", "is not a test id"),
        ("tests/cli/test_run_sessions.py::journal", "is not a test id"),
    ],
)
def test_an_id_that_names_no_test_says_why(test_id: str, problem: str) -> None:
    assert problem in conftest.covered_test_problem(test_id)


def test_a_mark_naming_a_real_test_with_a_reason_is_accepted() -> None:
    conftest._check_covered_by([_Item("tests/a.py::test_b", pytest.mark.covered_by(PROVEN, reason="the same handler")), _Item(PROVEN)])


@pytest.mark.parametrize(
    ("mark", "message"),
    [
        (pytest.mark.covered_by(PROVEN), "reason="),
        (pytest.mark.covered_by(reason="the same handler"), "reason="),
        (
            pytest.mark.covered_by("tests/cli/test_gone.py::test_x", reason="r"),
            "covered_by names no test that CI runs: tests/cli/test_gone.py",
        ),
    ],
)
def test_a_mark_without_its_test_or_its_reason_stops_the_collection(mark, message: str) -> None:
    with pytest.raises(pytest.UsageError, match=re.escape(message)):
        conftest._check_covered_by([_Item("tests/a.py::test_b", mark)])


def test_a_mark_naming_a_test_that_is_left_out_too_stops_the_collection() -> None:
    """A chain would leave the behaviour out of CI altogether."""
    other = _Item(PROVEN, pytest.mark.covered_by("tests/a.py::test_b", reason="r"))
    with pytest.raises(pytest.UsageError, match=re.escape(f"{PROVEN} is left out of CI too")):
        conftest._check_covered_by([_Item("tests/a.py::test_b", pytest.mark.covered_by(PROVEN, reason="r")), other])


def _recipe(target: str) -> str:
    (recipe,) = re.findall(rf"^{target}:.*\n((?:\t.*\n)+)", (conftest.REPO / "Makefile").read_text(encoding="utf-8"), flags=re.MULTILINE)
    return recipe


def test_make_test_leaves_the_covered_tests_out_and_make_test_all_runs_them() -> None:
    assert '$(PYTEST) -m "not covered_by"' in _recipe("test"), "CI (.ci/run's make test) leaves them out"
    assert '-m "not slow and not covered_by"' in _recipe("test-fast")
    assert _recipe("test-all").strip() == "$(PYTEST)"
