"""The object file: the shipped household set, and errors that name the object and field."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from rtgrasp_robot.config.objects import PLACEMENTS_PER_OBJECT, load_objects
from rtgrasp_robot.errors import ConfigError
from tests.conftest import HOUSEHOLD


def test_household_has_27_objects_with_5_placements() -> None:
    objects = load_objects(HOUSEHOLD).objects
    assert len(objects) == 27
    assert all(len(o.placements) == PLACEMENTS_PER_OBJECT for o in objects)
    categories = {o.category for o in objects}
    assert {"mug", "screwdriver", "scissors", "bottle", "fruit", "box", "toy"} <= categories
    for obj in objects:
        assert min(p.lowest_z_m() for p in obj.shape) == pytest.approx(0.0, abs=1e-3)


def break_object(doc: dict, index: int, **changes) -> dict:
    doc = yaml.safe_load(yaml.safe_dump(doc))
    doc["objects"][index].update(changes)
    return doc


@pytest.mark.parametrize(
    ("changes", "field", "words"),
    [
        ({"placements": [{"x": 0, "y": 0, "yaw": 0}] * 4}, "placements", "exactly 5"),
        ({"mass_kg": -1}, "mass_kg", "> 0"),
        ({"rgba": [1, 0, 0]}, "rgba", "exactly 4"),
        ({"shape": [{"type": "cone", "pos": [0, 0, 0]}]}, "shape[0].type", "choose one of: box, cylinder, sphere"),
        ({"shape": [{"type": "box", "size": [0.1, 0.1, 0.1], "pos": [0, 0, 0.2]}]}, "", "rests on the table"),
        ({"colour": "red"}, "colour", "unknown key"),
        ({"name": "Red Mug"}, "name", "lowercase"),
    ],
)
def test_errors_name_the_object_and_field(tmp_path: Path, household_doc: dict, changes: dict, field: str, words: str) -> None:
    path = tmp_path / "objects.yaml"
    path.write_text(yaml.safe_dump(break_object(household_doc, 2, **changes)))
    with pytest.raises(ConfigError) as info:
        load_objects(path)
    err = info.value
    assert err.source == str(path)
    name = changes.get("name", household_doc["objects"][2]["name"])
    assert err.key.startswith(f"objects[2] ({name})")
    assert err.key.endswith(field)
    assert words in str(err)


def test_duplicate_names_are_refused(tmp_path: Path, household_doc: dict) -> None:
    doc = {"objects": [household_doc["objects"][0], household_doc["objects"][0]]}
    path = tmp_path / "objects.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match="used twice"):
        load_objects(path)


def test_a_missing_file_is_a_config_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="does not exist"):
        load_objects(tmp_path / "nope.yaml")
