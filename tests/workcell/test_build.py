"""Building a workcell: the crop it cuts, and the parts it builds from its configuration."""

from __future__ import annotations

import dataclasses

import pytest

from rtgrasp_robot.config.shipped_models import DEFAULT_MODEL_ID, resolve_model, workcell_model_folder
from rtgrasp_robot.errors import ConfigError, ModelLoadError, PredictionError
from rtgrasp_robot.geometry.calibration_file import CropConfig, load_calibration
from rtgrasp_robot.workcell.build import build_workcell, workcell_crop
from rtgrasp_robot.workcell.schema import load_workcell

OWN_CROP = CropConfig(u0_px=100, v0_px=120, width_px=300, height_px=280)


@pytest.fixture(scope="module")
def calibration():
    config = load_workcell({}, "<test>")
    return load_calibration(config.resolve(config.camera.calibration), "<test>")


def test_the_calibrations_crop_is_cut_unless_the_workcell_says_to_use_its_own(calibration) -> None:
    config = load_workcell({}, "<test>")
    assert config.camera.crop_source == "calibration" and config.camera.crop != OWN_CROP
    with_crop = dataclasses.replace(calibration, crop=OWN_CROP)
    assert workcell_crop(config, with_crop) == OWN_CROP
    own = load_workcell({"camera": {"crop_source": "workcell"}}, "<test>")
    assert workcell_crop(own, with_crop) == own.camera.crop
    assert workcell_crop(config, dataclasses.replace(calibration, crop=None)) == config.camera.crop, "a calibration without a crop"


def test_a_calibrations_crop_that_leaves_the_image_names_the_calibration_file(calibration) -> None:
    config = load_workcell({}, "<test>")
    width_px = calibration.intrinsics.width_px
    outside = CropConfig(u0_px=width_px - 100, v0_px=0, width_px=200, height_px=200)
    with pytest.raises(ConfigError) as raised:
        workcell_crop(config, dataclasses.replace(calibration, crop=outside))
    assert str(calibration.path) in str(raised.value)


def test_the_built_workcell_cuts_the_chosen_crop_and_builds_what_its_configuration_names() -> None:
    config = load_workcell({"driver": {"world": {"type": "kinematic"}}, "camera": {"crop_source": "workcell"}}, "<test>")
    cell = build_workcell(config, "<test>")
    assert cell.crop == config.camera.crop
    assert (cell.driver.name, cell.require_predictor().name, cell.world.name) == ("mock", "rtgrasp", "kinematic")
    assert cell.require_predictor().vlm.path == resolve_model(DEFAULT_MODEL_ID), "the built-in predictor is the shipped reasoning model"


def test_a_workcell_built_without_its_predictor_loads_no_model() -> None:
    config = load_workcell({"driver": {"world": {"type": "kinematic"}}, "predictor": {"model": "/no/such/model"}}, "<test>")
    cell = build_workcell(config, "<test>", with_predictor=False)
    assert cell.predictor is None and cell.camera is not None
    with pytest.raises(PredictionError, match="without its predictor"):
        cell.require_predictor()
    with pytest.raises(ModelLoadError, match="/no/such/model"):
        build_workcell(config, "<test>")


def test_a_workcell_model_is_a_folder_where_one_exists_else_a_shipped_models_id(tmp_path) -> None:
    (tmp_path / DEFAULT_MODEL_ID).mkdir()
    assert workcell_model_folder(DEFAULT_MODEL_ID, lambda text: tmp_path / text) == tmp_path / DEFAULT_MODEL_ID
    assert workcell_model_folder(DEFAULT_MODEL_ID, lambda text: tmp_path / "elsewhere" / text) == resolve_model(DEFAULT_MODEL_ID)
    assert workcell_model_folder("mine", lambda text: tmp_path / text) == tmp_path / "mine", "left for the loader to report"
