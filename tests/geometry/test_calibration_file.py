"""Calibration files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
from rtgrasp_robot.errors import ConfigError, MissingFileError
from rtgrasp_robot.geometry.calibration_file import load_calibration

MOCK = builtin_file(BUILTIN_CALIBRATION)


def test_the_sim_calibration_loads() -> None:
    cal = load_calibration(MOCK)
    assert cal.intrinsics.width_px == 1280 and cal.intrinsics.height_px == 720
    R = cal.base_T_camera[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-8)
    assert cal.base_T_camera[2, 3] > 0.5
    assert R[2, 2] < -0.9, "the camera looks down at the table"


def test_a_missing_file_says_how_to_make_one(tmp_path: Path) -> None:
    with pytest.raises(MissingFileError) as info:
        load_calibration(tmp_path / "lab.yaml", source="cell.yaml")
    assert "calibration/README.md" in str(info.value)
    assert info.value.key == "camera.calibration"


def test_a_non_rotation_is_refused(tmp_path: Path) -> None:
    doc = yaml.safe_load(MOCK.read_text())
    doc["base_T_camera"][0][0] = 2.0
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError, match="not a rotation"):
        load_calibration(path)
