"""Rendering ``dataset sim``'s images: the workcell's MuJoCo scene through the session's camera.

The scene is the one ``run`` captures from (:func:`~rtgrasp_robot.sim.mjcf.build_mjcf`: the table,
the object, the Franka-sized hand waiting at its home pose with its fingers open, the light), seen
from the calibrated pose with the calibrated intrinsics. Only a 640x480 window of the 1280x720
frame is rendered, with the same focal length and the principal point shifted: the window is
centred on the centre of the workcell's crop, so that ``dataset build``'s un-augmented centre crop
is exactly the crop ``run`` gives the model.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.dataset.cornell import IMAGE_HEIGHT_PX, IMAGE_WIDTH_PX
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig
from rtgrasp_robot.geometry.transforms import make_transform, rot_z
from rtgrasp_robot.objects.object_set import ObjectSpec, Placement
from rtgrasp_robot.rgbd import Frame
from rtgrasp_robot.sim.mjcf import FINGER_TRAVEL_M, build_mjcf
from rtgrasp_robot.sim.mujoco_world import load_mujoco, render_rgbd


@dataclass(frozen=True)
class Window:
    """The 640x480 window of the camera's frame that a dataset image shows.

    Attributes:
        u0_px: Its left column in the frame [px].
        v0_px: Its top row in the frame [px].
        calibration: The calibration of the window itself (principal point shifted).
    """

    u0_px: int
    v0_px: int
    calibration: Calibration

    def crop_in_window(self, crop: CropConfig) -> tuple[int, int]:
        """Where the workcell's crop starts in the window (column, row) [px]."""
        return crop.u0_px - self.u0_px, crop.v0_px - self.v0_px


def image_window(calibration: Calibration, crop: CropConfig) -> Window:
    """The 640x480 window centred on the workcell crop's centre.

    Raises:
        ConfigError: The window would leave the frame (a crop too near its border).
    """
    k = calibration.intrinsics
    u0 = crop.u0_px + crop.width_px // 2 - IMAGE_WIDTH_PX // 2
    v0 = crop.v0_px + crop.height_px // 2 - IMAGE_HEIGHT_PX // 2
    if u0 < 0 or v0 < 0 or u0 + IMAGE_WIDTH_PX > k.width_px or v0 + IMAGE_HEIGHT_PX > k.height_px:
        raise ConfigError(
            str(calibration.path),
            "crop",
            f"a {IMAGE_WIDTH_PX}x{IMAGE_HEIGHT_PX} image centred on the crop would start at ({u0}, {v0}) and leave the "
            f"{k.width_px}x{k.height_px} frame; move the crop towards the frame's centre",
        )
    cut = k.cropped(u0, v0, IMAGE_WIDTH_PX, IMAGE_HEIGHT_PX)
    return Window(u0, v0, dataclasses.replace(calibration, intrinsics=cut, crop=None))


def table_depth_m(calibration: Calibration, table_z_m: float) -> NDArray[np.float64]:
    """The z-depth of the empty table at every pixel of the calibration's image [m]."""
    k = calibration.intrinsics
    u, v = np.meshgrid(np.arange(k.width_px, dtype=float), np.arange(k.height_px, dtype=float))
    rays = np.stack([(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, np.ones_like(u)], axis=-1)
    base_rays = rays @ calibration.base_T_camera[:3, :3].T
    origin_z = calibration.base_T_camera[2, 3]
    with np.errstate(divide="ignore"):
        return (table_z_m - origin_z) / base_rays[..., 2]


class SceneRenderer:
    """One object at a time on the workcell's table, rendered through a calibration.

    Args:
        calibration: The camera (a :class:`Window`'s, to render only the window).
        base_T_table: The table's pose [m].
        base_T_tcp: Where the hand waits, as in a session before the capture [m].
        finger_width_m: How far its fingers are open [m].
    """

    def __init__(
        self,
        calibration: Calibration,
        base_T_table: NDArray[np.float64],
        base_T_tcp: NDArray[np.float64],
        finger_width_m: float = 2 * FINGER_TRAVEL_M,
    ) -> None:
        self.calibration = calibration
        self.base_T_table = np.asarray(base_T_table, dtype=float)
        self.base_T_tcp = np.asarray(base_T_tcp, dtype=float)
        self.finger_width_m = finger_width_m
        self._mj = load_mujoco()
        # MuJoCo's model, data and renderer (untyped), made by load()
        self._model: Any = None
        self._data: Any = None
        self._renderer: Any = None

    def load(self, spec: ObjectSpec, table_rgba: tuple[float, float, float, float] = (0.74, 0.64, 0.50, 1.0)) -> None:
        """Build the scene for ``spec`` (once per object; its images reuse it)."""
        mj = self._mj
        self.close()
        xml = build_mjcf(spec, self.base_T_table, self.calibration, table_rgba=table_rgba)
        self._model = mj.MjModel.from_xml_string(xml)
        self._data = mj.MjData(self._model)
        k = self.calibration.intrinsics
        self._renderer = mj.Renderer(self._model, k.height_px, k.width_px)

    def _joint_qpos(self, name: str) -> int:
        mj = self._mj
        return int(self._model.jnt_qposadr[mj.mj_name2id(self._model, mj.mjtObj.mjOBJ_JOINT, name)])

    def render(self, placement: Placement) -> tuple[Frame, NDArray[np.float64]]:
        """The loaded object standing at ``placement``, as the camera sees it.

        Returns:
            The clean frame, and ``base_T_object`` [m].
        """
        if self._model is None:
            raise RuntimeError("load an object before rendering")
        mj, d = self._mj, self._data
        base_T_object = self.base_T_table @ make_transform(rot_z(placement.yaw), [placement.x, placement.y, 0.0])
        for joint, pose in (("object", base_T_object), ("hand", self.base_T_tcp)):
            adr = self._joint_qpos(joint)
            quat = np.zeros(4)
            mj.mju_mat2Quat(quat, np.ascontiguousarray(pose[:3, :3]).reshape(-1))
            d.qpos[adr : adr + 3] = pose[:3, 3]
            d.qpos[adr + 3 : adr + 7] = quat
        d.mocap_pos[0] = self.base_T_tcp[:3, 3]
        d.mocap_quat[0] = d.qpos[self._joint_qpos("hand") + 3 : self._joint_qpos("hand") + 7]
        half = min(self.finger_width_m / 2, FINGER_TRAVEL_M)
        d.qpos[self._joint_qpos("finger_left")] = d.qpos[self._joint_qpos("finger_right")] = half
        mj.mj_forward(self._model, d)
        color, depth = render_rgbd(self._renderer, d, "kinect")
        return Frame(color_rgb=color, depth_m=depth), base_T_object

    def close(self) -> None:
        """Free the renderer."""
        if self._renderer is not None:
            self._renderer.close()
        self._model = self._data = self._renderer = None
