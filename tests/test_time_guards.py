"""The suite's time guards scale with the machine: its load and cores, and RTGRASP_TEST_TIME_FACTOR."""

from __future__ import annotations

import os

import pytest

from tests import conftest


def test_the_factor_is_the_runnable_processes_per_core_and_at_least_one(monkeypatch) -> None:
    monkeypatch.delenv(conftest.TIME_FACTOR_ENV, raising=False)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    monkeypatch.setenv("PYTEST_XDIST_WORKER_COUNT", "2")
    monkeypatch.setattr(os, "getloadavg", lambda: (0.0, 0.0, 0.0))
    assert conftest.machine_time_factor() == 1.0, "an idle machine with a worker per core"
    monkeypatch.setattr(os, "getloadavg", lambda: (1.0, 0.0, 0.0))
    assert conftest.machine_time_factor() == pytest.approx(1.5), "one busy process beside the two workers"
    monkeypatch.setenv(conftest.TIME_FACTOR_ENV, "2")
    assert conftest.machine_time_factor() == pytest.approx(3.0)


@pytest.mark.parametrize("text", ["0.5", "fast", "nan"])
def test_a_factor_below_one_or_not_a_number_is_a_usage_error(monkeypatch, text: str) -> None:
    monkeypatch.setenv(conftest.TIME_FACTOR_ENV, text)
    with pytest.raises(pytest.UsageError, match=f"{conftest.TIME_FACTOR_ENV}='{text}' is not a number of at least 1"):
        conftest.machine_time_factor()


class _Config:
    def getoption(self, name, default=None):
        return None

    def getini(self, name):
        return "300"


class _Item:
    def __init__(self, *marks) -> None:
        self.marks = list(marks)

    def get_closest_marker(self, name):
        return next((m for m in self.marks if m.name == name), None)

    def add_marker(self, mark, append=True):
        self.marks.insert(len(self.marks) if append else 0, mark.mark)


def test_every_tests_pytest_timeout_scales_with_the_factor(monkeypatch) -> None:
    monkeypatch.setattr(conftest, "TIME_FACTOR", 2.5)
    own, default = _Item(pytest.mark.timeout(30, method="thread").mark), _Item()
    conftest.pytest_collection_modifyitems(_Config(), [own, default])
    assert own.get_closest_marker("timeout").args == (75.0,) and own.get_closest_marker("timeout").kwargs == {"method": "thread"}
    assert default.get_closest_marker("timeout").args == (750.0,)
    assert conftest.guard_s(240.0) == 600.0
