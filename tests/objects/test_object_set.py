"""The object file: the shipped household set, and errors that name the object and field."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.objects import object_set as schema
from rtgrasp_robot.objects.object_set import PLACEMENTS_PER_OBJECT, load_objects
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
        ({"mass_kg": -1}, "mass_kg", ">= 0.005"),
        ({"mass_kg": 1.0e-20}, "mass_kg", ">= 0.005"),
        ({"mass_kg": 5.0}, "mass_kg", "<= 2"),
        ({"shape": [{"type": "sphere", "radius": 1e-6, "pos": [0, 0, 1e-6]}]}, "shape[0].radius", "> 0.005"),
        ({"shape": [{"type": "box", "size": [0.05, 0.004, 0.05], "pos": [0, 0, 0.025]}]}, "shape[0].size[1]", "> 0.005"),
        (
            {"shape": [{"name": "handle", "type": "box", "size": [0.02, 0.02, 0.02], "pos": [0, 0, 0.01]}] * 13},
            "shape",
            "give at most 12 values, not 13",
        ),
        ({"shape": [{"type": "box", "size": [0.3, 0.02, 0.02], "pos": [0, 0, 0.01]}]}, "", "must fit 0.25 m x 0.25 m"),
        ({"shape": [{"type": "cylinder", "radius": 0.02, "height": 0.4, "pos": [0, 0, 0.2]}]}, "", "at most 0.3 m"),
        ({"shape": [{"type": "box", "size": [0.02, 0.02, 0.02], "pos": [0, 0, 0.0115]}]}, "", "within 1 mm"),
        (
            {"placements": [{"x": 0.2, "y": 0, "yaw": 0}] + [{"x": 0.01 * k, "y": 0, "yaw": k} for k in range(4)]},
            "placements[0].x",
            "<= 0.12",
        ),
        (
            {"placements": [{"x": 0.0, "y": 0.0, "yaw": 0.1}] * 2 + [{"x": 0.05, "y": 0.01 * k, "yaw": k} for k in range(3)]},
            "",
            "1 and 2 are not distinct",
        ),
        ({"rgba": [1, 0, 0]}, "rgba", "exactly 4"),
        ({"shape": [{"type": "cone", "pos": [0, 0, 0]}]}, "shape[0].type", "choose one of: box, cylinder, hollow_cylinder, sphere"),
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


# Where household.yaml's header states each limit the loader enforces (the header is joined
# into one line first, so a limit may wrap). Factor: header unit to the code's.
HEADER_LIMITS = {
    "PLACEMENTS_PER_OBJECT": (r"list of EXACTLY (\d+) poses", 1),
    "MAX_PARTS": (r"list of 1\.\.(\d+) primitive parts", 1),
    "MIN_MASS_KG": (r"(\d+(?:\.\d+)?) <= mass_kg <=", 1),
    "MAX_MASS_KG": (r"<= mass_kg <= (\d+(?:\.\d+)?)", 1),
    "REST_TOLERANCE_M": (r"exactly z = 0 \(within (\d+(?:\.\d+)?) mm\)", 1e-3),
    "MAX_FOOTPRINT_M": (r"fits inside a (\d+(?:\.\d+)?) m x \1 m footprint", 1),
    "MAX_HEIGHT_M": (r"is at most (\d+(?:\.\d+)?) m tall", 1),
    "MIN_PART_SIZE_M": (r"each radius, each height\) is > (\d+(?:\.\d+)?) m", 1),
    "MAX_PLACEMENT_XY_M": (r"\|x\| <= (\d+(?:\.\d+)?), \|y\| <= \1", 1),
    "MAX_YAW_RAD": (r"\|yaw\| <= (\d+(?:\.\d+)?)", 1),
    "MIN_PLACEMENT_GAP_M": (r"any two are at least (\d+(?:\.\d+)?) m apart", 1),
    "MIN_YAW_GAP_RAD": (r"differ in yaw by at least (\d+(?:\.\d+)?) rad", 1),
}


def test_the_household_header_states_the_limits_the_loader_enforces() -> None:
    header = " ".join(line.lstrip("#").strip() for line in HOUSEHOLD.read_text().splitlines() if line.startswith("#"))
    for name, (pattern, factor) in HEADER_LIMITS.items():
        found = re.search(pattern, header)
        assert found, f"household.yaml's header no longer states {name} as {pattern!r}"
        assert float(found.group(1)) * factor == pytest.approx(getattr(schema, name)), name
