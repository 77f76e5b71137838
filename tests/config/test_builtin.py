"""The files the built-in defaults name: shipped in the package, valid, and in the wheel's globs."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

import rtgrasp_robot
from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, CALIBRATION_README, HOUSEHOLD_OBJECTS, WORKCELL_TEMPLATE, builtin_file
from rtgrasp_robot.dataset.templates import TEMPLATES_PATH
from rtgrasp_robot.geometry.calibration_file import load_calibration
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.workcell.schema import build_raw, load_workcell

PACKAGE = Path(rtgrasp_robot.__file__).parent
PYPROJECT = PACKAGE.parent / "pyproject.toml"
EXAMPLE_KEY = re.compile(r"^# (\s*[a-z_]+:.*)$")


def test_the_built_in_files_load() -> None:
    assert load_calibration(builtin_file(BUILTIN_CALIBRATION)).intrinsics.width_px == 1280
    assert len(load_objects(builtin_file(HOUSEHOLD_OBJECTS)).objects) == 27
    assert "rtgrasp-calibration/1" in builtin_file(CALIBRATION_README).read_text()


def test_the_workcell_template_loads_as_it_is_and_with_every_example_uncommented(tmp_path: Path) -> None:
    template = builtin_file(WORKCELL_TEMPLATE)
    assert load_workcell(build_raw(template, [], {}), str(template)).name == "my-workcell"
    lines = template.read_text().splitlines()
    uncommented = [m.group(1) if (m := EXAMPLE_KEY.match(line)) else line for line in lines]
    assert sum(a != b for a, b in zip(lines, uncommented)) >= 10
    edited = tmp_path / "workcell.yaml"
    edited.write_text("\n".join(uncommented) + "\n")
    cell = load_workcell(build_raw(edited, [], {}), str(edited))
    assert (cell.camera.type, cell.driver.type, cell.predictor.type) == ("files", "bridge", "grconvnet")
    assert cell.resolve(cell.camera.calibration) == tmp_path / "calibration" / "lab.yaml"
    assert yaml.safe_load(edited.read_text())["workspace"]["x_m"] == [0.2, 0.8]


@pytest.mark.parametrize(
    "path",
    [f"data/{name}" for name in (BUILTIN_CALIBRATION, HOUSEHOLD_OBJECTS, WORKCELL_TEMPLATE, CALIBRATION_README)]
    + [TEMPLATES_PATH.relative_to(PACKAGE).as_posix(), "training/configs/fsdp.json"],
)
def test_the_wheel_ships_every_file_a_default_names(path: str) -> None:
    tomllib = pytest.importorskip("tomllib")  # Python >= 3.11
    globs = tomllib.loads(PYPROJECT.read_text())["tool"]["setuptools"]["package-data"]["rtgrasp_robot"]
    assert (PACKAGE / path).is_file()
    assert any(Path(path).match(glob) and Path(path).parent == Path(glob).parent for glob in globs), f"{path} is not in the package data"
