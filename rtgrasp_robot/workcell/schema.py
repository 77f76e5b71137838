"""The workcell: one YAML file that describes robot, camera, driver, predictor and safety.

Every key has a default that describes the simulated workcell that runs on any machine, so a workcell
file only lists what differs. ``rtgrasp-robot run --config FILE`` selects a file; flags such as
``--driver`` and ``--set KEY=VALUE`` override single values on top of it.

Paths resolve where they were written: a relative path in a workcell file next to that file, one
given on the command line (``--set camera.calibration=FILE``) against the current folder, and a
built-in default names the file shipped in the package (:mod:`rtgrasp_robot.config.builtin`).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml
from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.cameras.camera import CameraConfig
from rtgrasp_robot.config.loader import field_at, load, load_yaml_file, setting, to_plain
from rtgrasp_robot.drivers.driver import DriverConfig
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.predictors.predictor import PredictorConfig
from rtgrasp_robot.workcell.hand_eye import HandEyeConfig

BUILT_IN_SOURCE = "<built-in workcell>"
"""What errors name as the source of a workcell built without a file (defaults and the command line)."""

DEFAULT_PREDICTOR = "rtgrasp"
"""The predictor ``run``, ``eval`` and ``reevaluate`` use where none is named (``--predictor``,
``--model``, ``--model-server``, or ``predictor.type`` in a workcell file): RT-Grasp, with the shipped
reasoning model (``rtgrasp``'s default ``model``), because it lifts more of the unseen household
objects than the weight-free ``geometric`` baseline in the same session (``BENCHMARKS.md``, "The
shipped reasoning model wins"). ``--predictor geometric`` selects the baseline."""

PANDA_HOME_Q_RAD = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)


@dataclass(frozen=True, kw_only=True)
class RobotConfig:
    """Which arm, and where it rests between trials."""

    model: Literal["panda", "fr3"] = setting("panda", help="robot model")
    home_q_rad: tuple[float, ...] = setting(PANDA_HOME_Q_RAD, help="home joint configuration [rad]", length=7)


@dataclass(frozen=True, kw_only=True)
class TableConfig:
    """The table the objects stand on; its frame has axes parallel to the base frame."""

    origin_m: tuple[float, float, float] = setting(
        (0.5, 0.0, 0.0), help="origin of the table frame in the base frame [m]; z is the table top"
    )
    size_m: tuple[float, float] = setting(
        (1.6, 1.6), help="edge lengths of the table top, centred on the origin, for collision checks [m]", gt=0.0, length=2
    )


@dataclass(frozen=True, kw_only=True)
class WorkspaceConfig:
    """Bounds the TCP must stay inside, in the base frame [m]."""

    x_m: tuple[float, float] = setting((0.15, 0.85), help="TCP x range [m]")
    y_m: tuple[float, float] = setting((-0.5, 0.5), help="TCP y range [m]")
    z_m: tuple[float, float] = setting((0.0, 0.8), help="TCP z range [m]")
    table_clearance_m: float = setting(0.005, help="how far every hand and finger frame stays above the table [m]", ge=0.0, le=0.1)
    collision_margin_m: float = setting(
        0.002, help="how close the arm's, hand's and fingers' collision geometry may come to the table [m]", ge=0.0, le=0.1
    )

    def __post_init__(self) -> None:
        for name in ("x_m", "y_m", "z_m"):
            low, high = getattr(self, name)
            if not low < high:
                raise ValueError(f"workspace.{name}: the lower bound {low} must be below {high}")


@dataclass(frozen=True, kw_only=True)
class MotionConfig:
    """How fast the arm may move."""

    speed_scale: float = setting(0.5, help="fraction of the robot's velocity, acceleration and jerk limits", gt=0.0, le=1.0)


@dataclass(frozen=True, kw_only=True)
class GraspConfig:
    """The pick sequence and how its outcome is judged."""

    pregrasp_height_m: float = setting(0.10, help="pre-grasp height above the grasp [m]", gt=0.0, le=0.3)
    lift_height_m: float = setting(0.15, help="lift height after closing [m]", gt=0.0, le=0.4)
    depth_below_top_m: float = setting(
        0.035,
        help="how far below the highest surface seen between the open fingers the TCP closes, at most half that surface's height [m]",
        ge=0.0,
        le=0.1,
    )
    min_tcp_height_m: float = setting(
        0.012, help="lowest TCP height above the table [m]; the Franka finger pads reach 9.5 mm below the TCP", ge=0.0, le=0.1
    )
    depth_window_px: int = setting(4, help="radius of the window for the median grasp depth [px]", ge=1, le=50)
    centring_max_shift_m: float = setting(
        0.02,
        help="farthest the grasp may slide along the closing axis to centre the open fingers on what they close on [m]; 0: never",
        ge=0.0,
        le=0.05,
    )
    force_n: float = setting(20.0, help="grasp force [N], at most the hand's continuous force", gt=0.0, le=FRANKA_HAND.continuous_force_n)
    success_min_width_m: float = setting(
        0.003, help="finger width after the lift above which the object is held [m]", ge=0.0, le=FRANKA_HAND.max_width_m
    )
    hold_s: float = setting(1.0, help="pause at the lift height before judging the outcome [s]", ge=0.0, le=10.0)
    min_lift_m: float = setting(
        0.05, help="in simulation: how far above its rest height the object must be, after the hold [m]", gt=0.0, le=0.4
    )


@dataclass(frozen=True, kw_only=True)
class WorkcellConfig:
    """The whole workcell."""

    name: str = setting("sim", help="workcell name, recorded in every session")
    robot: RobotConfig = field(default_factory=RobotConfig)
    camera: CameraConfig = field(default_factory=CameraConfig.default("sim"))
    driver: DriverConfig = field(default_factory=DriverConfig.default("mock"))
    predictor: PredictorConfig = field(default_factory=PredictorConfig.default(DEFAULT_PREDICTOR))
    table: TableConfig = field(default_factory=TableConfig)
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    grasp: GraspConfig = field(default_factory=GraspConfig)
    handeye: HandEyeConfig = field(default_factory=HandEyeConfig)
    base_dir: str = setting(
        "", help="folder that the workcell's relative paths resolve against: the workcell file's; empty: the current folder"
    )

    def resolve(self, path: str) -> Path:
        """Resolve a path from this workcell against :attr:`base_dir` (empty: the current folder)."""
        candidate = Path(path).expanduser()
        return candidate if candidate.is_absolute() else Path(self.base_dir or Path.cwd()) / candidate


def apply_override(raw: dict[str, Any], assignment: str) -> None:
    """Apply one ``KEY=VALUE`` override to raw workcell data, in place.

    Args:
        raw: Raw workcell data (nested dicts).
        assignment: ``dotted.key=value``; the value is parsed as YAML (``0.3``, ``true``, ``[1, 2]``).

    Raises:
        ConfigError: The assignment has no ``=`` or its key walks through a non-mapping.
    """
    key, sep, text = assignment.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError("<command line>", "--set", f"expected KEY=VALUE, got {assignment!r}")
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    node = raw
    parts = key.split(".")
    for part in parts[:-1]:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise ConfigError("<command line>", key, f"'{part}' is not a section")
        node = child
    node[parts[-1]] = value


def select_backend(raw: dict[str, Any], section: str, name: str) -> None:
    """Make ``section`` use backend ``name``, keeping its settings only if the type is unchanged."""
    current = raw.get(section)
    if isinstance(current, dict) and current.get("type", None) in (name, None):
        current["type"] = name
    else:
        raw[section] = {"type": name}


def default_raw() -> dict[str, Any]:
    """The built-in workcell as plain data."""
    return to_plain(WorkcellConfig())


def read_workcell_file(config_path: Path) -> dict[str, Any]:
    """A workcell file's own keys, read once (a pipe gives its data only once).

    Raises:
        ConfigError: The file is unreadable, not YAML, or not a mapping of sections.
    """
    doc = load_yaml_file(config_path)
    if not isinstance(doc, dict):
        raise ConfigError(str(config_path), "", "a workcell file must be a mapping of sections")
    return doc


def build_raw(
    config_path: Path | None,
    overrides: list[str],
    backends: dict[str, str | None],
    *,
    doc: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Merge a workcell file and command-line overrides into raw data.

    Args:
        config_path: A workcell YAML, or ``None`` for the built-in simulated workcell.
        overrides: ``KEY=VALUE`` strings from ``--set``.
        backends: Section name to backend name from ``--driver``/``--camera``/``--predictor``
            (``None`` values are ignored).
        doc: The file's keys, where :func:`read_workcell_file` has read them already (not read again).

    Returns:
        Raw data ready for :func:`load_workcell`: relative paths from the file resolve next to it
        (``base_dir``), and those from ``overrides`` are made absolute against the current folder.
    """
    if config_path is None:
        raw: dict[str, Any] = {"base_dir": str(Path.cwd())}
    else:
        raw = copy.deepcopy(doc if doc is not None else read_workcell_file(config_path))
        raw.setdefault("base_dir", str(Path(config_path).resolve().parent))
    for section, name in backends.items():
        if name is not None:
            select_backend(raw, section, name)
    for assignment in overrides:
        apply_override(raw, assignment)
    for assignment in overrides:
        _anchor_to_cwd(raw, assignment.partition("=")[0].strip())
    return raw


def _anchor_to_cwd(raw: dict[str, Any], key: str) -> None:
    """Make the relative path at ``key`` absolute against the current folder, if it names a file."""
    field = field_at(WorkcellConfig, raw, key)
    if field is None or not field.metadata.get("path"):
        return
    *sections, name = key.split(".")
    node = raw
    for section in sections:
        node = node[section]
    value = node[name]
    if isinstance(value, str) and value and not Path(value).expanduser().is_absolute():
        node[name] = str(Path.cwd() / value)


def load_workcell(raw: dict[str, Any], source: str) -> WorkcellConfig:
    """Validate raw workcell data.

    Args:
        raw: Data from :func:`build_raw` (or a session snapshot).
        source: What to name in error messages (the workcell file, or ``<defaults>``).

    Returns:
        The workcell.

    Raises:
        ConfigError: Naming the source and the key.
    """
    return load(WorkcellConfig, raw, source)
