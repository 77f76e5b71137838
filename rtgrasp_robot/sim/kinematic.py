"""The ``kinematic`` world: exact primitive geometry, ray-cast images, a geometric finger check.

No physics: an object the fingers close on moves rigidly with the hand until they open.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from franka_bridge.facts import FRANKA_HAND
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.geometry.transforms import invert, make_transform, transform_points
from rtgrasp_robot.objects import TableScene
from rtgrasp_robot.rgbd import Frame
from rtgrasp_robot.sim.world import HandWorld, WorldConfig

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.geometry.calibration_file import Calibration
    from rtgrasp_robot.objects.object_set import ObjectSpec, Placement

EVIDENCE_PERIOD_S = 0.01


@WorldConfig.register("kinematic")
@dataclass(frozen=True, kw_only=True)
class KinematicWorldConfig(WorldConfig):
    """Exact geometry without physics."""

    max_depth_m: float = setting(3.0, help="farthest valid depth [m]", gt=0.0, le=10.0)

    def make(self, context: BuildContext) -> KinematicWorld:
        """Build the world at the workcell's table pose."""
        origin = context.table_origin_m
        return KinematicWorld(make_transform(np.eye(3), origin), max_depth_m=self.max_depth_m)


class KinematicWorld(HandWorld):
    """A :class:`TableScene` with a hand that closes on exact geometry.

    Args:
        base_T_table: Table pose [m].
        max_depth_m: Depth beyond this is invalid [m].
    """

    name = "kinematic"

    def __init__(self, base_T_table: NDArray[np.float64], *, max_depth_m: float = 3.0) -> None:
        super().__init__(base_T_table)
        self.scene = TableScene(self.base_T_table)
        self.max_depth_m = max_depth_m
        self._tcp = np.eye(4)
        self._width_m = FRANKA_HAND.max_width_m
        self._tcp_T_object: NDArray[np.float64] | None = None
        self._base_T_object: NDArray[np.float64] | None = None
        self._rays: dict[int, tuple[NDArray, NDArray, NDArray, tuple[NDArray, NDArray]]] = {}
        self.last_grasp_note = ""

    def place(self, obj: ObjectSpec, placement: Placement, base_T_tcp: NDArray[np.float64], width_m: float) -> None:
        """Put the object down; it rests exactly, no settling needed."""
        self.scene.place(obj, placement)
        self._base_T_object = self.base_T_table @ make_transform(np.eye(3), [placement.x, placement.y, 0.0])
        self.rest_z_m = float(self._base_T_object[2, 3])
        self._tcp_T_object = None
        self._tcp = np.asarray(base_T_tcp, dtype=float)
        self._width_m = width_m

    def follow(self, times_s: NDArray[np.float64], base_T_tcp: NDArray[np.float64]) -> None:
        """Jump to the last pose, carrying a held object; record its lift every 10 ms."""
        if not len(times_s):
            return
        if self._tcp_T_object is not None:
            stride = max(
                1, int(round(EVIDENCE_PERIOD_S / max(np.median(np.diff(times_s)) if len(times_s) > 1 else EVIDENCE_PERIOD_S, 1e-6)))
            )
            for t, pose in zip(times_s[::stride], base_T_tcp[::stride]):
                self.evidence.times_s.append(float(t))
                self.evidence.lift_m.append(float((pose @ self._tcp_T_object)[2, 3] - self.rest_z_m))
                self.evidence.base_T_object.append(pose @ self._tcp_T_object)
        self._tcp = np.asarray(base_T_tcp[-1], dtype=float)

    def close_fingers(self, force_n: float, speed_m_s: float, time_s: float) -> tuple[float, float]:
        """Close on whatever lies between the pads; an object wider than the opening is pushed aside."""
        span = self.scene.finger_span_m(self._tcp, self._width_m)
        half = self._width_m / 2
        if span is None or self._base_T_object is None:
            final, self.last_grasp_note = 0.0, "the fingers closed on nothing"
        elif span[0] <= -half + 1e-6 or span[1] >= half - 1e-6:
            final, self.last_grasp_note = 0.0, "the object is wider than the open fingers; they pushed it aside"
        else:
            final = span[1] - span[0]
            self.last_grasp_note = f"the fingers closed on the object at {final * 1000:.1f} mm"
            self._tcp_T_object = invert(self._tcp) @ self._base_T_object
            self.scene.held = True
        duration = abs(self._width_m - final) / speed_m_s
        self._width_m = final
        return final, duration

    def open_fingers(self, width_m: float, speed_m_s: float, time_s: float) -> float:
        """Open; a held object drops out of the scene."""
        duration = abs(width_m - self._width_m) / speed_m_s
        self._width_m = width_m
        if self._tcp_T_object is not None:
            self._tcp_T_object = None
            self._base_T_object = None
            self.scene.clear()
        return duration

    def wait(self, duration_s: float, time_s: float) -> None:
        """Time passes; a held object stays where it is."""
        if self._tcp_T_object is not None:
            pose = self._tcp @ self._tcp_T_object
            lift = float(pose[2, 3] - self.rest_z_m)
            self.evidence.times_s += [time_s, time_s + duration_s]
            self.evidence.lift_m += [lift, lift]
            self.evidence.base_T_object += [pose, pose.copy()]

    def object_pose(self) -> NDArray[np.float64] | None:
        if self._tcp_T_object is not None:
            return self._tcp @ self._tcp_T_object
        return None if self._base_T_object is None else self._base_T_object.copy()

    def finger_width_m(self) -> float:
        return self._width_m

    def _camera_rays(self, calibration: Calibration) -> tuple[NDArray, NDArray, NDArray, tuple[NDArray, NDArray]]:
        key = id(calibration)
        if key not in self._rays:
            k = calibration.intrinsics
            u, v = np.meshgrid(np.arange(k.width_px, dtype=float), np.arange(k.height_px, dtype=float))
            # Rays through pixel centres with unit z in the camera frame: the hit parameter t *is*
            # the z-depth a Kinect reports.
            dirs_camera = np.stack([(u.ravel() - k.cx_px) / k.fx_px, (v.ravel() - k.cy_px) / k.fy_px, np.ones(u.size)], axis=1)
            dirs = dirs_camera @ calibration.base_T_camera[:3, :3].T
            origin = calibration.base_T_camera[:3, 3].copy()
            t, rgb = self.scene.render(origin, dirs, table_only=True)
            depth, color = self._encode(t, rgb)
            background = (depth.reshape(k.height_px, k.width_px), color.reshape(k.height_px, k.width_px, 3))
            self._rays[key] = (origin, dirs, invert(calibration.base_T_camera), background)
        return self._rays[key]

    def _encode(self, t: NDArray, rgb: NDArray) -> tuple[NDArray, NDArray]:
        depth_m = np.where(np.isfinite(t) & (t <= self.max_depth_m), np.round(t * 1000.0) / 1000.0, 0.0)
        return depth_m.astype(np.float32), np.round(rgb * 255.0).astype(np.uint8)

    def _object_window(self, calibration: Calibration, camera_T_base: NDArray) -> tuple[slice, slice] | None:
        """Pixel rows and columns that can see the object: its bounding boxes, projected."""
        corners = self.scene.bounding_corners_base()
        if not len(corners):
            return None
        k = calibration.intrinsics
        camera = transform_points(camera_T_base, corners)
        if np.any(camera[:, 2] <= 1e-3):
            return slice(0, k.height_px), slice(0, k.width_px)
        u = k.fx_px * camera[:, 0] / camera[:, 2] + k.cx_px
        v = k.fy_px * camera[:, 1] / camera[:, 2] + k.cy_px
        u0, u1 = int(np.clip(np.floor(u.min()) - 2, 0, k.width_px)), int(np.clip(np.ceil(u.max()) + 3, 0, k.width_px))
        v0, v1 = int(np.clip(np.floor(v.min()) - 2, 0, k.height_px)), int(np.clip(np.ceil(v.max()) + 3, 0, k.height_px))
        if u0 >= u1 or v0 >= v1:
            return None
        return slice(v0, v1), slice(u0, u1)

    def render(self, calibration: Calibration) -> Frame:
        """Ray-cast the scene; the empty table is cast once, the object's projected box each time."""
        k = calibration.intrinsics
        origin, dirs_all, camera_T_base, background = self._camera_rays(calibration)
        depth_m, color_rgb = background[0].copy(), background[1].copy()
        window = self._object_window(calibration, camera_T_base)
        if window is not None:
            rows, cols = window
            dirs = dirs_all.reshape(k.height_px, k.width_px, 3)[rows, cols].reshape(-1, 3)
            depth, color = self._encode(*self.scene.render(origin, dirs))
            shape = (rows.stop - rows.start, cols.stop - cols.start)
            depth_m[rows, cols] = depth.reshape(shape)
            color_rgb[rows, cols] = color.reshape(*shape, 3)
        return Frame(color_rgb=color_rgb, depth_m=depth_m, timestamp_s=time.monotonic())

    def render_full(self, calibration: Calibration) -> Frame:
        """Ray-cast every pixel (the reference the windowed :meth:`render` must equal)."""
        k = calibration.intrinsics
        origin, dirs, _, _ = self._camera_rays(calibration)
        depth, color = self._encode(*self.scene.render(origin, dirs))
        return Frame(color_rgb=color.reshape(k.height_px, k.width_px, 3), depth_m=depth.reshape(k.height_px, k.width_px))
