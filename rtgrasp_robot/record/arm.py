"""The arm in a trial log: the robot's URDF through Rerun's URDF support, posed by Pinocchio.

Rerun's URDF loader turns the URDF into static entities, each link's geometry in the frame
named after the link. :class:`ArmModel` poses them: every joint's ``parent_link_T_child_link``
with its two frame names, statically at the trial's start (``<arm>/tf_static``), and for the
movable joints over ``robot_time``, sent column-wise, one ``send_columns`` per joint, at
``<arm>/joints/<joint name>``. The static pose comes from Pinocchio on the same URDF; the
motions' transforms from each joint's URDF origin and axis, all of a joint's samples in one numpy
expression (a Python loop of Pinocchio calls per sample was most of the log stage; Rerun's own URDF
maths took about 1 ms a joint, mostly turning its lists into arrays); the fingers from the gripper width.

A file holds two arms: :data:`~rtgrasp_robot.record.entities.ARM_EXECUTED`, what the robot
did, and :data:`~rtgrasp_robot.record.entities.ARM_PLANNED`, a translucent ghost that follows
the plan, whose frames carry the prefix ``planned/`` so the two trees stay apart. Hiding
either entity in the viewer toggles it.

The arms are drawn with the URDF's collision geometry: the Panda's visual meshes, 10 MB of
Collada, would add about 7 MB to every trial's file, while both arms' collision meshes add
about 0.4 MB. Poses are thinned to one per :data:`ARM_PERIOD_S`, which the eye cannot tell
from the 1 kHz record.
"""

from __future__ import annotations

import math
import tempfile
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import MissingExtraError
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.robot.model import FINGER_OPEN_M

if TYPE_CHECKING:
    from rtgrasp_robot.robot.model import RobotModel

ARM_PERIOD_S = 0.02
"""Spacing of the logged arm poses [s] (50 Hz)."""
STATIC_POSES_KEPT = 8
"""How many start poses' static columns an :class:`ArmModel` keeps (two arms each)."""
PLANNED_FRAME_PREFIX = "planned/"
GHOST_RGBA = (80, 160, 255, 70)
ARM_RGBA = (200, 200, 205, 255)
WORLD_FRAME = f"tf#/{E.WORLD}"
"""Rerun's implicit frame of the ``world`` entity (the robot base)."""
PACKAGE_SCHEME = "package://"

_warned: set[str] = set()


def _rr():
    import rerun as rr

    return rr


def drawable_urdf(urdf_path: Path, package_dirs: list[str], rgba: tuple[int, int, int, int]) -> str:
    """The URDF's text, drawn with its collision geometry in one colour, mesh paths absolute.

    Each link's ``<visual>`` elements are dropped and its ``<collision>`` elements become
    ``<visual>`` ones with the material ``rgba``, so Rerun's loader logs the light collision
    meshes once, coloured.

    Args:
        urdf_path: The URDF file.
        package_dirs: Folders that ``package://NAME/...`` paths resolve against.
        rgba: The colour in sRGB, 0-255 per channel (alpha 255 is opaque).

    Raises:
        FileNotFoundError: A collision mesh is not installed.
    """
    root = ET.parse(urdf_path).getroot()
    color = " ".join(f"{c:.4f}" for c in (*(_linear(c / 255) for c in rgba[:3]), rgba[3] / 255))
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
        for collision in link.findall("collision"):
            collision.tag = "visual"
            ET.SubElement(ET.SubElement(collision, "material", name=f"rtgrasp_{color}"), "color", rgba=color)
    for mesh in root.iter("mesh"):
        mesh.set("filename", str(_mesh_file(mesh.get("filename", ""), urdf_path, package_dirs)))
    return ET.tostring(root, encoding="unicode")


def _linear(srgb: float) -> float:
    """An sRGB channel in [0, 1] as linear light: Rerun's loader reads URDF colours as linear."""
    return srgb / 12.92 if srgb <= 0.04045 else ((srgb + 0.055) / 1.055) ** 2.4


def _mesh_file(uri: str, urdf_path: Path, package_dirs: list[str]) -> Path:
    if uri.startswith(PACKAGE_SCHEME):
        relative = uri[len(PACKAGE_SCHEME) :]
        candidates = [Path(d) / relative for d in package_dirs]
    else:
        path = Path(uri.removeprefix("file://"))
        candidates = [path if path.is_absolute() else urdf_path.parent / path]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    raise FileNotFoundError(f"mesh '{uri}' of {urdf_path.name} is not installed")


