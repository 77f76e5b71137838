"""A table with one object made of primitives: ray casting and a kinematic finger check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.geometry.transforms import make_transform, rot_z, transform_points
from rtgrasp_robot.objects.object_set import BoxPart, CylinderPart, HollowCylinderPart, ObjectSpec, PartSpec, Placement, SpherePart

TABLE_RGB = np.array([0.74, 0.64, 0.50])
NO_HIT = np.inf


@dataclass(frozen=True)
class PlacedPart:
    """A primitive part placed in the base frame.

    Attributes:
        part: The part's description (sizes in its object frame).
        base_T_part: Pose of the part's centre; axes parallel to the object frame [m].
        rgb: Colour, each channel in [0, 1].
    """

    part: PartSpec
    base_T_part: NDArray[np.float64]
    rgb: NDArray[np.float64]

    def _to_local(self, points_base: NDArray[np.float64]) -> NDArray[np.float64]:
        rotation = self.base_T_part[:3, :3]
        return (points_base - self.base_T_part[:3, 3]) @ rotation

    def contains(self, points_base: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which of the points (N, 3) [m] lie inside the part."""
        local = self._to_local(points_base)
        part = self.part
        if isinstance(part, HollowCylinderPart):
            return _inside_hollow(local, part)
        if isinstance(part, BoxPart):
            return np.all(np.abs(local) <= np.array(part.size) / 2, axis=-1)
        if isinstance(part, SpherePart):
            return np.linalg.norm(local, axis=-1) <= part.radius
        if isinstance(part, CylinderPart):
            axis = "xyz".index(part.axis)
            radial = np.delete(local, axis, axis=-1)
            return (np.linalg.norm(radial, axis=-1) <= part.radius) & (np.abs(local[..., axis]) <= part.height / 2)
        raise TypeError(f"unsupported part {type(part).__name__}")

    def raycast(self, origin_base: NDArray[np.float64], dirs_base: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Intersect rays with the part.

        Args:
            origin_base: Common ray origin (3,) [m].
            dirs_base: Ray directions (N, 3), not necessarily unit length.

        Returns:
            ``(t, normal_base)``: the ray parameter of the first hit (``inf`` for a miss) and the
            outward surface normal there, (N,) and (N, 3).
        """
        rotation = self.base_T_part[:3, :3]
        o = (origin_base - self.base_T_part[:3, 3]) @ rotation
        d = dirs_base @ rotation
        part = self.part
        if isinstance(part, HollowCylinderPart):
            t, n = _ray_hollow(o, d, part)
        elif isinstance(part, BoxPart):
            t, n = _ray_box(o, d, np.array(part.size) / 2)
        elif isinstance(part, SpherePart):
            t, n = _ray_sphere(o, d, part.radius)
        elif isinstance(part, CylinderPart):
            t, n = _ray_cylinder(o, d, part.radius, part.height / 2, "xyz".index(part.axis))
        else:
            raise TypeError(f"unsupported part {type(part).__name__}")
        return t, n @ rotation.T


def _inside_hollow(local: NDArray, part: HollowCylinderPart) -> NDArray[np.bool_]:
    """Which points (part frame) lie in the wall or the floor of a hollow cylinder."""
    radial = np.linalg.norm(local[..., :2], axis=-1)
    bottom = -part.height / 2
    within = (local[..., 2] >= bottom) & (local[..., 2] <= part.height / 2) & (radial <= part.radius)
    return within & ((radial >= part.inner_radius_m) | (local[..., 2] <= bottom + part.floor))


def _ray_hollow(o: NDArray, d: NDArray, part: HollowCylinderPart) -> tuple[NDArray, NDArray]:
    """First hit of rays with a hollow cylinder's surfaces: the outer and inner wall faces (both
    roots of each), the rim, the bottom and the floor's top; the nearest true surface point wins."""
    top, bottom, floor_top = part.height / 2, -part.height / 2, -part.height / 2 + part.floor
    outer, inner = part.radius, part.inner_radius_m
    candidates: list[tuple[NDArray, NDArray]] = []
    a = d[:, 0] ** 2 + d[:, 1] ** 2
    b = 2.0 * (d[:, 0] * o[0] + d[:, 1] * o[1])
    for radius, sign, z_low in ((outer, 1.0, bottom), (inner, -1.0, floor_top)):
        disc = b * b - 4 * a * (o[0] ** 2 + o[1] ** 2 - radius * radius)
        for root in (-1.0, 1.0):
            with np.errstate(invalid="ignore", divide="ignore"):
                t = (-b + root * np.sqrt(disc)) / (2 * a)
            z = o[2] + d[:, 2] * t
            ok = (disc >= 0) & (t > 0) & (z >= z_low) & (z <= top)
            points = o + d * np.where(ok, t, 0.0)[:, None]
            normal = np.zeros_like(d)
            normal[:, :2] = sign * points[:, :2] / radius
            candidates.append((np.where(ok, t, NO_HIT), normal))
    for z_plane, r_low, r_high, nz in ((top, inner, outer, 1.0), (bottom, 0.0, outer, -1.0), (floor_top, 0.0, inner, 1.0)):
        with np.errstate(invalid="ignore", divide="ignore"):
            t = (z_plane - o[2]) / d[:, 2]
        points = o + d * np.where(np.isfinite(t), t, 0.0)[:, None]
        radial = np.hypot(points[:, 0], points[:, 1])
        ok = np.isfinite(t) & (t > 0) & (radial >= r_low) & (radial <= r_high)
        normal = np.zeros_like(d)
        normal[:, 2] = nz
        candidates.append((np.where(ok, t, NO_HIT), normal))
    ts = np.stack([c[0] for c in candidates])
    best = ts.argmin(axis=0)
    rows = np.arange(len(d))
    normals = np.stack([c[1] for c in candidates])
    return ts[best, rows], normals[best, rows]


