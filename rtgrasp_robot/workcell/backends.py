"""Every backend, registered: importing this module fills the registries that ``type`` keys name.

The command line and the tests import it (the composition root); nothing below them does, so the
configuration and the base contracts name no backend. A new backend adds its config's module here.
Each config module is light: an implementation and its heavy dependencies load on ``make``.
"""

from rtgrasp_robot.cameras.femto import config_femto  # noqa: F401 - imported to register its backends
from rtgrasp_robot.cameras.files import config_files  # noqa: F401 - imported to register its backends
from rtgrasp_robot.cameras.k4a import config_k4a  # noqa: F401 - imported to register its backends
from rtgrasp_robot.cameras.sim import config_sim  # noqa: F401 - imported to register its backends
from rtgrasp_robot.drivers.bridge import config_bridge  # noqa: F401 - imported to register its backends
from rtgrasp_robot.drivers.mock import config_mock  # noqa: F401 - imported to register its backends
from rtgrasp_robot.predictors.geometric import config_geometric  # noqa: F401 - imported to register its backends
from rtgrasp_robot.predictors.grconvnet import config_grconvnet  # noqa: F401 - imported to register its backends
from rtgrasp_robot.predictors.rtgrasp import config_rtgrasp  # noqa: F401 - imported to register its backends
from rtgrasp_robot.predictors.rtgrasp_server import config_server  # noqa: F401 - imported to register its backends
from rtgrasp_robot.sim import kinematic, mujoco_world  # noqa: F401 - imported to register its backends
from rtgrasp_robot.sim.physics import config_physics  # noqa: F401 - imported to register its backends