@dataclass(frozen=True)
class _Joint:
    """A URDF joint and the Pinocchio frames of its two links."""

    name: str
    parent_link: str
    child_link: str
    parent_frame_id: int
    child_frame_id: int
    kind: str
    """``"fixed"``, ``"revolute"`` (an arm joint) or ``"prismatic"`` (a finger)."""


@dataclass(frozen=True)
class JointAxis:
    """A moving URDF joint's fixed part: ``parent_link_T_joint`` and the axis it turns about or slides along.

    Attributes:
        origin_m: The joint origin's translation in the parent link (3,) [m].
        origin_xyzw: Its rotation as a quaternion ``xyzw`` (4,).
        origin_rotation: The same rotation as a matrix (3, 3).
        axis: The unit axis in the joint frame (3,).
        prismatic: Whether it slides (else it turns).
        turn_xyzw: ``origin_xyzw`` times the pure quaternion of ``axis`` (4,): a turn by ``a``
            is then ``sin(a/2) turn_xyzw + cos(a/2) origin_xyzw``.
    """

    origin_m: NDArray[np.float64]
    origin_xyzw: NDArray[np.float64]
    origin_rotation: NDArray[np.float64]
    axis: NDArray[np.float64]
    prismatic: bool
    turn_xyzw: NDArray[np.float64]

    @classmethod
    def of(cls, joint: Any) -> JointAxis:
        """The fixed part of a ``rerun.urdf.UrdfJoint``."""
        roll, pitch, yaw = joint.origin_rpy
        xyzw = quaternion_product(
            _axis_quaternion(np.array([0.0, 0.0, 1.0]), np.array([yaw])),
            quaternion_product(
                _axis_quaternion(np.array([0.0, 1.0, 0.0]), np.array([pitch])),
                _axis_quaternion(np.array([1.0, 0.0, 0.0]), np.array([roll])),
            ),
        )[0]
        axis = np.asarray(joint.axis, dtype=float)
        axis = axis / np.linalg.norm(axis)
        turn = quaternion_product(xyzw[None], np.append(axis, 0.0)[None])[0]
        return cls(np.asarray(joint.origin_xyz, dtype=float), xyzw, _rotation_matrix(xyzw), axis, joint.joint_type == "prismatic", turn)

    def transforms(self, values: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``parent_link_T_child_link`` at each joint value (N,) [rad, or m when prismatic]:
        translations (N, 3) [m] and quaternions ``xyzw`` (N, 4)."""
        values = np.asarray(values, dtype=float)
        n = len(values)
        if self.prismatic:
            translation = self.origin_m + np.outer(values, self.origin_rotation @ self.axis)
            return translation, np.tile(self.origin_xyzw, (n, 1))
        half = values / 2
        return np.tile(self.origin_m, (n, 1)), np.outer(np.sin(half), self.turn_xyzw) + np.outer(np.cos(half), self.origin_xyzw)


def quaternion_product(a: NDArray, b: NDArray) -> NDArray[np.float64]:
    """Hamilton products ``a b`` of quaternions ``xyzw`` (N, 4) or (1, 4), row by row."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def _axis_quaternion(axis: NDArray, angles_rad: NDArray) -> NDArray[np.float64]:
    """Quaternions ``xyzw`` (N, 4) of turns by ``angles_rad`` (N,) about a unit ``axis`` (3,)."""
    half = np.asarray(angles_rad, dtype=float)[:, None] / 2
    return np.hstack([np.sin(half) * axis, np.cos(half)])


def _rotation_matrix(xyzw: NDArray) -> NDArray[np.float64]:
    x, y, z, w = xyzw
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


class ArmModel:
    """The arm's geometry for Rerun and its link transforms from Pinocchio.

    Args:
        name: Robot model name (``"panda"``, ``"fr3"``).
        urdf_path: The robot's URDF.
        package_dirs: Folders that its ``package://`` mesh paths resolve against.

    Raises:
        FileNotFoundError: A mesh the URDF names is not installed.
    """

    def __init__(self, name: str, urdf_path: Path, package_dirs: list[str]) -> None:
        import pinocchio as pin
        from rerun.urdf import UrdfTree

        self.name = name
        self._chunks: dict[str, list[Any]] = {}
        self._static: dict[tuple[str, tuple[float, ...], float], Any] = {}
        with tempfile.TemporaryDirectory() as tmp:
            for arm, rgba in ((E.ARM_EXECUTED, ARM_RGBA), (E.ARM_PLANNED, GHOST_RGBA)):
                drawable = Path(tmp) / f"{arm.replace('/', '_')}.urdf"
                drawable.write_text(drawable_urdf(Path(urdf_path), package_dirs, rgba))
                tree = UrdfTree.from_file_path(drawable, frame_prefix=self.frame(arm, ""))
                stream = tree.stream(include_joint_transforms=False)
                self._chunks[arm] = [c.with_entity_path(f"/{arm}{c.entity_path}") for c in stream]
        self.root_link = tree.root_link().name
        self.model = pin.buildModelFromUrdf(str(urdf_path))
        self.data = self.model.createData()
        self.joints = [
            _Joint(
                j.name, j.parent_link, j.child_link, self.model.getFrameId(j.parent_link), self.model.getFrameId(j.child_link), j.joint_type
            )
            for j in tree.joints()
        ]
        self._q_index = {j.name: self.model.joints[self.model.getJointId(j.name)].idx_q for j in self.joints if j.kind != "fixed"}
        self._axes = {j.name: JointAxis.of(j) for j in tree.joints() if j.joint_type in ("revolute", "continuous", "prismatic")}

    def frame(self, arm: str, link: str) -> str:
        """The Rerun frame name of ``link`` in ``arm``."""
        return f"{PLANNED_FRAME_PREFIX}{link}" if arm == E.ARM_PLANNED else link

    def log_static(self, rec: Any, q_rad: NDArray, gripper_width_m: float) -> None:
        """Log both arms statically: geometry, base on ``world``, and every joint at a pose.

        Args:
            rec: The recording.
            q_rad: Arm joint positions the arms show outside their motion (7,) [rad].
            gripper_width_m: Gripper opening they show there [m].
        """
        rr = _rr()
        for arm, chunks in self._chunks.items():
            rec.send_chunks(chunks)
            rec.log(f"{arm}/mount", rr.Transform3D(parent_frame=WORLD_FRAME, child_frame=self.frame(arm, self.root_link)), static=True)
            rec.send_columns(f"{arm}/tf_static", indexes=[], columns=self._static_columns(arm, q_rad, gripper_width_m))

    def _static_columns(self, arm: str, q_rad: NDArray, gripper_width_m: float) -> Any:
        """Every joint's transform at one pose, as ``Transform3D`` columns; the columns of the last
        :data:`STATIC_POSES_KEPT` poses are kept (each trial starts at home)."""
        key = (arm, tuple(np.asarray(q_rad, dtype=float).tolist()), float(gripper_width_m))
        columns = self._static.pop(key, None)
        if columns is None:
            transforms = self.link_transforms(np.asarray(q_rad, dtype=float)[None], np.array([gripper_width_m]))
            columns = self._columns(arm, self.joints, transforms)
        self._static[key] = columns  # last, as the most recently used
        while len(self._static) > STATIC_POSES_KEPT:
            del self._static[next(iter(self._static))]
        return columns

    def link_transforms(self, q_rad: NDArray, gripper_width_m: NDArray, kind: str | None = None) -> dict[str, tuple[NDArray, NDArray]]:
        """``parent_link_T_child_link`` of the URDF's joints at each sample, by Pinocchio.

        Args:
            q_rad: Arm joint positions (N, 7) [rad].
            gripper_width_m: Gripper opening at each sample (N,) [m]; each finger moves half.
            kind: Only the joints of this kind (``"revolute"``, ``"prismatic"``); default: all.

        Returns:
            Joint name to translations (N, 3) [m] and quaternions ``xyzw`` (N, 4).
        """
        import pinocchio as pin

        n = len(q_rad)
        joints = [j for j in self.joints if kind in (None, j.kind)]
        out = {j.name: (np.empty((n, 3)), np.empty((n, 4))) for j in joints}
        arm_q = [self._q_index[j.name] for j in self.joints if j.kind == "revolute"]
        finger_q = [self._q_index[j.name] for j in self.joints if j.kind == "prismatic"]
        q = pin.neutral(self.model)
        for i in range(n):
            q[arm_q] = q_rad[i]
            q[finger_q] = gripper_width_m[i] / 2
            pin.framesForwardKinematics(self.model, self.data, q)
            for j in joints:
                parent_T_child = self.data.oMf[j.parent_frame_id].actInv(self.data.oMf[j.child_frame_id])
                translations, quaternions = out[j.name]
                translations[i] = parent_T_child.translation
                quaternions[i] = pin.Quaternion(parent_T_child.rotation).coeffs()
        return out

    def send(self, rec: Any, arm: str, times_s: NDArray, q_rad: NDArray) -> None:
        """Send the arm joints' transforms at robot times (N,) [s] for positions (N, 7) [rad]."""
        width_m = np.full(len(times_s), 2 * FINGER_OPEN_M)
        self._send(rec, arm, "revolute", times_s, np.asarray(q_rad, dtype=float), width_m)

    def send_fingers(self, rec: Any, arm: str, times_s: NDArray, width_m: NDArray) -> None:
        """Send the finger joints' transforms at robot times (N,) [s] for gripper openings (N,) [m]."""
        q_rad = np.zeros((len(times_s), sum(j.kind == "revolute" for j in self.joints)))
        self._send(rec, arm, "prismatic", times_s, q_rad, np.asarray(width_m, dtype=float))

    def _send(self, rec: Any, arm: str, kind: str, times_s: NDArray, q_rad: NDArray, width_m: NDArray) -> None:
        """One ``send_columns`` per joint of ``kind``, its transforms computed for all samples at
        once from the joint's URDF origin and axis (they agree with Rerun's URDF maths and
        Pinocchio's, ``tests/record/test_arm.py``)."""
        rr = _rr()
        arm_joints = [j for j in self.joints if j.kind == "revolute"]
        time_column = rr.TimeColumn(E.ROBOT_TIME, duration=times_s)
        for j in (j for j in self.joints if j.kind == kind):
            values = q_rad[:, arm_joints.index(j)] if kind == "revolute" else width_m / 2  # each finger moves half
            translation, quaternion = self._axes[j.name].transforms(values)
            frames = (self.frame(arm, j.parent_link), self.frame(arm, j.child_link))
            rec.send_columns(
                f"{arm}/joints/{j.name}",
                indexes=[time_column],
                columns=transform_columns(translation, quaternion_xyzw=quaternion, parent_frame=frames[0], child_frame=frames[1]),
            )

    def _columns(self, arm: str, joints: list[_Joint], transforms: dict[str, tuple[NDArray, NDArray]]) -> Any:
        """``Transform3D`` columns of ``joints``, one joint after another, with their frame names."""
        rr = _rr()
        n = len(next(iter(transforms.values()))[0])
        return rr.Transform3D.columns(
            translation=np.concatenate([transforms[j.name][0] for j in joints]),
            quaternion=np.concatenate([transforms[j.name][1] for j in joints]),
            parent_frame=[self.frame(arm, j.parent_link) for j in joints for _ in range(n)],
            child_frame=[self.frame(arm, j.child_link) for j in joints for _ in range(n)],
        )


class _ArrowBatch:
    """An Arrow array with its component descriptor: Rerun's ``ComponentBatchLike``."""

    def __init__(self, descriptor: Any, array: Any) -> None:
        self._descriptor, self._array = descriptor, array

    def component_descriptor(self) -> Any:
        return self._descriptor

    def as_arrow_array(self) -> Any:
        return self._array


@lru_cache(maxsize=1)
def _transform_layout() -> dict[str, tuple[Any, Any]]:
    """Each ``Transform3D`` column's descriptor and Arrow type, as ``Transform3D.columns`` makes them."""
    rr = _rr()
    reference = rr.Transform3D.columns(
        translation=np.zeros((1, 3)), quaternion=np.zeros((1, 4)), mat3x3=np.eye(3)[None], parent_frame=["a"], child_frame=["b"]
    )
    return {str(c.descriptor.component): (c.descriptor, c.component_batch.as_arrow_array().type) for c in reference}


def transform_columns(
    translation: NDArray,
    *,
    quaternion_xyzw: NDArray | None = None,
    rotation: NDArray | None = None,
    parent_frame: str | None = None,
    child_frame: str | None = None,
) -> Any:
    """``Transform3D`` columns of one row per transform: the columns ``rr.Transform3D.columns``
    makes from the same values (``tests/record/test_arm.py``), built straight as Arrow arrays
    (its generic conversion was most of the cost of logging the arm).

    Args:
        translation: Translations (N, 3) [m].
        quaternion_xyzw: Rotations as quaternions (N, 4), or
        rotation: as matrices (N, 3, 3).
        parent_frame: The frame every row transforms into (``None``: the entity's own).
        child_frame: The frame every row transforms from (``None``: the entity's own).
    """
    import pyarrow as pa

    rr = _rr()
    layout = _transform_layout()
    n = len(translation)
    offsets = np.arange(n + 1, dtype=np.int32)
    fixed = [("Transform3D:translation", np.asarray(translation))]
    if quaternion_xyzw is not None:
        fixed.append(("Transform3D:quaternion", np.asarray(quaternion_xyzw)))
    if rotation is not None:
        fixed.append(("Transform3D:mat3x3", np.swapaxes(np.asarray(rotation), 1, 2)))  # Rerun stores matrices column by column
    columns = []
    for name, values in fixed:
        descriptor, kind = layout[name]
        flat = pa.array(np.ascontiguousarray(values, dtype=np.float32).reshape(-1), type=kind.value_type)
        columns.append(
            rr.ComponentColumn(descriptor, _ArrowBatch(descriptor, pa.FixedSizeListArray.from_arrays(flat, type=kind)), offsets=offsets)
        )
    for name, frame in (("Transform3D:child_frame", child_frame), ("Transform3D:parent_frame", parent_frame)):
        if frame is not None:
            descriptor, kind = layout[name]
            columns.append(rr.ComponentColumn(descriptor, _ArrowBatch(descriptor, pa.array([frame] * n, type=kind)), offsets=offsets))
    return rr.ComponentColumnList(columns)


@lru_cache(maxsize=4)
def _arm_model(name: str, urdf_path: str) -> ArmModel:
    from rtgrasp_robot.robot.model import DESCRIPTIONS

    return ArmModel(name, Path(urdf_path), DESCRIPTIONS[name].package_dirs())


def load_arm(robot: RobotModel) -> ArmModel | None:
    """The :class:`ArmModel` of ``robot`` (built once per process), or ``None`` with a warning.

    A robot whose description or meshes are not installed is logged without an arm; the
    warning comes once per robot and process.
    """
    try:
        return _arm_model(robot.name, str(robot.urdf_path))
    except (FileNotFoundError, ET.ParseError, MissingExtraError) as err:
        if robot.name not in _warned:
            _warned.add(robot.name)
            warnings.warn(f"trial logs show no arm: {err}", stacklevel=2)
        return None


def thin(times_s: NDArray, period_s: float = ARM_PERIOD_S) -> NDArray[np.intp]:
    """Indices of the first sample in each ``period_s`` bin of sorted times, and the last [s]."""
    if len(times_s) == 0:
        return np.arange(0)
    bins = np.floor((np.asarray(times_s) - times_s[0]) / period_s)
    keep = np.flatnonzero(np.diff(bins, prepend=-1.0) > 0)
    return np.union1d(keep, [len(times_s) - 1])


def finger_samples(event_times_s: NDArray, widths_m: NDArray, period_s: float = ARM_PERIOD_S) -> tuple[NDArray, NDArray]:
    """Robot times and gripper openings to pose the fingers at [s, m].

    The opening is linear between each gripper event's start and end (``event_times_s`` and
    ``widths_m`` hold both, in order) and still in between, so the fingers are sampled every
    ``period_s`` inside the events only.
    """
    inside = [
        start + period_s * np.arange(math.ceil((end - start) / period_s - 1e-6))
        for start, end in zip(event_times_s[::2], event_times_s[1::2])
    ]
    times_s = np.unique(np.concatenate([np.asarray(event_times_s, dtype=float), *inside]))
    return times_s, np.interp(times_s, event_times_s, widths_m)
