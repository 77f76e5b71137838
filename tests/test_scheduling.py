"""The suite hands pytest-xdist its longest work first: the files with a ``slow`` test lead the
collection, each file's tests together and in their order."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests import conftest


class _Config:
    def getoption(self, name, default=None):
        return None

    def getini(self, name):
        return "300"


class _Item:
    def __init__(self, path: str, name: str, *marks) -> None:
        self.path, self.name, self.marks = Path(path), name, [m.mark for m in marks]

    def get_closest_marker(self, name):
        return next((m for m in self.marks if m.name == name), None)

    def add_marker(self, mark, append=True):
        self.marks.insert(len(self.marks) if append else 0, getattr(mark, "mark", mark))


def test_the_files_with_a_slow_test_come_first_each_kept_whole_and_in_order() -> None:
    items = [
        _Item("/t/test_a.py", "a1"),
        _Item("/t/test_b.py", "b1"),
        _Item("/t/test_b.py", "b2", pytest.mark.slow),
        _Item("/t/test_b.py", "b3"),
        _Item("/t/test_c.py", "c1"),
        _Item("/t/test_d.py", "d1", pytest.mark.slow),
    ]
    conftest.pytest_collection_modifyitems(_Config(), items)
    assert [i.name for i in items] == ["b1", "b2", "b3", "d1", "a1", "c1"]


def test_a_run_without_slow_tests_keeps_its_order() -> None:
    items = [_Item(f"/t/test_{n}.py", n) for n in "zyx"]
    conftest.slow_files_first(items)
    assert [i.name for i in items] == ["z", "y", "x"]
