"""Ground-truth grasps of a generated object, from its primitives: which grasps the Franka Hand
can make, and their rectangles in the image.

A grasp is a top-down closing of the hand at a point of the object, along a direction. Its TCP
height is the one ``run`` would choose from the depth the camera measures (the highest top of the
object along the closing axis between the open pads, less ``grasp.depth_below_top_m``, but not
below half that height or ``grasp.min_tcp_height_m``,
:func:`~rtgrasp_robot.geometry.deprojection.deproject_grasp`). At that
height the hand, opened to its full opening, must come down with its finger pads and palm clear
of the object, and close on something between the pads that is narrower than the opening less a
clearance; then it is ``valid``. The pads and palm are those of the simulated hand
(:mod:`rtgrasp_robot.sim.mjcf`).

A grasp's rectangle is centred on the grasp point at the height of that top surface (what the
model points at, and what the depth there deprojects back to), ``w`` wide along the closing axis
(the object's width between the fingers plus a margin each side, at most the opening) and ``h``
the pad's width across it, projected through the calibration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.answer.feedback import FailureKind
from rtgrasp_robot.dataset.sim_generators import GraspSite, SimObject
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.geometry.deprojection import CLOSING_SAMPLES
from rtgrasp_robot.geometry.rectangles import GraspRect
from rtgrasp_robot.geometry.transforms import transform_points
from rtgrasp_robot.objects.object_set import BoxPart, CylinderPart, HollowCylinderPart, ObjectSpec, PartSpec, SpherePart
from rtgrasp_robot.sim.hand_rules import LABEL_CLEARANCE_M, STROKE_M, fits_between_fingers
from rtgrasp_robot.sim.mjcf import FINGER_CENTRE_Z_M, FINGER_HALF_M, PALM_CENTRE_Z_M, PALM_HALF_M
from rtgrasp_robot.workcell.schema import GraspConfig

OPENING_M = STROKE_M
"""The hand's full opening, the Franka Hand's 8 cm [m]."""
CLEARANCE_M = LABEL_CLEARANCE_M
"""Free space each side between the object and a fully open pad [m] (the judge's rule)."""
MIN_HELD_M = 0.005
"""The least width of material between the pads for a grasp to hold anything [m]."""
PALM_TOLERANCE_M = 0.006
"""How far the palm may press into the object before a grasp counts as blocked [m]; the hand's
palm is a box, a real one is rounder."""
RECT_MARGIN_M = 0.01
"""Rectangle width beyond the object on each side of the closing axis [m]."""
PAD_WIDTH_M = 2 * FINGER_HALF_M[0]
"""A finger pad's width across the closing axis: a rectangle's jaw size ``h`` [m]."""
PAD_BELOW_TCP_M = FINGER_HALF_M[2] + FINGER_CENTRE_Z_M
"""How far the pads reach below the TCP [m] (9.5 mm)."""
PAD_ABOVE_TCP_M = FINGER_HALF_M[2] - FINGER_CENTRE_Z_M
"""How far the pads reach above the TCP [m]."""
PALM_ABOVE_TCP_M = -PALM_CENTRE_Z_M - PALM_HALF_M[2]
"""Height of the palm's underside above the TCP [m]."""
SITE_STEP_M = 0.012
"""Spacing of grasp centres along a site [m]."""
ROUND_YAWS = 4
"""Closing directions drawn through the centre of a round part."""


@dataclass(frozen=True)
class Grasp:
    """One grasp of an object, in the object frame.

    Attributes:
        centre_xy_m: The grasp point [m].
        closing_yaw_rad: The closing direction from the object's x axis [rad].
        top_z_m: Height of the object's top at the grasp point [m] (0: the table).
        tcp_z_m: The TCP height ``run`` would close at [m].
        span_m: Width of the object between the pads [m] (0: nothing there).
        valid: The hand can come down and close on it.
        forbidden: On a part the rule never grasps.
        failure: Why it is a negative, as ``run --attempts`` would tell the model: the first
            check it failed, or for a valid grasp on a forbidden part the wrong part (``None``:
            a valid grasp on an allowed part).
    """

    centre_xy_m: tuple[float, float]
    closing_yaw_rad: float
    top_z_m: float
    tcp_z_m: float
    span_m: float
    valid: bool
    forbidden: bool = False
    failure: FailureKind | None = None


def _top_z(part: PartSpec, x: float, y: float) -> float:
    """Height of a part's top above (x, y), or -inf where it is not [m]."""
    dx, dy = x - part.pos[0], y - part.pos[1]
    if isinstance(part, HollowCylinderPart):
        r2 = dx * dx + dy * dy
        if r2 > part.radius**2:
            return -math.inf
        bottom = part.pos[2] - part.height / 2
        return bottom + part.height if r2 >= part.inner_radius_m**2 else bottom + part.floor
    if isinstance(part, BoxPart):
        inside = abs(dx) <= part.size[0] / 2 and abs(dy) <= part.size[1] / 2
        return part.pos[2] + part.size[2] / 2 if inside else -math.inf
    if isinstance(part, SpherePart):
        d2 = dx * dx + dy * dy
        return part.pos[2] + math.sqrt(part.radius**2 - d2) if d2 <= part.radius**2 else -math.inf
    if isinstance(part, CylinderPart):
        if part.axis == "z":
            return part.pos[2] + part.height / 2 if dx * dx + dy * dy <= part.radius**2 else -math.inf
        along, across = (dx, dy) if part.axis == "x" else (dy, dx)
        if abs(along) <= part.height / 2 and abs(across) <= part.radius:
            return part.pos[2] + math.sqrt(part.radius**2 - across**2)
        return -math.inf
    raise TypeError(f"unsupported part {type(part).__name__}")


def top_z_m(spec: ObjectSpec, x: float, y: float) -> float:
    """Height of the object's top above (x, y) in its frame, 0 where only the table is [m]."""
    return max(0.0, max(_top_z(p, x, y) for p in spec.shape))


def closing_top_z_m(spec: ObjectSpec, centre_xy_m: NDArray, closing_yaw_rad: float) -> float:
    """Height of the highest surface between the open pads, along the closing axis [m].

    It is what ``run`` reads the grasp's height from
    (:func:`~rtgrasp_robot.geometry.deprojection.deproject_grasp`, over the hand's full opening):
    a grasp just inside a bowl's rim closes at the rim's height, not the floor's.
    """
    c, s = math.cos(closing_yaw_rad), math.sin(closing_yaw_rad)
    offsets = np.linspace(-OPENING_M / 2, OPENING_M / 2, CLOSING_SAMPLES)
    return max(top_z_m(spec, float(centre_xy_m[0] + k * c), float(centre_xy_m[1] + k * s)) for k in offsets)


def object_height_m(spec: ObjectSpec) -> float:
    """Height of the object's highest point [m]."""
    return max(p.pos[2] + p.half_extents_m()[2] for p in spec.shape)


def tcp_height_m(top_m: float, grasp: GraspConfig) -> float:
    """The TCP height ``run`` closes at over a surface at ``top_m`` [m] (table at 0)."""
    return max(top_m - grasp.depth_below_top_m, top_m / 2, grasp.min_tcp_height_m)


class GraspChecker:
    """Checks top-down grasps against an object's primitives (object frame, table at z = 0).

    Args:
        spec: The object.
        grasp: The workcell's grasp settings (TCP height rule).
    """

    def __init__(self, spec: ObjectSpec, grasp: GraspConfig | None = None) -> None:
        self.spec = spec
        self.grasp = grasp or GraspConfig()
        self._height_m = object_height_m(spec)
        boxes = [p for p in spec.shape if isinstance(p, BoxPart)]
        self._boxes = (np.array([p.pos for p in boxes]).reshape(-1, 3), np.array([p.size for p in boxes]).reshape(-1, 3) / 2)
        spheres = [p for p in spec.shape if isinstance(p, SpherePart)]
        self._spheres = (np.array([p.pos for p in spheres]).reshape(-1, 3), np.array([p.radius**2 for p in spheres]))
        self._cylinders = {}
        for axis in range(3):
            parts = [p for p in spec.shape if isinstance(p, CylinderPart) and "xyz".index(p.axis) == axis]
            self._cylinders[axis] = (
                np.array([p.pos for p in parts]).reshape(-1, 3),
                np.array([p.radius**2 for p in parts]),
                np.array([p.height / 2 for p in parts]),
            )
        self._hollow = [p for p in spec.shape if isinstance(p, HollowCylinderPart)]
        low = np.min([np.asarray(p.pos) - p.half_extents_m() for p in spec.shape], axis=0)
        high = np.max([np.asarray(p.pos) + p.half_extents_m() for p in spec.shape], axis=0)
        self._bounds = (low, high)

    def _inside(self, points: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which points (N, 3) lie inside any part, the parts of a type at once."""
        inside = np.zeros(len(points), dtype=bool)
        near = np.all((points >= self._bounds[0]) & (points <= self._bounds[1]), axis=1)
        p = points[near]
        hit = np.zeros(len(p), dtype=bool)
        centres, halves = self._boxes
        if len(centres):
            hit |= np.all(np.abs(p[:, None, :] - centres) <= halves, axis=2).any(axis=1)
        centres, radii2 = self._spheres
        if len(centres):
            hit |= (((p[:, None, :] - centres) ** 2).sum(axis=2) <= radii2).any(axis=1)
        for axis, (centres, radii2, half_heights) in self._cylinders.items():
            if len(centres):
                a, b = (k for k in range(3) if k != axis)
                da, db = p[:, a, None] - centres[:, a], p[:, b, None] - centres[:, b]
                hit |= ((da * da + db * db <= radii2) & (np.abs(p[:, axis, None] - centres[:, axis]) <= half_heights)).any(axis=1)
        for part in self._hollow:
            local = p - np.asarray(part.pos)
            radial2 = local[:, 0] ** 2 + local[:, 1] ** 2
            within = (np.abs(local[:, 2]) <= part.height / 2) & (radial2 <= part.radius**2)
            hit |= within & ((radial2 >= part.inner_radius_m**2) | (local[:, 2] <= -part.height / 2 + part.floor))
        inside[near] = hit
        return inside

    def _points(self, centre: NDArray, yaw: float, s: NDArray, e: NDArray, z: NDArray) -> tuple[NDArray, NDArray]:
        """Points at closing offsets ``s``, across offsets ``e`` and heights ``z``; returns them and their ``s``."""
        ss, ee, zz = (a.ravel() for a in np.meshgrid(s, e, z, indexing="ij"))
        c, si = math.cos(yaw), math.sin(yaw)
        xy = centre + np.outer(ss, [c, si]) + np.outer(ee, [-si, c])
        return np.column_stack([xy, zz]), ss

    def check(self, centre_xy_m: tuple[float, float], closing_yaw_rad: float, *, forbidden: bool = False) -> Grasp:
        """Whether the hand can close on the object at a point along a direction.

        Args:
            centre_xy_m: The grasp point in the object frame [m].
            closing_yaw_rad: The closing direction from the object's x axis [rad].
            forbidden: Mark the grasp as on a part the rule never grasps.

        Returns:
            The grasp, with its heights, the width between the pads and whether it is valid.
        """
        centre = np.asarray(centre_xy_m, dtype=float)
        top = top_z_m(self.spec, *centre)
        tcp = tcp_height_m(closing_top_z_m(self.spec, centre, closing_yaw_rad), self.grasp)
        half = OPENING_M / 2
        pad_half = FINGER_HALF_M[0]
        pad_z = np.linspace(max(tcp - PAD_BELOW_TCP_M, 1e-4), tcp + PAD_ABOVE_TCP_M, 10)
        points, s = self._points(centre, closing_yaw_rad, np.linspace(-half, half, 81), np.linspace(-pad_half, pad_half, 5), pad_z)
        held = s[self._inside(points)]
        span = float(held.max() - held.min()) if held.size else 0.0
        failure = None
        if not (held.size and held.min() < 0.0 < held.max()):
            failure = FailureKind.OFF_OBJECT
        elif span < MIN_HELD_M:
            failure = FailureKind.MISSED
        elif not fits_between_fingers(float(np.abs(held).max())):
            failure = FailureKind.TOO_WIDE
        if failure is None:
            column = np.arange(max(tcp - PAD_BELOW_TCP_M, 1e-4), self._height_m + 0.003, 0.003)
            outer = np.concatenate(
                [
                    np.linspace(-half - 2 * FINGER_HALF_M[1], -half + CLEARANCE_M, 6),
                    np.linspace(half - CLEARANCE_M, half + 2 * FINGER_HALF_M[1], 6),
                ]
            )
            landing, _ = self._points(centre, closing_yaw_rad, outer, np.linspace(-pad_half, pad_half, 5), column)
            failure = FailureKind.LANDED_ON if self._inside(landing).any() else None
        palm_low = tcp + PALM_ABOVE_TCP_M + PALM_TOLERANCE_M
        if failure is None and palm_low < self._height_m:
            palm, _ = self._points(
                centre,
                closing_yaw_rad,
                np.linspace(-PALM_HALF_M[1], PALM_HALF_M[1], 21),
                np.linspace(-PALM_HALF_M[0], PALM_HALF_M[0], 7),
                np.arange(palm_low, self._height_m + 0.003, 0.003),
            )
            failure = FailureKind.LANDED_ON if self._inside(palm).any() else None
        valid = failure is None
        if valid and forbidden:
            failure = FailureKind.WRONG_PART
        return Grasp((float(centre[0]), float(centre[1])), float(closing_yaw_rad), top, tcp, span, valid, forbidden, failure)


def site_grasps(site: GraspSite, checker: GraspChecker, rng: np.random.Generator) -> list[Grasp]:
    """Every grasp of a site: centres every :data:`SITE_STEP_M` along it, through a round part at
    :data:`ROUND_YAWS` directions from a random start."""
    start, end = np.asarray(site.start_xy_m), np.asarray(site.end_xy_m)
    count = 1 + int(np.linalg.norm(end - start) // SITE_STEP_M)
    centres = [start + (end - start) * (k + 0.5) / count for k in range(count)] if count > 1 else [(start + end) / 2]
    if site.any_yaw:
        first = float(rng.uniform(0.0, math.pi / ROUND_YAWS))
        yaws = [first + k * math.pi / ROUND_YAWS for k in range(ROUND_YAWS)]
    else:
        yaws = [site.closing_yaw_rad]
    return [checker.check((float(c[0]), float(c[1])), yaw, forbidden=site.forbidden) for c in centres for yaw in yaws]


@dataclass(frozen=True)
class ObjectGrasps:
    """The ground truth of one object, in its frame.

    Attributes:
        positives: Grasps the rule names and the hand can make.
        negatives: Grasps the hand cannot make, or on a part the rule never grasps.
    """

    positives: tuple[Grasp, ...]
    negatives: tuple[Grasp, ...]


def object_grasps(obj: SimObject, rng: np.random.Generator, grasp: GraspConfig | None = None) -> ObjectGrasps:
    """Check every site of an object.

    A rule's grasp that the hand cannot make is a negative; a negative site's grasp that the hand
    can make is dropped unless it is forbidden (it is not a bad grasp, just not the rule's).
    """
    checker = GraspChecker(obj.spec, grasp)
    positives: list[Grasp] = []
    negatives: list[Grasp] = []
    for site in obj.positives:
        for g in site_grasps(site, checker, rng):
            (positives if g.valid else negatives).append(g)
    for site in obj.negatives:
        negatives += [g for g in site_grasps(site, checker, rng) if g.forbidden or not g.valid]
    return ObjectGrasps(tuple(positives), tuple(negatives))


def grasp_rect(g: Grasp, base_T_object: NDArray[np.float64], camera_T_base: NDArray[np.float64], intrinsics: Intrinsics) -> GraspRect:
    """A grasp's rectangle in the image, projected from the plane of its top surface.

    Args:
        g: The grasp.
        base_T_object: Where the object stands [m].
        camera_T_base: The camera's view of the base frame (the inverse of ``base_T_camera``) [m].
        intrinsics: The image's intrinsics.
    """
    width = min(g.span_m + 2 * RECT_MARGIN_M, OPENING_M) if g.valid else OPENING_M
    c, s = math.cos(g.closing_yaw_rad), math.sin(g.closing_yaw_rad)
    along = np.array([c, s, 0.0]) * width / 2
    across = np.array([-s, c, 0.0]) * PAD_WIDTH_M / 2
    centre = np.array([g.centre_xy_m[0], g.centre_xy_m[1], g.top_z_m])
    corners = np.array([centre - along - across, centre + along - across, centre + along + across, centre - along + across])
    camera = transform_points(camera_T_base @ base_T_object, corners)
    k = intrinsics
    pixels = np.column_stack([k.fx_px * camera[:, 0] / camera[:, 2] + k.cx_px, k.fy_px * camera[:, 1] / camera[:, 2] + k.cy_px])
    return GraspRect.from_vertices(pixels)


def centre_depth_m(g: Grasp, base_T_object: NDArray[np.float64], camera_T_base: NDArray[np.float64]) -> float:
    """The z-depth the camera should measure at a grasp's centre [m]."""
    point = np.array([g.centre_xy_m[0], g.centre_xy_m[1], g.top_z_m])
    return float(transform_points(camera_T_base @ base_T_object, point)[2])
