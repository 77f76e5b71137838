"""Building a workcell: its calibration, robot model, world, camera, driver and predictor, in that order."""

from __future__ import annotations

from collections.abc import Sequence

from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig, check_crop_fits, load_calibration
from rtgrasp_robot.objects.object_set import ObjectSpec
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.stops import checkpoint
from rtgrasp_robot.workcell.build_context import build_context
from rtgrasp_robot.workcell.cell import Workcell
from rtgrasp_robot.workcell.schema import WorkcellConfig


def build_workcell(config: WorkcellConfig, source: str, objects: Sequence[ObjectSpec] = (), *, with_predictor: bool = True) -> Workcell:
    """Load the calibration and robot model, and build the world, camera, driver and predictor.

    A stop request (:mod:`rtgrasp_robot.stops`) is raised between the steps, so a slow
    backend (a model loading) is not waited for.

    Args:
        config: The workcell.
        source: Where it came from, for error messages.
        objects: The objects the session will place.
        with_predictor: Build the predictor too (a model loads); calibration needs none.

    Raises:
        ConfigError: The calibration is missing or malformed, or the crop leaves the image.
    """
    calibration = load_calibration(config.resolve(config.camera.calibration), source)
    checkpoint()
    crop = workcell_crop(config, calibration, source)
    truth = config.camera.scene_calibration()
    scene = load_calibration(config.resolve(truth), source, "camera.truth") if truth else None
    robot = load_robot(config.robot.model)
    checkpoint()
    world = config.driver.make_world(build_context(config, calibration, robot, scene_calibration=scene, objects=objects, crop=crop))
    checkpoint()
    context = build_context(config, calibration, robot, world=world, scene_calibration=scene, objects=objects, crop=crop)
    camera = config.camera.make(context)
    checkpoint()
    driver = config.driver.make(context)
    checkpoint()
    predictor = config.predictor.make(context) if with_predictor else None
    checkpoint()
    return Workcell(
        config=config, calibration=calibration, crop=crop, robot=robot, world=world, camera=camera, driver=driver, predictor=predictor
    )


def workcell_crop(config: WorkcellConfig, calibration: Calibration, source: str = "<defaults>") -> CropConfig:
    """The crop ``run`` cuts: the calibration's, unless the workcell says to use its own
    (``camera.crop_source``) or the calibration has none.

    Args:
        config: The workcell.
        calibration: The camera calibration it names.
        source: Where the workcell came from, for the error message.

    Raises:
        ConfigError: The crop leaves the image.
    """
    if config.camera.crop_source == "calibration" and calibration.crop is not None:
        check_crop_fits(calibration.intrinsics, calibration.crop, str(calibration.path), "crop")
        return calibration.crop
    check_crop_fits(calibration.intrinsics, config.camera.crop, source)
    return config.camera.crop
