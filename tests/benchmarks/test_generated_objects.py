"""The object sets of freshly generated objects (benchmarks/generated_objects.py) load as object files."""

from __future__ import annotations

import pytest

from benchmarks.generated_objects import main
from rtgrasp_robot.dataset.sim_held_out import HeldOut
from rtgrasp_robot.objects.object_set import load_objects
from tests.conftest import HOUSEHOLD


def test_the_set_loads_holds_no_household_shape_and_follows_its_seed(tmp_path) -> None:
    first, again, other = tmp_path / "a.yaml", tmp_path / "b.yaml", tmp_path / "c.yaml"
    for path, seed in ((first, 7), (again, 7), (other, 8)):
        assert main(["--seed", str(seed), "--per-family", "2", "--families", "bowl,mug,toy", "--out", str(path)]) == 0
    objects = load_objects(first).objects
    assert [o.name.split("_g")[0] for o in objects] == ["bowl", "bowl", "mug", "mug", "toy", "toy"]
    assert all(len(o.placements) == 5 for o in objects)
    held_out = HeldOut(load_objects(HOUSEHOLD).objects)
    assert all(held_out.nearest(o)[1] > held_out.tolerance_m for o in objects)
    assert first.read_text() == again.read_text()
    assert first.read_text() != other.read_text()


def test_bad_options_exit_2_and_nothing_is_replaced_without_force(tmp_path, capsys) -> None:
    out = tmp_path / "set.yaml"
    out.write_text("kept")
    for argv in (["--families", "nope"], ["--per-family", "0"], []):
        with pytest.raises(SystemExit) as stop:
            main(["--seed", "1", "--out", str(out), *argv])
        assert stop.value.code == 2
    assert out.read_text() == "kept"
    assert "--force" in capsys.readouterr().err
