"""The workcell inside franky-sim's MuJoCo world: table, every object of the session, the camera.

franky-sim builds its scene as an MJCF element tree that may be extended before it starts. The
table top is the base frame's z = table height, the floor is lowered under it, and the camera is
the calibrated Kinect. The model is compiled once, so every object of the session is in it from
the start: the ones not on the table are *parked* far away, weightless (gravity compensation)
and without contacts, and :class:`ObjectSlots` swaps them in and out at run time.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.geometry.calibration_file import Calibration
from rtgrasp_robot.objects.object_set import ObjectSpec
from rtgrasp_robot.sim.hand_rules import solimp_attr, solref_attr
from rtgrasp_robot.sim.mjcf import TABLE_HALF_M, camera_element, part_geoms, part_of_geom, part_volume_m3

FLOOR_DEPTH_M = 0.75
"""How far the floor lies below the table top [m]."""
PARK_ORIGIN_M = (-3.0, -3.0, 1.0)
PARK_SPACING_M = 0.5
TABLE_GEOM = "table"
CAMERA = "kinect"


def _vec(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def park_position_m(index: int) -> NDArray[np.float64]:
    """Where object ``index`` waits while it is not on the table: a grid far behind the robot [m]."""
    row, column = divmod(index, 8)
    return np.array(PARK_ORIGIN_M) + [column * PARK_SPACING_M, -row * PARK_SPACING_M, 0.0]


FINGER_BODIES = ("left_finger", "right_finger")
"""franky-sim's Franka Hand finger bodies (their names end so, after the robot's prefix)."""


def object_body_name(index: int) -> str:
    """The MuJoCo body (and free joint) of object ``index``."""
    return f"object{index}"


def scene_part_of_geom(name: str) -> int | None:
    """The part index of an object geom :func:`extend_scene` named (``None``: not one)."""
    _, _, local = name.partition("_")
    return part_of_geom(local)


def stiffen_fingers(worldbody: ET.Element) -> None:
    """Give franky-sim's finger limits and pads the stiff contacts of
    :mod:`rtgrasp_robot.sim.hand_rules`, as the mock world's hand has.

    The fingers keep franky-sim's own armature: its gripper controller (a PD law on the finger
    joints) is tuned for it, and a heavier finger rings under that law, so a gripper move took so
    long to settle that the bridge's next request expired (toothpaste_box, 3 of 5 trials).
    """
    for body in worldbody.iter("body"):
        if not (body.get("name") or "").endswith(FINGER_BODIES):
            continue
        for joint in body.findall("joint"):
            joint.set("solreflimit", solref_attr())
            joint.set("solimplimit", solimp_attr())
        for geom in body.findall("geom"):
            if geom.get("class") != "visual":
                geom.set("solref", solref_attr())
                geom.set("solimp", solimp_attr())


def extend_scene(
    scene: ET.Element,
    worldbody: ET.Element,
    objects: list[ObjectSpec],
    base_T_table: NDArray[np.float64],
    calibration: Calibration,
) -> None:
    """Add the workcell to franky-sim's scene tree (before the simulator starts).

    Args:
        scene: The ``<mujoco>`` root (``MujocoSimulator.scene``).
        worldbody: Its ``<worldbody>`` (``MujocoSimulator.worldbody``).
        objects: Every object the session may place, parked.
        base_T_table: Table pose; its origin is on the top surface [m].
        calibration: Where the camera is and how it images.
    """
    option = scene.find("option")
    if option is None:
        option = ET.SubElement(scene, "option")
    # Stable friction grasps, as in the mock world: elliptic cones, a high impedance ratio.
    option.set("cone", "elliptic")
    option.set("impratio", "10")
    visual = scene.find("visual")
    if visual is None:
        visual = ET.SubElement(scene, "visual")
    k = calibration.intrinsics
    ET.SubElement(visual, "global", offwidth=str(k.width_px), offheight=str(k.height_px))
    ET.SubElement(visual, "map", znear="0.02", zfar="6")

    table_top = np.asarray(base_T_table)[:3, 3]
    for geom in worldbody.findall("geom"):
        if geom.get("type") == "plane":  # franky-sim's ground plane: the floor, under the table
            geom.set("pos", _vec((0.0, 0.0, table_top[2] - FLOOR_DEPTH_M)))
    table_pos = table_top - [0.0, 0.0, TABLE_HALF_M[2]]
    ET.SubElement(
        worldbody,
        "geom",
        name=TABLE_GEOM,
        type="box",
        pos=_vec(table_pos),
        size=_vec(TABLE_HALF_M),
        rgba="0.74 0.64 0.50 1",
        friction="0.8 0.005 0.0001",
    )
    worldbody.append(ET.fromstring(camera_element(calibration)))  # named CAMERA
    for index, obj in enumerate(objects):
        # gravcomp in the XML, not only at run time: MuJoCo applies it only if the model had some when compiled
        body = ET.SubElement(worldbody, "body", name=object_body_name(index), pos=_vec(park_position_m(index)), gravcomp="1")
        ET.SubElement(body, "freejoint", name=object_body_name(index))
        volumes = [part_volume_m3(p) for p in obj.shape]
        for i, (part, volume) in enumerate(zip(obj.shape, volumes)):
            for xml in part_geoms(part, i, obj.mass_kg * volume / sum(volumes), obj.rgba):
                geom = ET.fromstring(xml)
                geom.set("name", f"{object_body_name(index)}_{geom.get('name')}")
                body.append(geom)
    stiffen_fingers(worldbody)


@dataclass
class _Slot:
    body: int
    qpos: int
    dof: int
    geoms: list[int]
    contype: list[int]
    conaffinity: list[int]


class ObjectSlots:
    """Moves the session's objects between the table and their parking places in a live model.

    Args:
        model: The compiled ``MjModel`` (franky-sim's, after start).
        data: Its ``MjData``.
        count: How many objects :func:`extend_scene` added.
    """

    def __init__(self, model, data, count: int) -> None:
        import mujoco

        self._mj = mujoco
        self.model, self.data = model, data
        self.slots: list[_Slot] = []
        for index in range(count):
            name = object_body_name(index)
            body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]
            self.slots.append(
                _Slot(
                    body,
                    int(model.jnt_qposadr[joint]),
                    int(model.jnt_dofadr[joint]),
                    geoms,
                    [int(model.geom_contype[g]) for g in geoms],
                    [int(model.geom_conaffinity[g]) for g in geoms],
                )
            )
            self._park(index)
        self.active: int | None = None

    def _park(self, index: int) -> None:
        slot = self.slots[index]
        m, d = self.model, self.data
        m.body_gravcomp[slot.body] = 1.0
        for g in slot.geoms:
            m.geom_contype[g] = 0
            m.geom_conaffinity[g] = 0
        d.qpos[slot.qpos : slot.qpos + 3] = park_position_m(index)
        d.qpos[slot.qpos + 3 : slot.qpos + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[slot.dof : slot.dof + 6] = 0.0

    def place(self, index: int, base_T_object: NDArray[np.float64]) -> None:
        """Park the object on the table, if any, and put object ``index`` at ``base_T_object``."""
        if not 0 <= index < len(self.slots):
            raise ValueError(f"object index {index} is not in this scene (0..{len(self.slots) - 1})")
        if self.active is not None:
            self._park(self.active)
        slot = self.slots[index]
        m, d = self.model, self.data
        m.body_gravcomp[slot.body] = 0.0
        for g, contype, conaffinity in zip(slot.geoms, slot.contype, slot.conaffinity):
            m.geom_contype[g] = contype
            m.geom_conaffinity[g] = conaffinity
        quat = np.zeros(4)
        self._mj.mju_mat2Quat(quat, np.ascontiguousarray(base_T_object[:3, :3]).reshape(-1))
        d.qpos[slot.qpos : slot.qpos + 3] = base_T_object[:3, 3]
        d.qpos[slot.qpos + 3 : slot.qpos + 7] = quat
        d.qvel[slot.dof : slot.dof + 6] = 0.0
        self.active = index

    def speed_m_s(self) -> float:
        """Linear speed of the object on the table [m/s] (0 without one)."""
        if self.active is None:
            return 0.0
        dof = self.slots[self.active].dof
        return float(np.linalg.norm(self.data.qvel[dof : dof + 3]))

    def pose(self) -> NDArray[np.float64] | None:
        """``base_T_object`` of the object on the table, if there is one."""
        if self.active is None:
            return None
        body = self.slots[self.active].body
        pose = np.eye(4)
        pose[:3, :3] = self.data.xmat[body].reshape(3, 3)
        pose[:3, 3] = self.data.xpos[body]
        return pose
