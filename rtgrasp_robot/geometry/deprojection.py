"""From a grasp in the crop, p = {x, y, theta}, to a top-down TCP pose in the base frame.

Pixel convention: ``u = x * crop_width`` and ``v = y * crop_height`` in the crop, with pixel
centres at whole numbers (OpenCV's convention). theta is the angle of the closing axis from the
crop's +u axis, counter-clockwise on screen (towards -v).

The chain is: (x, y) -> crop pixel -> robust depth -> camera point (intrinsics) -> base point
(``base_T_camera``); theta -> a second pixel along the closing axis -> its ray meets the
horizontal plane through the grasp point -> the closing axis' yaw in the base frame.

The TCP's height comes from the highest surface the camera sees between the open fingers, along
the closing axis, not from the grasp point alone: a grasp just inside a bowl's rim points at the
bowl's floor, but the hand must close on the rim. Anything else the axis crosses within the
opening (a neighbouring object) raises the TCP as well, as it would stop the hand coming down.

Where the settings allow it, the grasp centre then slides along the closing axis to the middle of
what the open fingers would close on: a cup 74 mm wide, grasped 6 mm off its centre, would put
a finger on its rim. It slides only when that section is seen whole, fits between the open
fingers with their clearance, lies within the allowed shift, and nothing else would then come
between the fingers; otherwise the grasp stays where it was predicted.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import NoDepthError
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.geometry.transforms import invert, make_transform, top_down_rotation, transform_points

AXIS_PROBE_PX = 20.0
CLOSING_SAMPLES = 41
"""Points along the closing axis at which the surface between the fingers is read (2 mm apart over
the hand's 80 mm opening); ``dataset sim``'s labeller samples the same points."""
OBJECT_MIN_HEIGHT_M = 0.006
"""Points this far above the table belong to objects [m]."""
CENTRING_STEP_M = 0.001
"""Spacing of the closing axis's points read to centre the grasp [m]."""
CENTRING_MARGIN_M = 0.03
"""How far past the opening and the allowed shift the axis is read [m], to find the free table
beyond the table a tall object hides."""
CENTRING_BAND_M = 0.005
"""Half-width of the band around the closing axis whose points are read to centre the grasp [m]."""
CENTRING_MIN_POINTS = 2
"""Points above the table that make a stretch of the axis an object's (one may be a stray pixel)."""


@dataclass(frozen=True)
class GraspTarget:
    """A top-down grasp in the base frame.

    Attributes:
        base_T_grasp: TCP pose at which the fingers close (z axis pointing down) [m].
        surface_point_base_m: The deprojected point on the object's top surface [m].
        yaw_rad: Yaw of the closing axis in the base frame [rad]; the gripper is symmetric
            under yaw + pi, and the planner picks whichever suits the arm.
        depth_m: The robust depth at the grasp centre [m].
        u_px: The predicted grasp centre's column in the crop [px], before any centring.
        v_px: Its row in the crop [px].
        closing_top_z_m: Height of the highest surface seen between the open fingers along the
            closing axis, base frame [m]; the TCP's height follows from it. ``None``: not read.
        centring_shift_m: How far the TCP slid along the closing axis (towards ``yaw_rad``) from
            the predicted grasp point, to centre the fingers on what they close on [m].
    """

    base_T_grasp: NDArray[np.float64]
    surface_point_base_m: NDArray[np.float64]
    yaw_rad: float
    depth_m: float
    u_px: float
    v_px: float
    closing_top_z_m: float | None = None
    centring_shift_m: float = 0.0


def pixel_ray_camera(intrinsics: Intrinsics, u_px: float, v_px: float) -> NDArray[np.float64]:
    """Ray through a pixel in the camera frame, scaled to unit z (so ``depth * ray`` is the point)."""
    return np.array([(u_px - intrinsics.cx_px) / intrinsics.fx_px, (v_px - intrinsics.cy_px) / intrinsics.fy_px, 1.0])


def crop_points_camera(depth_m: NDArray, intrinsics: Intrinsics) -> NDArray[np.float64]:
    """Back-project every pixel of a depth image into the camera frame.

    Args:
        depth_m: (h, w) z-depth [m]; invalid pixels give points at the camera origin.
        intrinsics: Intrinsics of this image.

    Returns:
        (h, w, 3) points in the camera frame [m].
    """
    h, w = depth_m.shape
    u, v = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
    z = depth_m.astype(float)
    return np.stack([(u - intrinsics.cx_px) / intrinsics.fx_px * z, (v - intrinsics.cy_px) / intrinsics.fy_px * z, z], axis=-1)


def project_to_crop(camera_T_base: NDArray, intrinsics: Intrinsics, point_base_m: NDArray) -> tuple[float, float]:
    """Project a base-frame point into the image described by ``intrinsics`` [px]."""
    x, y, z = transform_points(camera_T_base, point_base_m)
    if z <= 0:
        raise ValueError(f"point {point_base_m} is behind the camera")
    return intrinsics.fx_px * x / z + intrinsics.cx_px, intrinsics.fy_px * y / z + intrinsics.cy_px


def robust_depths_m(depth_m: NDArray, u_px: NDArray, v_px: NDArray, radius_px: int) -> NDArray[np.float64]:
    """Median of the valid depths within ``radius_px`` of each (u, v), NaN where there is none [m]."""
    h, w = depth_m.shape
    du, dv = np.meshgrid(np.arange(-radius_px, radius_px + 1), np.arange(-radius_px, radius_px + 1))
    disc = du**2 + dv**2 <= radius_px**2
    uu = np.rint(np.asarray(u_px, dtype=float))[:, None] + du[disc]
    vv = np.rint(np.asarray(v_px, dtype=float))[:, None] + dv[disc]
    inside = (uu >= 0) & (uu < w) & (vv >= 0) & (vv < h)
    values = depth_m[np.clip(vv, 0, h - 1).astype(int), np.clip(uu, 0, w - 1).astype(int)].astype(float)
    values[~(inside & np.isfinite(values) & (values > 0))] = np.nan
    medians = np.full(len(values), np.nan)
    seen = ~np.all(np.isnan(values), axis=1)
    medians[seen] = np.nanmedian(values[seen], axis=1)
    return medians


def robust_depth_m(depth_m: NDArray, u_px: float, v_px: float, radius_px: int) -> float:
    """Median of the valid depths within ``radius_px`` of (u, v).

    Raises:
        NoDepthError: No valid pixel in the window.
    """
    h, w = depth_m.shape
    u_lo, u_hi = max(0, math.floor(u_px - radius_px)), min(w - 1, math.ceil(u_px + radius_px))
    v_lo, v_hi = max(0, math.floor(v_px - radius_px)), min(h - 1, math.ceil(v_px + radius_px))
    if u_lo > u_hi or v_lo > v_hi:
        raise NoDepthError(u_px, v_px, radius_px)
    uu, vv = np.meshgrid(np.arange(u_lo, u_hi + 1), np.arange(v_lo, v_hi + 1))
    window = depth_m[v_lo : v_hi + 1, u_lo : u_hi + 1]
    near = (uu - u_px) ** 2 + (vv - v_px) ** 2 <= radius_px**2
    valid = window[near & np.isfinite(window) & (window > 0)]
    if valid.size == 0:
        raise NoDepthError(u_px, v_px, radius_px)
    return float(np.median(valid))


@dataclass(frozen=True, kw_only=True)
class DeprojectionSettings:
    """How the depth at a grasp is read and how low the TCP may close.

    Attributes:
        depth_window_px: Radius of the median window around the grasp centre [px], at least 1.
        depth_below_top_m: The TCP closes this far below the measured surface [m], but never
            below half the surface's height above the table (when ``table_z_m`` is given):
            fingers closing below an object's middle squeeze a round object upwards out of
            the hand.
        min_tcp_z_m: Lowest allowed TCP height in the base frame [m].
        table_z_m: Height of the table top in the base frame [m]; ``None``: no table to keep
            half the height above.
        closing_span_m: Length of the closing axis, centred on the grasp, whose highest seen
            surface sets the TCP's height [m]: the hand's full opening. 0: the grasp point's
            surface alone.
        centring_max_shift_m: Farthest the grasp centre may slide along the closing axis to
            centre the fingers on the section between them [m]. 0: it does not slide. Needs
            ``table_z_m`` and ``closing_span_m``.
        centring_clearance_m: Free space wanted beside a centred section, both sides together,
            at full opening [m].

    Raises:
        ValueError: A window under 1 px, or a negative ``depth_below_top_m``, ``closing_span_m``,
            ``centring_max_shift_m`` or ``centring_clearance_m``.
    """

    depth_window_px: int = 4
    depth_below_top_m: float = 0.0
    min_tcp_z_m: float = -math.inf
    table_z_m: float | None = None
    closing_span_m: float = 0.0
    centring_max_shift_m: float = 0.0
    centring_clearance_m: float = 0.004

    def __post_init__(self) -> None:
        if self.depth_window_px < 1:
            raise ValueError(f"depth_window_px must be at least 1, got {self.depth_window_px}")
        if not self.depth_below_top_m >= 0.0:  # also NaN
            raise ValueError(f"depth_below_top_m must be at least 0 m, got {self.depth_below_top_m}")
        for name in ("closing_span_m", "centring_max_shift_m", "centring_clearance_m"):
            if not getattr(self, name) >= 0.0:  # also NaN
                raise ValueError(f"{name} must be at least 0 m, got {getattr(self, name)}")

    def tcp_z_m(self, surface_z_m: float) -> float:
        """The TCP height at which the fingers close on a surface at ``surface_z_m`` [m], base frame."""
        half_height = -math.inf if self.table_z_m is None else (surface_z_m + self.table_z_m) / 2
        return max(surface_z_m - self.depth_below_top_m, half_height, self.min_tcp_z_m)


DEFAULT_DEPROJECTION = DeprojectionSettings()
"""A 4 px window, the TCP at the measured surface at the grasp point, no lowest height and no table."""


def _pixels_px(intrinsics: Intrinsics, points_camera: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The pixel columns and rows of (n, 3) camera-frame points in front of the camera [px]."""
    z = points_camera[:, 2]
    return intrinsics.fx_px * points_camera[:, 0] / z + intrinsics.cx_px, intrinsics.fy_px * points_camera[:, 1] / z + intrinsics.cy_px


def axis_points_base_m(
    depth_m: NDArray,
    intrinsics: Intrinsics,
    base_T_camera: NDArray,
    centre_base_m: NDArray,
    yaw_rad: float,
    offsets_m: NDArray,
    window_px: int,
) -> NDArray[np.float64]:
    """The surface the camera sees at points along a horizontal axis, in the base frame [m].

    Args:
        depth_m: The crop's depth image [m], 0 = invalid.
        intrinsics: The crop's intrinsics.
        base_T_camera: Camera pose in the base frame.
        centre_base_m: The axis's centre, base frame [m].
        yaw_rad: The axis's direction in the base frame [rad].
        offsets_m: (n,) signed distances of the points from the centre along the axis [m].
        window_px: Radius of each point's median depth window [px].

    Returns:
        (n, 3) the seen surface point at each point's pixel [m]; NaN rows where the pixel is
        outside the crop, behind the camera, or has no depth.
    """
    axis = np.array([math.cos(yaw_rad), math.sin(yaw_rad), 0.0])
    along_base = np.asarray(centre_base_m, dtype=float) + np.asarray(offsets_m, dtype=float)[:, None] * axis
    along_camera = transform_points(invert(base_T_camera), along_base)
    points = np.full((len(along_base), 3), np.nan)
    front = along_camera[:, 2] > 0
    u, v = _pixels_px(intrinsics, along_camera[front])
    depths = robust_depths_m(depth_m, u, v, window_px)
    rays = np.column_stack([(u - intrinsics.cx_px) / intrinsics.fx_px, (v - intrinsics.cy_px) / intrinsics.fy_px, np.ones(len(u))])
    seen = np.isfinite(depths)
    rows = np.flatnonzero(front)[seen]
    points[rows] = transform_points(base_T_camera, depths[seen, None] * rays[seen])
    return points


def closing_top_z_m(
    depth_m: NDArray,
    intrinsics: Intrinsics,
    base_T_camera: NDArray,
    surface_base_m: NDArray,
    yaw_rad: float,
    settings: DeprojectionSettings,
) -> float:
    """Height of the highest surface seen along the closing axis between the open fingers [m].

    The axis is sampled at :data:`CLOSING_SAMPLES` points over ``settings.closing_span_m``, in
    the horizontal plane of the grasp point; each point's pixel gives a robust depth, and that
    depth a point in the base frame. Points outside the crop or without depth are skipped.

    Returns:
        The highest of those points' heights and the grasp point's own, base frame [m].
    """
    if settings.closing_span_m == 0.0:
        return float(surface_base_m[2])
    offsets = np.linspace(-settings.closing_span_m / 2, settings.closing_span_m / 2, CLOSING_SAMPLES)
    points = axis_points_base_m(depth_m, intrinsics, base_T_camera, surface_base_m, yaw_rad, offsets, settings.depth_window_px)
    seen_z = points[np.isfinite(points[:, 2]), 2]
    return max(float(surface_base_m[2]), float(seen_z.max())) if seen_z.size else float(surface_base_m[2])


class _Bin(enum.IntEnum):
    """What a stretch of the closing axis holds, as the camera sees it from above."""

    UNSEEN = 0
    FREE = 1
    OBJECT = 2


def axis_bins(
    depth_m: NDArray,
    intrinsics: Intrinsics,
    base_T_camera: NDArray,
    centre_base_m: NDArray,
    yaw_rad: float,
    reach_m: float,
    table_z_m: float,
) -> NDArray[np.int_]:
    """Every :data:`CENTRING_STEP_M` of the closing axis within ``reach_m`` of the centre, from the
    crop's points within :data:`CENTRING_BAND_M` of the axis, seen from above (values of ``_Bin``).

    A stretch holds an object where at least :data:`CENTRING_MIN_POINTS` points stand over
    :data:`OBJECT_MIN_HEIGHT_M` above the table there; it is free where the camera sees only the
    table there; and unseen where it sees nothing (a tall object hides the table behind it).
    Points are placed where they are, so a wall the camera sees stays at the wall.
    """
    h, w = depth_m.shape
    axis = np.array([math.cos(yaw_rad), math.sin(yaw_rad), 0.0])
    side = np.array([-axis[1], axis[0], 0.0])
    corners = [np.asarray(centre_base_m, dtype=float) + a * reach_m * axis + b * CENTRING_BAND_M * side for a in (-1, 1) for b in (-1, 1)]
    ends = transform_points(invert(base_T_camera), np.array([c + dz * np.array([0.0, 0.0, 1.0]) for c in corners for dz in (-0.5, 0.0)]))
    u_px, v_px = _pixels_px(intrinsics, ends[ends[:, 2] > 0])
    u_lo, u_hi = max(0, math.floor(u_px.min()) - 1), min(w, math.ceil(u_px.max()) + 2)
    v_lo, v_hi = max(0, math.floor(v_px.min()) - 1), min(h, math.ceil(v_px.max()) + 2)
    bins = np.full(2 * round(reach_m / CENTRING_STEP_M) + 1, _Bin.UNSEEN, dtype=int)
    if u_lo >= u_hi or v_lo >= v_hi:
        return bins
    window = depth_m[v_lo:v_hi, u_lo:u_hi]
    valid = np.isfinite(window) & (window > 0)
    points_camera = crop_points_camera(window, intrinsics.cropped(u_lo, v_lo, u_hi - u_lo, v_hi - v_lo))[valid]
    relative = transform_points(base_T_camera, points_camera) - np.asarray(centre_base_m, dtype=float)
    index = np.rint((relative @ axis) / CENTRING_STEP_M).astype(int) + len(bins) // 2
    near = (np.abs(relative @ side) <= CENTRING_BAND_M) & (index >= 0) & (index < len(bins))
    is_object = relative[:, 2] + float(centre_base_m[2]) - table_z_m > OBJECT_MIN_HEIGHT_M
    objects = np.bincount(index[near & is_object], minlength=len(bins))
    seen = np.bincount(index[near], minlength=len(bins))
    bins[seen > 0] = _Bin.FREE
    bins[(seen > 0) & (objects > 0) & (objects < CENTRING_MIN_POINTS)] = _Bin.UNSEEN
    bins[objects >= CENTRING_MIN_POINTS] = _Bin.OBJECT
    return bins


def _section(bins: NDArray[np.int_], opening: NDArray[np.bool_]) -> NDArray[np.bool_] | None:
    """The object stretches of every stretch between free ones that holds an object within
    ``opening``; ``None`` where there is none, or one reaches the end of what was read."""
    free = bins == _Bin.FREE
    stretch = np.cumsum(free)
    reaching = np.unique(stretch[(bins == _Bin.OBJECT) & opening])
    if reaching.size == 0:
        return None
    chosen = np.isin(stretch, reaching) & ~free
    if chosen[0] or chosen[-1]:
        return None
    return chosen & (bins == _Bin.OBJECT)


def centring_shift_m(
    depth_m: NDArray,
    intrinsics: Intrinsics,
    base_T_camera: NDArray,
    surface_base_m: NDArray,
    yaw_rad: float,
    settings: DeprojectionSettings,
) -> float:
    """How far to slide the grasp along the closing axis to centre the open fingers on the
    section they would close on [m], towards ``yaw_rad``; 0 where it should not slide.

    The axis is read by :func:`axis_bins` over the opening plus the allowed shift and
    :data:`CENTRING_MARGIN_M` on each side. The section is every stretch of objects, between free
    stretches, that reaches between the open fingers. The grasp slides to the section's middle when
    the section is closed on both sides by free stretches, is at most the opening less
    ``settings.centring_clearance_m`` wide, lies within ``settings.centring_max_shift_m`` of the
    grasp, and no other object would then lie between the fingers.
    """
    span_m, max_shift_m, table_z_m = settings.closing_span_m, settings.centring_max_shift_m, settings.table_z_m
    if max_shift_m == 0.0 or span_m == 0.0 or table_z_m is None:
        return 0.0
    bins = axis_bins(depth_m, intrinsics, base_T_camera, surface_base_m, yaw_rad, span_m / 2 + max_shift_m + CENTRING_MARGIN_M, table_z_m)
    along_m = (np.arange(len(bins)) - len(bins) // 2) * CENTRING_STEP_M
    section = _section(bins, np.abs(along_m) <= span_m / 2)
    if section is None:
        return 0.0
    lo_m, hi_m = float(along_m[section].min()), float(along_m[section].max())
    shift_m = (lo_m + hi_m) / 2
    if hi_m - lo_m + CENTRING_STEP_M > span_m - settings.centring_clearance_m or abs(shift_m) > max_shift_m:
        return 0.0
    others = (bins == _Bin.OBJECT) & ~section & (np.abs(along_m - shift_m) <= span_m / 2)
    return 0.0 if others.any() else shift_m


def deproject_grasp(
    x: float,
    y: float,
    theta_rad: float,
    depth_m: NDArray,
    intrinsics: Intrinsics,
    base_T_camera: NDArray,
    settings: DeprojectionSettings = DEFAULT_DEPROJECTION,
) -> GraspTarget:
    """Deproject a crop grasp into a top-down TCP pose.

    Args:
        x: Normalised column of the grasp centre in the crop, in [0, 1].
        y: Normalised row in [0, 1].
        theta_rad: Closing-axis angle in the crop [rad] (see the module docstring).
        depth_m: The crop's depth image [m], 0 = invalid.
        intrinsics: The crop's intrinsics.
        base_T_camera: Camera pose in the base frame.
        settings: The depth window, the lowest TCP height, the closing axis's span and how far
            the grasp may slide along it to centre the fingers.

    Returns:
        The grasp target.

    Raises:
        NoDepthError: No valid depth near the grasp centre.
    """
    h, w = depth_m.shape
    u, v = x * w, y * h
    depth = robust_depth_m(depth_m, u, v, settings.depth_window_px)
    base_T_camera = np.asarray(base_T_camera, dtype=float)
    surface = transform_points(base_T_camera, depth * pixel_ray_camera(intrinsics, u, v))

    u2 = u + AXIS_PROBE_PX * math.cos(theta_rad)
    v2 = v - AXIS_PROBE_PX * math.sin(theta_rad)
    origin = base_T_camera[:3, 3]
    ray2 = base_T_camera[:3, :3] @ pixel_ray_camera(intrinsics, u2, v2)
    if abs(ray2[2]) < 1e-9:
        raise ValueError("the camera looks parallel to the table; a top-down grasp cannot be deprojected")
    along = (surface[2] - origin[2]) / ray2[2]
    axis_point = origin + along * ray2
    yaw = math.atan2(axis_point[1] - surface[1], axis_point[0] - surface[0])

    shift_m = centring_shift_m(depth_m, intrinsics, base_T_camera, surface, yaw, settings)
    centre = surface + shift_m * np.array([math.cos(yaw), math.sin(yaw), 0.0])
    top_z_m = closing_top_z_m(depth_m, intrinsics, base_T_camera, centre, yaw, settings)
    tcp = centre.copy()
    tcp[2] = settings.tcp_z_m(top_z_m)
    return GraspTarget(
        base_T_grasp=make_transform(top_down_rotation(yaw), tcp),
        surface_point_base_m=surface,
        yaw_rad=yaw,
        depth_m=depth,
        u_px=u,
        v_px=v,
        closing_top_z_m=top_z_m,
        centring_shift_m=shift_m,
    )
