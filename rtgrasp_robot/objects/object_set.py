"""The object set of a grasping session (``household.yaml``): shapes, masses and placements.

The schema is documented in the header of ``household.yaml``. Objects are built from primitive
parts in the object frame (origin on the table under the object, z up); each object has exactly
five placements in the table frame. A trial is one object in one placement (:class:`TrialSpec`).
"""

from __future__ import annotations

import enum
import hashlib
import math
import random
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from rtgrasp_robot.answer import instruction
from rtgrasp_robot.config.loader import Tagged, load, parse_yaml, read_config_bytes, setting

# The limits of the schema in household.yaml's header (tests/objects/test_object_set.py reads both):
# within them MuJoCo builds and steps every object, and the gripper can reach every placement.
PLACEMENTS_PER_OBJECT = 5
MAX_PARTS = 12
MIN_MASS_KG = 0.005
MAX_MASS_KG = 2.0
MIN_PART_SIZE_M = 0.005
MIN_WALL_M = 0.003
MAX_FOOTPRINT_M = 0.25
MAX_HEIGHT_M = 0.30
REST_TOLERANCE_M = 0.001
MAX_PLACEMENT_XY_M = 0.12
MAX_YAW_RAD = 3.1416
MIN_PLACEMENT_GAP_M = 0.01
MIN_YAW_GAP_RAD = 0.05
_NAME = re.compile(r"^[a-z0-9_]+$")
MAX_OBJECT_NAME_CHARS = 64
"""The longest object name: a trial's log is named ``<name>-<placement>.rrd``, and a file system's
name limit (255 bytes) must never be what refuses a trial."""


def _is_name(text: str) -> bool:
    return bool(_NAME.match(text))


def _is_object_name(text: str) -> bool:
    return _is_name(text) and len(text) <= MAX_OBJECT_NAME_CHARS


@dataclass(frozen=True, kw_only=True)
class PartSpec(Tagged):
    """One primitive part of an object's shape."""

    kind = "shape part"
    pos: tuple[float, float, float] = setting(help="centre of the part in the object frame [m]")
    name: str | None = setting(
        None,
        help="what the part is (handle, body, rim, lid, blade, ...): the trial records the named parts the fingers held",
        pattern=_is_name,
        pattern_help="use lowercase letters, digits and _",
    )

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

    size: tuple[float, float, float] = setting(help="full edge lengths along x, y, z [m]", gt=MIN_PART_SIZE_M)

    def half_extents_m(self) -> tuple[float, float, float]:
        return (self.size[0] / 2, self.size[1] / 2, self.size[2] / 2)

    def lowest_z_m(self) -> float:
        return self.pos[2] - self.size[2] / 2


@PartSpec.register("cylinder")
@dataclass(frozen=True, kw_only=True)
class CylinderPart(PartSpec):
    """A cylinder along one of the object's axes."""

    radius: float = setting(help="radius [m]", gt=MIN_PART_SIZE_M)
    height: float = setting(help="length along the axis [m]", gt=MIN_PART_SIZE_M)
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

    radius: float = setting(help="radius [m]", gt=MIN_PART_SIZE_M)

    def half_extents_m(self) -> tuple[float, float, float]:
        return (self.radius, self.radius, self.radius)

    def lowest_z_m(self) -> float:
        return self.pos[2] - self.radius