def _ray_box(o: NDArray, d: NDArray, half: NDArray) -> tuple[NDArray, NDArray]:
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (-half - o) * inv
        t2 = (half - o) * inv
    t_near = np.minimum(t1, t2)
    t_far = np.maximum(t1, t2)
    t_near = np.where(np.isnan(t_near), -np.inf, t_near)
    t_far = np.where(np.isnan(t_far), np.inf, t_far)
    entry = t_near.max(axis=1)
    exit_ = t_far.min(axis=1)
    hit = (entry <= exit_) & (entry > 0)
    t = np.where(hit, entry, NO_HIT)
    axis = t_near.argmax(axis=1)
    normal = np.zeros_like(d)
    normal[np.arange(len(d)), axis] = -np.sign(d[np.arange(len(d)), axis])
    return t, normal


def _ray_sphere(o: NDArray, d: NDArray, radius: float) -> tuple[NDArray, NDArray]:
    a = np.einsum("ij,ij->i", d, d)
    b = 2.0 * d @ o
    c = o @ o - radius * radius
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore"):
        t = (-b - np.sqrt(disc)) / (2 * a)
    hit = (disc >= 0) & (t > 0)
    t = np.where(hit, t, NO_HIT)
    points = o + d * np.where(hit, t, 0.0)[:, None]
    return t, points / radius


def _ray_cylinder(o: NDArray, d: NDArray, radius: float, half_h: float, axis: int) -> tuple[NDArray, NDArray]:
    radial_axes = [i for i in range(3) if i != axis]
    o_r, d_r = o[radial_axes], d[:, radial_axes]
    a = np.einsum("ij,ij->i", d_r, d_r)
    b = 2.0 * d_r @ o_r
    c = o_r @ o_r - radius * radius
    disc = b * b - 4 * a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
    axial = o[axis] + d[:, axis] * t_side
    side_hit = (disc >= 0) & (t_side > 0) & (np.abs(axial) <= half_h)
    t_side = np.where(side_hit, t_side, NO_HIT)

    with np.errstate(divide="ignore", invalid="ignore"):
        t_caps = np.stack([(half_h - o[axis]) / d[:, axis], (-half_h - o[axis]) / d[:, axis]], axis=1)
    t_caps = np.where(np.isfinite(t_caps) & (t_caps > 0), t_caps, NO_HIT)
    t_cap = t_caps.min(axis=1)
    cap_points = o_r + d_r * np.where(np.isfinite(t_cap), t_cap, 0.0)[:, None]
    cap_hit = np.isfinite(t_cap) & (np.einsum("ij,ij->i", cap_points, cap_points) <= radius * radius)
    t_cap = np.where(cap_hit, t_cap, NO_HIT)

    use_side = t_side <= t_cap
    t = np.where(use_side, t_side, t_cap)
    normal = np.zeros_like(d)
    side_points = o_r + d_r * np.where(np.isfinite(t_side), t_side, 0.0)[:, None]
    normal[:, radial_axes] = np.where(use_side[:, None], side_points / radius, 0.0)
    normal[:, axis] = np.where(use_side, 0.0, -np.sign(d[:, axis]))
    return t, normal


