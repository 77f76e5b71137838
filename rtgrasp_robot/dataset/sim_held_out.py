"""Keeping ``household.yaml``'s objects out of the training data, by shape.

The distance between two objects is the Hausdorff distance between the solids their parts make
(the farthest any point of one is from the other), after centring both footprints on the origin,
minimised over the eight ways of turning and mirroring one onto the other by quarter turns (the
schema's parts are axis-aligned, so an object drawn along y is the same as one drawn along x).
It is measured from sample points on each part's surface to the other solid's signed distance
field, so a distance is exact up to the sampling step (:data:`SAMPLE_STEP_M`).

A candidate within :data:`HELD_OUT_TOLERANCE_M` of any household object (whatever its name or
category) counts as that object and is drawn again. 5 mm is about the spread of one real object's
size between makers, and well under the differences within a category (a 6 cm ball is not the
6.7 cm tennis ball; a 6.3 cm one is).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.objects.object_set import BoxPart, CylinderPart, HollowCylinderPart, ObjectSpec, PartSpec, SpherePart

HELD_OUT_TOLERANCE_M = 0.005
"""Objects closer than this to a household object count as that object [m]."""
SAMPLE_STEP_M = 0.003
"""Spacing of the surface samples [m]."""
_SYMMETRIES = tuple(
    np.array([[math.cos(k * math.pi / 2), -math.sin(k * math.pi / 2)], [math.sin(k * math.pi / 2), math.cos(k * math.pi / 2)]])
    @ np.diag([1.0, mirror])
    for k in range(4)
    for mirror in (1.0, -1.0)
)


def _box_surface(centre: NDArray, half: NDArray) -> NDArray[np.float64]:
    points = []
    for axis in range(3):
        others = [a for a in range(3) if a != axis]
        grids = [np.linspace(-half[a], half[a], max(2, int(math.ceil(2 * half[a] / SAMPLE_STEP_M)) + 1)) for a in others]
        g0, g1 = (g.ravel() for g in np.meshgrid(*grids, indexing="ij"))
        for sign in (-1.0, 1.0):
            face = np.zeros((len(g0), 3))
            face[:, axis] = sign * half[axis]
            face[:, others[0]], face[:, others[1]] = g0, g1
            points.append(face)
    return centre + np.concatenate(points)


def _cylinder_surface(centre: NDArray, radius: float, height: float, axis: int) -> NDArray[np.float64]:
    around = max(8, int(math.ceil(2 * math.pi * radius / SAMPLE_STEP_M)))
    angles = np.linspace(0.0, 2 * math.pi, around, endpoint=False)
    along = np.linspace(-height / 2, height / 2, max(2, int(math.ceil(height / SAMPLE_STEP_M)) + 1))
    a, t = (g.ravel() for g in np.meshgrid(angles, along, indexing="ij"))
    side = np.column_stack([radius * np.cos(a), radius * np.sin(a), t])
    rings = [np.column_stack([rho * np.cos(angles), rho * np.sin(angles)]) for rho in np.arange(0.0, radius, SAMPLE_STEP_M)]
    disc = np.concatenate(rings) if rings else np.zeros((1, 2))
    caps = np.concatenate([np.column_stack([disc, np.full(len(disc), z)]) for z in (-height / 2, height / 2)])
    local = np.concatenate([side, caps])
    order = {0: [2, 0, 1], 1: [0, 2, 1], 2: [0, 1, 2]}[axis]
    return centre + local[:, order]


def _sphere_surface(centre: NDArray, radius: float) -> NDArray[np.float64]:
    count = max(16, int(4 * math.pi * radius**2 / SAMPLE_STEP_M**2))
    k = np.arange(count) + 0.5
    polar = np.arccos(1 - 2 * k / count)
    azimuth = math.pi * (1 + 5**0.5) * k
    return centre + radius * np.column_stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)])


def surface_points(part: PartSpec) -> NDArray[np.float64]:
    """Sample points on a part's surface, about :data:`SAMPLE_STEP_M` apart, in the object frame [m]."""
    centre = np.asarray(part.pos, dtype=float)
    if isinstance(part, HollowCylinderPart):
        cavity_centre, cavity_height = _cavity(part)
        inner = _cylinder_surface(cavity_centre, part.inner_radius_m, cavity_height, 2)
        inner = inner[inner[:, 2] < centre[2] + part.height / 2 - 1e-9]  # the open top is no surface
        outer = _cylinder_surface(centre, part.radius, part.height, 2)
        return np.concatenate([outer[np.linalg.norm(outer[:, :2] - centre[:2], axis=1) >= part.inner_radius_m - 1e-9], inner])
    if isinstance(part, BoxPart):
        return _box_surface(centre, np.asarray(part.size) / 2)
    if isinstance(part, CylinderPart):
        return _cylinder_surface(centre, part.radius, part.height, "xyz".index(part.axis))
    if isinstance(part, SpherePart):
        return _sphere_surface(centre, part.radius)
    raise TypeError(f"unsupported part {type(part).__name__}")