@PartSpec.register("hollow_cylinder")
@dataclass(frozen=True, kw_only=True)
class HollowCylinderPart(PartSpec):
    """An upright cylinder with a wall and a floor, open at the top: a bowl, a pot, a cup.

    ``radius`` is the outer radius; the hollow inside is ``radius - wall`` wide and reaches down
    to ``floor`` above the part's bottom.
    """

    radius: float = setting(help="outer radius [m]", gt=MIN_PART_SIZE_M)
    height: float = setting(help="height from the bottom to the rim [m]", gt=MIN_PART_SIZE_M)
    wall: float = setting(help="wall thickness [m]; at least 3 mm, and less than the radius less 5 mm", ge=MIN_WALL_M)
    floor: float = setting(help="floor thickness [m]; at least 3 mm, and less than the height less 5 mm", ge=MIN_WALL_M)

    def __post_init__(self) -> None:
        if self.radius - self.wall < MIN_PART_SIZE_M:
            raise ValueError(
                f"wall: {self.wall} m leaves a hollow under {MIN_PART_SIZE_M} m across; make it thinner than the radius less {MIN_PART_SIZE_M} m"
            )
        if self.height - self.floor < MIN_PART_SIZE_M:
            raise ValueError(
                f"floor: {self.floor} m leaves a hollow under {MIN_PART_SIZE_M} m deep; make it thinner than the height less {MIN_PART_SIZE_M} m"
            )

    @property
    def inner_radius_m(self) -> float:
        """Radius of the hollow [m]."""
        return self.radius - self.wall

    def half_extents_m(self) -> tuple[float, float, float]:
        return (self.radius, self.radius, self.height / 2)

    def lowest_z_m(self) -> float:
        return self.pos[2] - self.height / 2


@dataclass(frozen=True, kw_only=True)
class Placement:
    """Where an object stands for one trial, in the table frame."""

    x: float = setting(help="x of the object origin in the table frame [m]", ge=-MAX_PLACEMENT_XY_M, le=MAX_PLACEMENT_XY_M)
    y: float = setting(help="y of the object origin in the table frame [m]", ge=-MAX_PLACEMENT_XY_M, le=MAX_PLACEMENT_XY_M)
    yaw: float = setting(help="rotation about the table's z axis [rad]", ge=-MAX_YAW_RAD, le=MAX_YAW_RAD)

    def differs_from(self, other: Placement) -> bool:
        """Whether the two are distinct placements: apart in position and in yaw."""
        gap_m = math.hypot(self.x - other.x, self.y - other.y)
        yaw_gap_rad = abs(math.remainder(self.yaw - other.yaw, 2 * math.pi))
        return gap_m >= MIN_PLACEMENT_GAP_M and yaw_gap_rad >= MIN_YAW_GAP_RAD


