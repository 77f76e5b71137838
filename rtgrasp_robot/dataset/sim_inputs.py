"""The simulated workcell that ``dataset sim`` renders in: its calibration, crop, table and the
hand's home pose, read as ``run`` reads them for the built-in workcell."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rtgrasp_robot.config.builtin import HOUSEHOLD_OBJECTS, builtin_file
from rtgrasp_robot.dataset.sim_cornell import SimInputs
from rtgrasp_robot.dataset.sim_render import image_window
from rtgrasp_robot.geometry.calibration_file import load_calibration
from rtgrasp_robot.geometry.transforms import make_transform
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.workcell.build import workcell_crop
from rtgrasp_robot.workcell.schema import WorkcellConfig

HOUSEHOLD = builtin_file(HOUSEHOLD_OBJECTS)


def workcell_inputs(held_out: Path | None = None, config: WorkcellConfig | None = None) -> tuple[SimInputs, dict[str, str]]:
    """The built-in simulated workcell (or ``config``), and the objects to keep out.

    Args:
        held_out: The object file whose objects the data must not contain (default ``household.yaml``).
        config: The workcell (default: the built-in one).

    Returns:
        The inputs, and the files they came from (name to path) for the manifest.

    Raises:
        ConfigError: A missing or malformed calibration or object file.
    """
    from rtgrasp_robot.robot.model import load_robot

    config = config or WorkcellConfig()
    truth = config.camera.scene_calibration() or config.camera.calibration
    calibration = load_calibration(config.resolve(truth), "<defaults>")
    crop = workcell_crop(config, calibration)
    held_out_path = Path(held_out) if held_out is not None else HOUSEHOLD
    objects = load_objects(held_out_path)
    base_T_tcp = load_robot(config.robot.model).fk(np.asarray(config.robot.home_q_rad))
    inputs = SimInputs(
        window=image_window(calibration, crop),
        crop=crop,
        base_T_table=make_transform(np.eye(3), config.table.origin_m),
        base_T_tcp=base_T_tcp,
        held_out=objects.objects,
        calibration=calibration,
    )
    return inputs, {"calibration": str(calibration.path), "held_out": str(held_out_path)}