class TableScene:
    """The table top and at most one object on it.

    Args:
        base_T_table: Pose of the table frame (origin on the table top, z up) [m].
        light_dir_base: Direction towards the light, for shading.
    """

    def __init__(
        self,
        base_T_table: NDArray[np.float64],
        light_dir_base: tuple[float, float, float] = (0.3, -0.2, 1.0),
    ) -> None:
        self.base_T_table = np.asarray(base_T_table, dtype=float)
        light = np.asarray(light_dir_base, dtype=float)
        self.light_dir_base = light / np.linalg.norm(light)
        self.parts: list[PlacedPart] = []
        self.object: ObjectSpec | None = None
        self.held = False

    @property
    def table_z_m(self) -> float:
        """Height of the table top in the base frame [m]."""
        return float(self.base_T_table[2, 3])

    def place(self, obj: ObjectSpec, placement: Placement) -> None:
        """Put ``obj`` on the table at ``placement`` (replacing any previous object)."""
        table_T_object = make_transform(rot_z(placement.yaw), [placement.x, placement.y, 0.0])
        base_T_object = self.base_T_table @ table_T_object
        rgb = np.array(obj.rgba[:3])
        self.parts = [PlacedPart(part, base_T_object @ make_transform(np.eye(3), part.pos), rgb) for part in obj.shape]
        self.object = obj
        self.held = False

    def clear(self) -> None:
        """Remove the object."""
        self.parts = []
        self.object = None
        self.held = False

    def visible_parts(self) -> list[PlacedPart]:
        """The parts a camera sees (none while the gripper holds the object)."""
        return [] if self.held else list(self.parts)

    def bounding_corners_base(self) -> NDArray[np.float64]:
        """Corners of every visible part's bounding box in the base frame, (8 * parts, 3) [m]."""
        corners = []
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
        for placed in self.visible_parts():
            local = signs * np.array(placed.part.half_extents_m())
            corners.append(transform_points(placed.base_T_part, local))
        return np.concatenate(corners) if corners else np.zeros((0, 3))

    def render(
        self, origin_base: NDArray[np.float64], dirs_base: NDArray[np.float64], *, table_only: bool = False
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Cast rays into the scene.

        Args:
            origin_base: Common ray origin (3,) [m].
            dirs_base: Directions (N, 3); ``t`` is measured in units of their length.
            table_only: Ignore the object.

        Returns:
            ``(t, rgb)``: ray parameter of the first hit (``inf`` for none) and the shaded colour
            in [0, 1], (N,) and (N, 3).
        """
        n = len(dirs_base)
        with np.errstate(divide="ignore", invalid="ignore"):
            t_table = (self.table_z_m - origin_base[2]) / dirs_base[:, 2]
        t_best = np.where(t_table > 0, t_table, NO_HIT)
        normal = np.tile([0.0, 0.0, 1.0], (n, 1))
        albedo = np.tile(TABLE_RGB, (n, 1))
        if not table_only:
            for placed in self.visible_parts():
                t, part_normal = placed.raycast(origin_base, dirs_base)
                closer = t < t_best
                t_best = np.where(closer, t, t_best)
                normal[closer] = part_normal[closer]
                albedo[closer] = placed.rgb
        shade = 0.35 + 0.65 * np.clip(normal @ self.light_dir_base, 0.0, 1.0)
        return t_best, np.clip(albedo * shade[:, None], 0.0, 1.0)

    def finger_span_m(self, base_T_tcp: NDArray[np.float64], max_width_m: float, pad_half_m: float = 0.009) -> tuple[float, float] | None:
        """Where closing fingers meet the object, along the TCP's closing (y) axis.

        The finger pads are sampled as a grid around the TCP (along the approach axis and across
        the pad) and along the closing axis out to half the opening on each side.

        Args:
            base_T_tcp: TCP pose at the moment the gripper closes.
            max_width_m: The opening the fingers close from [m].
            pad_half_m: Half the size of a finger pad [m].

        Returns:
            ``(s_min, s_max)`` [m], the extent of the object along the closing axis between the
            fingers, or ``None`` if nothing lies between them.
        """
        if not self.parts or self.held:
            return None
        s = np.linspace(-max_width_m / 2, max_width_m / 2, 161)
        pad = np.linspace(-pad_half_m, pad_half_m, 5)
        sx, ss, sz = np.meshgrid(pad, s, pad, indexing="ij")
        local = np.stack([sx.ravel(), ss.ravel(), sz.ravel()], axis=1)
        points = transform_points(base_T_tcp, local)
        inside = np.zeros(len(points), dtype=bool)
        for placed in self.parts:
            inside |= placed.contains(points)
        if not inside.any():
            return None
        along = local[inside, 1]
        return float(along.min()), float(along.max())