@dataclass(frozen=True, kw_only=True)
class ObjectSpec:
    """One test object."""

    name: str = setting(
        help=f"unique name, at most {MAX_OBJECT_NAME_CHARS} characters",
        pattern=_is_object_name,
        pattern_help=f"use lowercase letters, digits and _, at most {MAX_OBJECT_NAME_CHARS} characters",
    )
    category: str = setting(help="household category", pattern=_is_name, pattern_help="use lowercase letters, digits and _")
    instruction: str | None = setting(None, help="instruction given to the predictor")
    mass_kg: float = setting(help="mass [kg]", ge=MIN_MASS_KG, le=MAX_MASS_KG)
    rgba: tuple[float, float, float, float] = setting(help="colour, each channel in [0, 1]", ge=0.0, le=1.0)
    shape: tuple[PartSpec, ...] = setting(
        help=f"1 to {MAX_PARTS} primitive parts in the object frame (objects built in code may have more)", max_length=MAX_PARTS
    )
    target_part: str | None = setting(
        None,
        help="the named part the object is held by (a mug's handle, a bowl's rim); report counts the trials held by it",
        pattern=_is_name,
        pattern_help="use lowercase letters, digits and _",
    )
    placements: tuple[Placement, ...] = setting(help="exactly 5 placements", length=PLACEMENTS_PER_OBJECT)

    def __post_init__(self) -> None:
        # MAX_PARTS binds object files (the loader checks it); generated training objects, such as
        # a toy of many blocks, may have more parts.
        if not self.shape:
            raise ValueError("shape: give at least one part")
        low, high = self.extents_m()
        if abs(low[2]) > REST_TOLERANCE_M:
            raise ValueError(
                f"shape: the lowest point is at z={low[2]:.4f} m; move the parts so the object "
                f"rests on the table (lowest point at z=0, within {REST_TOLERANCE_M * 1000:g} mm)"
            )
        footprint = max(high[0] - low[0], high[1] - low[1])
        if footprint > MAX_FOOTPRINT_M:
            raise ValueError(f"shape: the footprint is {footprint:.3f} m across; it must fit {MAX_FOOTPRINT_M} m x {MAX_FOOTPRINT_M} m")
        if high[2] > MAX_HEIGHT_M:
            raise ValueError(f"shape: the object is {high[2]:.3f} m tall; at most {MAX_HEIGHT_M} m")
        names = [part.name for part in self.shape if part.name is not None]
        if self.target_part is not None and self.target_part not in names:
            known = ", ".join(sorted(set(names))) or "none"
            raise ValueError(f"target_part: '{self.target_part}' names no part of the shape (named parts: {known}); give a part that name")
        for i, first in enumerate(self.placements):
            for j in range(i + 1, len(self.placements)):
                if not first.differs_from(self.placements[j]):
                    raise ValueError(
                        f"placements: {i + 1} and {j + 1} are not distinct; they must be {MIN_PLACEMENT_GAP_M} m apart "
                        f"and differ in yaw by {MIN_YAW_GAP_RAD} rad"
                    )

    def extents_m(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The lowest and highest corner of the parts' axis-aligned bounds in the object frame [m]."""
        lows = [[p.pos[k] - p.half_extents_m()[k] for k in range(3)] for p in self.shape]
        highs = [[p.pos[k] + p.half_extents_m()[k] for k in range(3)] for p in self.shape]
        low = tuple(min(v[k] for v in lows) for k in range(3))
        high = tuple(max(v[k] for v in highs) for k in range(3))
        return (low[0], low[1], low[2]), (high[0], high[1], high[2])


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


def part_label(obj: ObjectSpec, index: int) -> str:
    """What a trial calls part ``index`` (0-based) of ``obj``: its ``name``, or ``part<n>`` (1-based)."""
    name = obj.shape[index].name
    return name if name is not None else f"part{index + 1}"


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
    data = read_config_bytes(path)  # read once: a pipe (<(cat household.yaml)) gives its bytes only once
    objects = load(ObjectSet, parse_yaml(data, path), str(path))
    return LoadedObjects(objects=objects.objects, path=path, sha256=hashlib.sha256(data).hexdigest())


class InstructionSource(str, enum.Enum):
    """Where a trial's instruction comes from."""

    TASK = "task"
    """One of the training instruction phrasings, drawn per trial (the paper's real-world test:
    the task's instruction, no hints)."""
    OBJECT = "object"
    """The object's own ``instruction`` hint from the object file, where it has one."""


@dataclass(frozen=True)
class TrialSpec:
    """One object in one of its placements.

    Attributes:
        obj: The object.
        placement_index: 1-based placement number.
        instruction_source: Where :attr:`instruction` comes from.
    """

    obj: ObjectSpec
    placement_index: int
    instruction_source: InstructionSource = InstructionSource.TASK

    @property
    def placement(self) -> Placement:
        """The placement in the table frame."""
        return self.obj.placements[self.placement_index - 1]

    @property
    def trial_id(self) -> str:
        """``<object>-<placement>``, the stem of the trial's log file."""
        return f"{self.obj.name}-{self.placement_index}"

    @property
    def instruction(self) -> str:
        """The instruction the predictor gets: with ``TASK`` a training phrasing drawn with the
        trial's id as seed (the same on every run and resume), with ``OBJECT`` the object's hint
        (the drawn phrasing where it has none)."""
        if self.instruction_source is InstructionSource.OBJECT and self.obj.instruction:
            return self.obj.instruction
        return instruction(random.Random(f"instruction/{self.trial_id}"))

    @property
    def hint(self) -> str | None:
        """The object's instruction hint, which the operator may give as a refinement."""
        return self.obj.instruction
