"""The ``mujoco`` world: physics decides whether a grasp lifts the object.

A Franka-sized hand (palm and two pads) is a mocap body moved along the TCP path of the executed
joint trajectories; its fingers are force-limited servos, and their contacts with the object,
and the object's with the table, are physical. Rendering is MuJoCo's, headless via EGL.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from franka_bridge.facts import FRANKA_HAND
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.errors import MissingExtraError
from rtgrasp_robot.geometry.transforms import make_transform, rot_z
from rtgrasp_robot.objects.object_set import part_label
from rtgrasp_robot.rgbd import Frame
from rtgrasp_robot.sim.mjcf import BOARD_TEXTURE, FINGER_TRAVEL_M, BoardPlacement, board_texture_png, build_mjcf, part_of_geom
from rtgrasp_robot.sim.mujoco_render import RgbdRenderer
from rtgrasp_robot.sim.world import HandWorld, WorldConfig

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig
    from rtgrasp_robot.objects.object_set import ObjectSpec, Placement

EVIDENCE_PERIOD_S = 0.01
SETTLED_SPEED_M_S = 0.002
FINGERS_STILL_M_S = 0.002
HAND_GEOMS = ("palm", "pad_left", "pad_right")


def load_mujoco() -> Any:
    """Import MuJoCo, rendering headless through EGL unless MUJOCO_GL says otherwise.

    Returns:
        The ``mujoco`` module (untyped: MuJoCo ships no stubs).

    Raises:
        MissingExtraError: MuJoCo is not installed (the ``sim`` extra).
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco
    except ImportError:
        raise MissingExtraError("mujoco", "sim") from None
    return mujoco


MAX_DEPTH_M = 3.0
"""Depth beyond this reads as invalid (0), like the Kinect's range [m]."""


def render_rgbd(renderer, data, camera: str) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
    """Colour and aligned z-depth from a MuJoCo camera, depth rounded to the millimetre as a
    depth sensor reports it, 0 where there is nothing within :data:`MAX_DEPTH_M`.

    Args:
        renderer: A ``mujoco.Renderer`` of the camera's resolution.
        data: The ``MjData`` to draw.
        camera: The camera's name.

    Returns:
        ``(colour (H, W, 3) uint8, depth (H, W) float32 [m])``.
    """
    renderer.disable_depth_rendering()
    renderer.update_scene(data, camera=camera)
    color = renderer.render().copy()
    renderer.enable_depth_rendering()
    renderer.update_scene(data, camera=camera)
    depth = renderer.render().astype(np.float32)
    renderer.disable_depth_rendering()
    return color, sensor_depth_m(depth)


def sensor_depth_m(depth_m: NDArray[np.float32]) -> NDArray[np.float32]:
    """A render's depth as a depth sensor reports it: to the millimetre, 0 beyond :data:`MAX_DEPTH_M`.

    Args:
        depth_m: Rendered z-depth (H, W) [m]; changed in place where invalid.
    """
    depth_m[(depth_m <= 0) | (depth_m > MAX_DEPTH_M)] = 0.0
    return np.round(depth_m * 1000.0).astype(np.float32) / 1000.0


