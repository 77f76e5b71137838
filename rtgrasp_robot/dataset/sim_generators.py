"""Training objects for ``dataset sim``: procedural shapes per category, with where their rule grasps.

Each category has a generator (registered with :func:`generator`) that draws one object from a
seeded ``numpy`` generator: an :class:`~rtgrasp_robot.objects.object_set.ObjectSpec` in the schema of
``household.yaml`` (primitive parts in the object frame, lowest point at z = 0, long axis along
x), and the grasp sites its category's rule names, as segments in the object frame along which the
gripper may close (:class:`GraspSite`). Which of the sites' grasps the Franka Hand can really make
is decided later, from the primitives (:mod:`rtgrasp_robot.dataset.sim_grasps`).

Generators are registered per *family*: the categories of ``household.yaml`` and a few more
with reasoning templates (``knife``, ``fork``, ``pen``, ``jar``, ``hammer``, ``block``). The
category an object is written with is a key of the reasoning templates, so that ``dataset build``
can write its reasoning; it is the family's name except where ``household.yaml``'s category has no
templates: ``fruit`` is drawn as ``apple``, ``orange``, ``lemon``, ``banana``, ``pear`` or
``tomato``, a ``case`` (a glasses case) as a ``box``, and a toy car as ``toy_car``.
"""

from __future__ import annotations

import colorsys
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from rtgrasp_robot.objects.object_set import BoxPart, CylinderPart, ObjectSpec, PartSpec, SpherePart

MAX_FOOTPRINT_M = 0.25
"""Every object fits a square of this side at any yaw, as ``household.yaml``'s do [m]."""
MAX_FOOTPRINT_DRAWS = 100
MIN_PART_SIZE_M = 0.005
"""Every edge, radius and height is larger than this, as ``household.yaml`` requires [m]."""


@dataclass(frozen=True)
class GraspSite:
    """Where a category's rule closes the gripper, in the object frame.

    Attributes:
        start_xy_m: One end of the segment the grasp centres lie on [m].
        end_xy_m: The other end (the same point for a single place) [m].
        closing_yaw_rad: Direction the fingers close along, from the object's x axis [rad].
        any_yaw: The part is round about the centre: every closing direction is the same grasp.
        forbidden: For a negative site: a part the rule never grasps (a blade, a tip, bristles),
            a bad grasp even where the fingers fit.
    """

    start_xy_m: tuple[float, float]
    end_xy_m: tuple[float, float]
    closing_yaw_rad: float = 0.0
    any_yaw: bool = False
    forbidden: bool = False


@dataclass(frozen=True)
class SimObject:
    """A generated training object.

    Attributes:
        spec: Its shape, colour and mass (no placements: each image draws its own); its
            ``category`` is a key of the reasoning templates.
        family: The generator that drew it (a ``household.yaml`` category, or one more).
        kind: The variant drawn (``mug``, ``lying_bottle``, ...).
        positives: Sites the category's rule grasps.
        negatives: Sites of bad grasps (kept where they really fail, or where ``forbidden``).
    """

    spec: ObjectSpec
    family: str
    kind: str
    positives: tuple[GraspSite, ...]
    negatives: tuple[GraspSite, ...]


@dataclass(frozen=True)
class Draft:
    """What a generator returns: parts and sites; :func:`~rtgrasp_robot.dataset.sim_catalogue.make_object` fills in the rest."""

    kind: str
    category: str
    parts: tuple[PartSpec, ...]
    rgb: tuple[float, float, float]
    density_kg_m3: float
    positives: tuple[GraspSite, ...]
    negatives: tuple[GraspSite, ...]
    alpha: float = 1.0


Generator = Callable[[np.random.Generator], Draft]


GENERATORS: dict[str, Generator] = {}


def generator(family: str) -> Callable[[Generator], Generator]:
    """Register a family's generator (a decorator)."""

    def decorate(draw: Generator) -> Generator:
        if family in GENERATORS:
            raise ValueError(f"family '{family}' has two generators")
        GENERATORS[family] = draw
        return draw

    return decorate


def footprint_radius_m(parts: tuple[PartSpec, ...]) -> float:
    """The farthest any part's footprint corner is from the object origin [m]."""
    return max(
        math.hypot(p.pos[0] + sx * p.half_extents_m()[0], p.pos[1] + sy * p.half_extents_m()[1])
        for p in parts
        for sx in (-1, 1)
        for sy in (-1, 1)
    )


# ---------------------------------------------------------------------- helpers for the generators
def box(size: tuple[float, float, float], centre_xy: tuple[float, float] = (0.0, 0.0), bottom_z: float = 0.0) -> BoxPart:
    """A box standing at ``bottom_z`` [m]."""
    return BoxPart(pos=(centre_xy[0], centre_xy[1], bottom_z + size[2] / 2), size=size)


def upright(radius: float, height: float, centre_xy: tuple[float, float] = (0.0, 0.0), bottom_z: float = 0.0) -> CylinderPart:
    """An upright cylinder standing at ``bottom_z`` [m]."""
    return CylinderPart(pos=(centre_xy[0], centre_xy[1], bottom_z + height / 2), radius=radius, height=height, axis="z")


def lying(radius: float, length: float, centre_x: float, centre_y: float = 0.0, axis: Literal["x", "y"] = "x") -> CylinderPart:
    """A cylinder lying on the table along ``axis`` [m]."""
    return CylinderPart(pos=(centre_x, centre_y, radius), radius=radius, height=length, axis=axis)


def ball(radius: float, centre_xy: tuple[float, float] = (0.0, 0.0), bottom_z: float = 0.0) -> SpherePart:
    """A sphere resting at ``bottom_z`` [m]."""
    return SpherePart(pos=(centre_xy[0], centre_xy[1], bottom_z + radius), radius=radius)


def along_x(x0: float, x1: float, y: float = 0.0) -> GraspSite:
    """Grasps closing across (along y) a part that runs along x from ``x0`` to ``x1`` [m]."""
    return GraspSite((x0, y), (x1, y), math.pi / 2)


def across_x(x: float, y: float = 0.0, *, forbidden: bool = False) -> GraspSite:
    """A grasp closing along x at one point: along a long part, a bad grasp [m]."""
    return GraspSite((x, y), (x, y), 0.0, forbidden=forbidden)


def round_site(x: float = 0.0, y: float = 0.0) -> GraspSite:
    """Grasps through the centre of a round part, any closing direction [m]."""
    return GraspSite((x, y), (x, y), 0.0, any_yaw=True)


def colour(
    rng: np.random.Generator,
    hue: tuple[float, float] = (0.0, 1.0),
    saturation: tuple[float, float] = (0.4, 0.9),
    value: tuple[float, float] = (0.35, 0.95),
) -> tuple[float, float, float]:
    """A colour drawn in HSV ranges (hue in turns)."""
    h = float(rng.uniform(*hue)) % 1.0
    r, g, b = colorsys.hsv_to_rgb(h, float(rng.uniform(*saturation)), float(rng.uniform(*value)))
    return (r, g, b)


def grey(rng: np.random.Generator, value: tuple[float, float] = (0.55, 0.85)) -> tuple[float, float, float]:
    """A metallic or neutral grey."""
    v = float(rng.uniform(*value))
    tint = rng.uniform(-0.03, 0.03, 3)
    r, g, b = np.clip(v + tint, 0.0, 1.0)
    return (float(r), float(g), float(b))
