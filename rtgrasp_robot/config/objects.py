"""The object set of a grasping session (``household.yaml``): shapes, masses and placements.

The schema is documented in the header of ``household.yaml``. Objects are built from primitive
parts in the object frame (origin on the table under the object, z up); each object has exactly
five placements in the table frame.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from rtgrasp_robot.config.loader import Tagged, load, load_yaml_file, setting

PLACEMENTS_PER_OBJECT = 5
REST_TOLERANCE_M = 0.002
_NAME = re.compile(r"^[a-z0-9_]+$")


def _is_name(text: str) -> bool:
    return bool(_NAME.match(text))


@dataclass(frozen=True, kw_only=True)
class PartSpec(Tagged):
    """One primitive part of an object's shape."""

    kind = "shape part"
    pos: tuple[float, float, float] = setting(help="centre of the part in the object frame [m]")

    def lowest_z_m(self) -> float:  # pragma: no cover - abstract
        """Height of the part's lowest point in the object frame [m]."""
        raise NotImplementedError

    def half_extents_m(self) -> tuple[float, float, float]:  # pragma: no cover - abstract
        """Half the axis-aligned extents of the part in the object frame [m]."""
        raise NotImplementedError


@PartSpec.register("box")
@dataclass(frozen=True, kw_only=True)
class BoxPart(PartSpec):
    """An axis-aligned box."""

    size: tuple[float, float, float] = setting(help="full edge lengths along x, y, z [m]", gt=0.0)

    def half_extents_m(self) -> tuple[float, float, float]:
        return (self.size[0] / 2, self.size[1] / 2, self.size[2] / 2)

    def lowest_z_m(self) -> float:
        return self.pos[2] - self.size[2] / 2


@PartSpec.register("cylinder")
@dataclass(frozen=True, kw_only=True)
class CylinderPart(PartSpec):
    """A cylinder along one of the object's axes."""

    radius: float = setting(help="radius [m]", gt=0.0)
    height: float = setting(help="length along the axis [m]", gt=0.0)
    axis: Literal["x", "y", "z"] = setting("z", help="the object axis the cylinder lies along")

    def half_extents_m(self) -> tuple[float, float, float]:
        half = [self.radius] * 3
        half["xyz".index(self.axis)] = self.height / 2
        return (half[0], half[1], half[2])

    def lowest_z_m(self) -> float:
        return self.pos[2] - self.half_extents_m()[2]


@PartSpec.register("sphere")
@dataclass(frozen=True, kw_only=True)
class SpherePart(PartSpec):
    """A sphere."""

    radius: float = setting(help="radius [m]", gt=0.0)

    def half_extents_m(self) -> tuple[float, float, float]:
        return (self.radius, self.radius, self.radius)

    def lowest_z_m(self) -> float:
        return self.pos[2] - self.radius


@dataclass(frozen=True, kw_only=True)
class Placement:
    """Where an object stands for one trial, in the table frame."""

    x: float = setting(help="x of the object origin in the table frame [m]", ge=-0.3, le=0.3)
    y: float = setting(help="y of the object origin in the table frame [m]", ge=-0.3, le=0.3)
    yaw: float = setting(help="rotation about the table's z axis [rad]", ge=-math.pi - 1e-3, le=math.pi + 1e-3)


@dataclass(frozen=True, kw_only=True)
class ObjectSpec:
    """One test object."""

    name: str = setting(help="unique name", pattern=_is_name, pattern_help="use lowercase letters, digits and _")
    category: str = setting(help="household category", pattern=_is_name, pattern_help="use lowercase letters, digits and _")
    instruction: str | None = setting(None, help="instruction given to the predictor")
    mass_kg: float = setting(help="mass [kg]", gt=0.0, le=5.0)
    rgba: tuple[float, float, float, float] = setting(help="colour, each channel in [0, 1]", ge=0.0, le=1.0)
    shape: tuple[PartSpec, ...] = setting(help="primitive parts in the object frame")
    placements: tuple[Placement, ...] = setting(help="exactly 5 placements", length=PLACEMENTS_PER_OBJECT)

    def __post_init__(self) -> None:
        if not self.shape:
            raise ValueError("shape: give at least one part")
        lowest = min(part.lowest_z_m() for part in self.shape)
        if abs(lowest) > REST_TOLERANCE_M:
            raise ValueError(
                f"shape: the lowest point is at z={lowest:.4f} m; move the parts so the object "
                "rests on the table (lowest point at z=0)"
            )


@dataclass(frozen=True, kw_only=True)
class ObjectSet:
    """The whole file."""

    objects: tuple[ObjectSpec, ...] = setting(help="the test objects")

    def __post_init__(self) -> None:
        if not self.objects:
            raise ValueError("objects: the list is empty")
        seen: set[str] = set()
        for obj in self.objects:
            if obj.name in seen:
                raise ValueError(f"objects: the name '{obj.name}' is used twice")
            seen.add(obj.name)


@dataclass(frozen=True)
class LoadedObjects:
    """An object set with where it came from.

    Attributes:
        objects: The objects, in file order.
        path: The file.
        sha256: Hash of the file's bytes, recorded in sessions so a resume uses the same set.
    """

    objects: tuple[ObjectSpec, ...]
    path: Path
    sha256: str


def load_objects(path: Path) -> LoadedObjects:
    """Read and validate an object file.

    Args:
        path: The YAML file (e.g. ``household.yaml``).

    Returns:
        The validated object set.

    Raises:
        ConfigError: Naming the file, the object and the field.
    """
    path = Path(path)
    doc = load_yaml_file(path)
    objects = load(ObjectSet, doc, str(path))
    return LoadedObjects(objects=objects.objects, path=path, sha256=hashlib.sha256(path.read_bytes()).hexdigest())