def _cavity(part: HollowCylinderPart) -> tuple[NDArray[np.float64], float]:
    """The centre and height of a hollow cylinder's hollow, from the floor's top to the rim [m]."""
    centre = np.asarray(part.pos, dtype=float)
    floor_top = centre[2] - part.height / 2 + part.floor
    return np.array([centre[0], centre[1], (floor_top + centre[2] + part.height / 2) / 2]), part.height - part.floor


def signed_distance_m(part: PartSpec, points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed distance from points (N, 3) to a part, negative inside [m]."""
    if isinstance(part, HollowCylinderPart):
        solid = CylinderPart(pos=part.pos, radius=part.radius, height=part.height)
        cavity_centre, cavity_height = _cavity(part)
        # the hollow reaches a little past the rim, so the rim's top is open
        cavity = CylinderPart(pos=tuple(cavity_centre + [0.0, 0.0, 0.001]), radius=part.inner_radius_m, height=cavity_height + 0.002)
        return np.maximum(signed_distance_m(solid, points), -signed_distance_m(cavity, points))
    local = points - np.asarray(part.pos, dtype=float)
    if isinstance(part, SpherePart):
        return np.linalg.norm(local, axis=1) - part.radius
    if isinstance(part, BoxPart):
        q = np.abs(local) - np.asarray(part.size) / 2
    elif isinstance(part, CylinderPart):
        axis = "xyz".index(part.axis)
        radial = np.linalg.norm(np.delete(local, axis, axis=1), axis=1)
        q = np.column_stack([radial - part.radius, np.abs(local[:, axis]) - part.height / 2])
    else:
        raise TypeError(f"unsupported part {type(part).__name__}")
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(q.max(axis=1), 0.0)


@dataclass(frozen=True)
class _Shape:
    """An object's parts centred on its footprint, with its surface samples and extents."""

    parts: tuple[PartSpec, ...]
    offset_xy: NDArray[np.float64]
    points: NDArray[np.float64]
    half_xy: NDArray[np.float64]
    height_m: float

    def distance_to(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance from points to this solid (0 inside) [m]."""
        local = points.copy()
        local[:, :2] += self.offset_xy
        sdf = np.min([signed_distance_m(p, local) for p in self.parts], axis=0)
        return np.maximum(sdf, 0.0)


def _shape(spec: ObjectSpec) -> _Shape:
    lows = np.min([np.asarray(p.pos[:2]) - p.half_extents_m()[:2] for p in spec.shape], axis=0)
    highs = np.max([np.asarray(p.pos[:2]) + p.half_extents_m()[:2] for p in spec.shape], axis=0)
    centre = (lows + highs) / 2
    points = np.concatenate([surface_points(p) for p in spec.shape])
    points[:, :2] -= centre
    height = max(p.pos[2] + p.half_extents_m()[2] for p in spec.shape)
    return _Shape(spec.shape, centre, points, (highs - lows) / 2, height)


def shape_distance_m(a: ObjectSpec, b: ObjectSpec, *, give_up_above_m: float = math.inf) -> float:
    """The Hausdorff distance between two objects' solids, after centring and the best of the
    eight quarter-turn symmetries [m].

    Args:
        a: One object.
        b: The other.
        give_up_above_m: Return early (with a lower bound above this) once the footprint or
            height alone shows the distance is larger.
    """
    return _distance(_shape(a), _shape(b), give_up_above_m)


def _distance(sa: _Shape, sb: _Shape, give_up_above_m: float) -> float:
    bound = max(float(np.abs(np.sort(sa.half_xy) - np.sort(sb.half_xy)).max()), abs(sa.height_m - sb.height_m))
    if bound > give_up_above_m:
        return bound
    best = math.inf
    for turn in _SYMMETRIES:
        moved_a = sa.points.copy()
        moved_a[:, :2] = moved_a[:, :2] @ turn.T
        a_to_b = float(sb.distance_to(moved_a).max())
        if a_to_b >= best:
            continue
        moved_b = sb.points.copy()
        moved_b[:, :2] = moved_b[:, :2] @ turn  # the inverse turn
        best = min(best, max(a_to_b, float(sa.distance_to(moved_b).max())))
    return max(best, bound)


class HeldOut:
    """The objects training data must not contain.

    Args:
        objects: The held-out objects (``household.yaml``'s).
        tolerance_m: Candidates closer than this to one of them count as it [m].
    """

    def __init__(self, objects: tuple[ObjectSpec, ...], tolerance_m: float = HELD_OUT_TOLERANCE_M) -> None:
        self.objects = objects
        self.tolerance_m = tolerance_m
        self._shapes = [_shape(o) for o in objects]

    def nearest(self, candidate: ObjectSpec) -> tuple[str, float]:
        """The nearest held-out object by shape, and its distance [m] (a lower bound when above
        the tolerance)."""
        shape = _shape(candidate)
        distances = [_distance(shape, s, self.tolerance_m) for s in self._shapes]
        k = int(np.argmin(distances))
        return self.objects[k].name, float(distances[k])

    def allows(self, candidate: ObjectSpec) -> bool:
        """Whether the candidate is farther than the tolerance from every held-out object."""
        return self.nearest(candidate)[1] > self.tolerance_m