def window_camera(crop: CropConfig, resolution_px: NDArray, sensorsize: NDArray, intrinsic: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """The MuJoCo camera parameters that image only ``crop`` of a camera's image.

    MuJoCo builds a camera's frustum from its sensor size and its intrinsics in length units
    (focal lengths, then the principal point's offsets), whatever the resolution. The window
    keeps the pixel pitch and focal lengths; its sensor is the crop's part of the full one, so
    the principal point's offsets change by how far the window's centre lies from the full
    sensor's. MuJoCo renders the x offset as the sensor centre's from the principal point and
    the y offset as the principal point's from the centre, y up (measured: the other x sign
    mirrors the window about the image centre), so the window moves them in opposite senses.

    Args:
        crop: The window in the full image [px].
        resolution_px: The camera's ``cam_resolution`` (width, height) [px].
        sensorsize: Its ``cam_sensorsize`` (width, height) [length].
        intrinsic: Its ``cam_intrinsic`` (fx, fy, principal x, principal y) [length].

    Returns:
        ``(cam_resolution, cam_sensorsize, cam_intrinsic)`` of the window.
    """
    width_px, height_px = float(resolution_px[0]), float(resolution_px[1])
    pitch_x, pitch_y = sensorsize[0] / width_px, sensorsize[1] / height_px
    # the window centre's offset from the full image's centre, x right and y down [px]
    right_px = crop.u0_px + (crop.width_px - 1) / 2 - (width_px - 1) / 2
    down_px = crop.v0_px + (crop.height_px - 1) / 2 - (height_px - 1) / 2
    return (
        np.array([crop.width_px, crop.height_px]),
        np.array([crop.width_px * pitch_x, crop.height_px * pitch_y]),
        np.array([intrinsic[0], intrinsic[1], intrinsic[2] + right_px * pitch_x, intrinsic[3] + down_px * pitch_y]),
    )


@contextmanager
def windowed_camera(model: Any, camera: int, crop: CropConfig | None) -> Iterator[None]:
    """Cut camera ``camera`` of ``model`` down to ``crop`` (:func:`window_camera`) for the block,
    then put its resolution, sensor and intrinsics back; ``None`` leaves the camera whole. Only
    rendering reads these fields, so a simulation may step the model meanwhile."""
    saved = (model.cam_resolution[camera].copy(), model.cam_sensorsize[camera].copy(), model.cam_intrinsic[camera].copy())
    if crop is not None:
        model.cam_resolution[camera], model.cam_sensorsize[camera], model.cam_intrinsic[camera] = window_camera(crop, *saved)
    try:
        yield
    finally:
        model.cam_resolution[camera], model.cam_sensorsize[camera], model.cam_intrinsic[camera] = saved


@WorldConfig.register("mujoco")
@dataclass(frozen=True, kw_only=True)
class MujocoWorldConfig(WorldConfig):
    """Physics with MuJoCo."""

    timestep_s: float = setting(0.002, help="physics step [s]", gt=0.0, le=0.01)
    settle_s: float = setting(0.4, help="time the object is left to settle before the capture [s]", ge=0.0, le=5.0)
    max_gripper_s: float = setting(1.5, help="longest a finger motion may take [s]", gt=0.0, le=10.0)

    def make(self, context: BuildContext) -> MujocoWorld:
        """Build the world at the workcell's table pose, seen by the calibrated camera."""
        origin = context.table_origin_m
        return MujocoWorld(make_transform(np.eye(3), origin), context.scene_calibration or context.calibration, self)


class MujocoWorld(HandWorld):
    """The MuJoCo workcell; one compiled model per object.

    Args:
        base_T_table: Table pose [m].
        calibration: The camera, placed and configured as calibrated.
        config: Physics settings.
    """

    name = "mujoco"

    def __init__(self, base_T_table: NDArray[np.float64], calibration: Calibration, config: MujocoWorldConfig) -> None:
        super().__init__(base_T_table)
        self.calibration = calibration
        self.config = config
        self._mj = load_mujoco()
        # MuJoCo ships no types: its objects are Any here. model and data are set by _load below.
        self._models: dict[tuple[ObjectSpec | None, BoardPlacement | None], Any] = {}
        self.model: Any = None
        self.data: Any = None
        self._renderer = RgbdRenderer(self._mj)
        self.board: BoardPlacement | None = None
        self._time_s = 0.0
        self._next_evidence_s = 0.0
        self._load(None)

    # ------------------------------------------------------------------ model
    def _load(self, obj: ObjectSpec | None) -> None:
        mj = self._mj
        key = (obj, self.board)  # the whole (frozen) description: two objects may share a name
        if key not in self._models:
            xml = build_mjcf(obj, self.base_T_table, self.calibration, timestep_s=self.config.timestep_s, board=self.board)
            assets = {BOARD_TEXTURE: board_texture_png(self.board.board)} if self.board is not None else None
            self._models[key] = mj.MjModel.from_xml_string(xml, assets)
        model = self._models[key]
        if model is not self.model:
            self.model = model
            self.data = mj.MjData(model)
        mj.mj_resetData(self.model, self.data)
        m = self.model
        self._geom = {name: mj.mj_name2id(m, mj.mjtObj.mjOBJ_GEOM, name) for name in HAND_GEOMS + ("table",)}
        self._hand_geoms = {self._geom[n] for n in HAND_GEOMS}
        self._table_geom = self._geom["table"]
        self._object_body = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "object") if obj else -1
        self._pads = {self._geom["pad_left"]: "pad_left", self._geom["pad_right"]: "pad_right"}
        self._part_of_geom: dict[int, str] = {}
        if obj is not None:
            for g in range(m.ngeom):
                index = part_of_geom(mj.mj_id2name(m, mj.mjtObj.mjOBJ_GEOM, g) or "")
                if index is not None:
                    self._part_of_geom[g] = part_label(obj, index)
        self._fingers = [m.jnt_qposadr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, n)] for n in ("finger_left", "finger_right")]
        self._finger_dofs = [m.jnt_dofadr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, n)] for n in ("finger_left", "finger_right")]

    def _set_hand(self, base_T_tcp: NDArray) -> None:
        quat = np.zeros(4)
        self._mj.mju_mat2Quat(quat, np.ascontiguousarray(base_T_tcp[:3, :3]).reshape(-1))
        self.data.mocap_pos[0] = base_T_tcp[:3, 3]
        self.data.mocap_quat[0] = quat

    def _pad_contacts(self) -> Iterator[tuple[str, str, float]]:
        """The contacts between a finger pad and the object now: (pad name, part label, depth [m])."""
        d = self.data
        for i in range(d.ncon):
            contact = d.contact[i]
            pad = self._pads.get(contact.geom1) or self._pads.get(contact.geom2)
            part = self._part_of_geom.get(contact.geom1) or self._part_of_geom.get(contact.geom2)
            if pad is not None and part is not None:
                yield pad, part, -float(contact.dist)

    def _observe_hand(self) -> None:
        hand = self.evidence.hand
        hand.observe_width(self.finger_width_m())
        for pad, part, depth in self._pad_contacts():
            if depth > hand.max_sink_m:
                hand.observe_sink(depth, f"{pad} on the {part} at t={self._time_s:.3f} s")

    def held_parts(self) -> tuple[str, ...] | None:
        """The object's parts a pad touches now, by name."""
        return tuple(sorted({part for _, part, _ in self._pad_contacts()}))

    def _step(self) -> None:
        self._mj.mj_step(self.model, self.data)
        self._time_s += self.model.opt.timestep
        if self._object_body >= 0:
            self._observe_hand()
        if self.evidence.collision is None:
            for i in range(self.data.ncon):
                contact = self.data.contact[i]
                pair = {contact.geom1, contact.geom2}
                if self._table_geom in pair and pair & self._hand_geoms:
                    other = (pair - {self._table_geom}).pop()
                    name = self._mj.mj_id2name(self.model, self._mj.mjtObj.mjOBJ_GEOM, other)
                    self.evidence.collision = f"{name}/table at t={self._time_s:.3f} s"
                    break
        if self._time_s >= self._next_evidence_s and (base_T_object := self.object_pose()) is not None:
            self.evidence.times_s.append(self._time_s)
            self.evidence.lift_m.append(float(self.data.xpos[self._object_body][2] - self.rest_z_m))
            self.evidence.base_T_object.append(base_T_object)
            self._next_evidence_s = self._time_s + EVIDENCE_PERIOD_S

    # ------------------------------------------------------------------ calibration board
    def show_board(self, placement: BoardPlacement | None, base_T_tcp: NDArray[np.float64]) -> None:
        """Show a calibration board (``None``: remove it), in an empty scene, with the hand at ``base_T_tcp``."""
        self.board = placement
        self._load(None)
        self._set_hand(base_T_tcp)
        hand = self.model.jnt_qposadr[self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_JOINT, "hand")]
        self.data.qpos[hand : hand + 3] = base_T_tcp[:3, 3]
        self.data.qpos[hand + 3 : hand + 7] = self.data.mocap_quat[0]
        self._mj.mj_forward(self.model, self.data)

    def board_in_base(self) -> NDArray[np.float64] | None:
        """Where the board is now, ``base_T_board`` [m] (ground truth), if one is shown."""
        if self.board is None:
            return None
        parent_T_board = np.array(self.board.parent_T_board)
        if not self.board.on_hand:
            return parent_T_board
        base_T_tcp = np.eye(4)
        base_T_tcp[:3, 3] = self.data.mocap_pos[0]
        rotation = np.zeros(9)
        self._mj.mju_quat2Mat(rotation, self.data.mocap_quat[0])
        base_T_tcp[:3, :3] = rotation.reshape(3, 3)
        return base_T_tcp @ parent_T_board

    # ------------------------------------------------------------------ World
    @property
    def sample_period_s(self) -> float:
        """The physics step: the period at which :meth:`follow` wants poses [s]."""
        return float(self.model.opt.timestep)

    def place(self, obj: ObjectSpec, placement: Placement, base_T_tcp: NDArray[np.float64], width_m: float) -> None:
        """Rebuild the scene with ``obj`` just above its placement and let it settle (no board)."""
        self.board = None
        self._load(obj)
        d = self.data
        table_T_object = make_transform(rot_z(placement.yaw), [placement.x, placement.y, 0.0005])
        base_T_object = self.base_T_table @ table_T_object
        quat = np.zeros(4)
        self._mj.mju_mat2Quat(quat, np.ascontiguousarray(base_T_object[:3, :3]).reshape(-1))
        adr = self.model.jnt_qposadr[self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_JOINT, "object")]
        d.qpos[adr : adr + 3] = base_T_object[:3, 3]
        d.qpos[adr + 3 : adr + 7] = quat
        half = min(width_m / 2, FINGER_TRAVEL_M)
        d.qpos[self._fingers[0]] = d.qpos[self._fingers[1]] = half
        d.ctrl[:] = half
        self._set_hand(base_T_tcp)
        hand = self.model.jnt_qposadr[self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_JOINT, "hand")]
        d.qpos[hand : hand + 3] = base_T_tcp[:3, 3]
        d.qpos[hand + 3 : hand + 7] = d.mocap_quat[0]
        self._mj.mj_forward(self.model, d)
        self.rest_z_m = float(d.xpos[self._object_body][2])
        dof = self.model.jnt_dofadr[self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_JOINT, "object")]
        steps = int(round(self.config.settle_s / self.model.opt.timestep))
        for step in range(steps):
            self._mj.mj_step(self.model, d)
            if step > 20 and np.linalg.norm(d.qvel[dof : dof + 3]) < SETTLED_SPEED_M_S:
                break
        self.rest_z_m = float(d.xpos[self._object_body][2])
        self.start_evidence()
        self._next_evidence_s = -np.inf

    def follow(self, times_s: NDArray[np.float64], base_T_tcp: NDArray[np.float64]) -> None:
        """One physics step per pose; pass poses at :attr:`sample_period_s`."""
        for t, pose in zip(times_s, base_T_tcp):
            self._time_s = float(t)
            self._set_hand(pose)
            self._step()

    def _move_fingers(self, target_half_m: float, force_n: float) -> float:
        m, d = self.model, self.data
        m.actuator_forcerange[:, 0] = -force_n
        m.actuator_forcerange[:, 1] = force_n
        d.ctrl[:] = target_half_m
        steps_max = int(round(self.config.max_gripper_s / m.opt.timestep))
        still = 0
        for step in range(steps_max):
            self._step()
            speed = max(abs(d.qvel[j]) for j in self._finger_dofs)
            reached = all(abs(d.qpos[j] - target_half_m) < 2e-4 for j in self._fingers)
            still = still + 1 if (speed < FINGERS_STILL_M_S and step > 10) else 0
            if reached or still * m.opt.timestep > 0.05:
                return (step + 1) * m.opt.timestep
        return steps_max * m.opt.timestep

    def close_fingers(self, force_n: float, speed_m_s: float, time_s: float) -> tuple[float, float]:
        """Close with ``force_n`` per finger until they stop."""
        self._time_s = time_s
        duration = self._move_fingers(0.0, force_n)
        return self.finger_width_m(), duration

    def open_fingers(self, width_m: float, speed_m_s: float, time_s: float) -> float:
        """Open to ``width_m``; a held object falls."""
        self._time_s = time_s
        return self._move_fingers(min(width_m / 2, FINGER_TRAVEL_M), FRANKA_HAND.continuous_force_n)

    def wait(self, duration_s: float, time_s: float) -> None:
        """Step physics with the hand where it is."""
        self._time_s = time_s
        for _ in range(int(round(duration_s / self.model.opt.timestep))):
            self._step()

    def finger_width_m(self) -> float:
        return float(self.data.qpos[self._fingers[0]] + self.data.qpos[self._fingers[1]])

    def object_pose(self) -> NDArray[np.float64] | None:
        if self._object_body < 0:
            return None
        pose = np.eye(4)
        pose[:3, :3] = self.data.xmat[self._object_body].reshape(3, 3)
        pose[:3, 3] = self.data.xpos[self._object_body]
        return pose

    def render(self, calibration: Calibration) -> Frame:
        """Render colour and z-depth from the model's calibrated camera."""
        if calibration is not self.calibration:
            raise ValueError("the MuJoCo world renders the calibration it was built with")
        if self.board is not None:
            self._mj.mj_kinematics(self.model, self.data)  # the board sits on the mocap target: draw it where it was last sent
        k = self.calibration.intrinsics
        color, depth = self._renderer.render(self.model, self.data, "kinect", k.width_px, k.height_px)
        return Frame(color_rgb=color, depth_m=sensor_depth_m(depth), timestamp_s=self._time_s)

    def render_window(self, calibration: Calibration, crop: CropConfig) -> Frame:
        """Render only the crop's pixels: the camera's sensor cut down to the window (the same
        pixel pitch and focal length, the principal point moved), at the window's resolution,
        so the pixels are the full frame's there for a fraction of the time."""
        if calibration is not self.calibration:
            raise ValueError("the MuJoCo world renders the calibration it was built with")
        if self.board is not None:
            self._mj.mj_kinematics(self.model, self.data)
        camera = self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_CAMERA, "kinect")
        with windowed_camera(self.model, camera, crop):
            color, depth = self._renderer.render(self.model, self.data, "kinect", crop.width_px, crop.height_px)
        return Frame(color_rgb=color, depth_m=sensor_depth_m(depth), timestamp_s=self._time_s)

    def close(self) -> None:
        """Free the GL resources of rendering (a later render makes them again)."""
        self._renderer.close()
