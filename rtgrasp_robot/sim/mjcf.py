"""MJCF for the simulated workcell: a table, one object from its primitives, a Franka hand, a camera.

The world frame is the robot's base frame. The hand is a free body welded to a mocap target that
is placed at the TCP (z along the approach, y along the closing axis, as ``panda_hand_tcp``).
A mocap body itself has no velocity, so friction could not drag an object with it; the welded
hand is dynamic and can. Its two fingers slide along y and are driven by force-limited position
servos, so they press with the grasp force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np
from franka_bridge.facts import FRANKA_HAND
from numpy.typing import NDArray

from rtgrasp_robot.geometry.board import BoardConfig, board_image
from rtgrasp_robot.geometry.calibration_file import Calibration
from rtgrasp_robot.objects.object_set import BoxPart, CylinderPart, HollowCylinderPart, ObjectSpec, PartSpec, SpherePart
from rtgrasp_robot.sim.hand_rules import FINGER_ARMATURE_KG, solimp_attr, solref_attr

TABLE_HALF_M = (0.6, 0.8, 0.02)
PALM_HALF_M = (0.03, 0.10, 0.029)
PALM_CENTRE_Z_M = -0.074  # the hand body spans 0.1034 m above the TCP down to where the fingers start
FINGER_HALF_M = (0.009, 0.006, 0.0225)
FINGER_CENTRE_Z_M = -0.013  # pads reach 9.5 mm past the TCP along the approach, as the Franka Hand URDF's do
FINGER_MASS_KG = 0.05
HAND_MASS_KG = 0.73
FINGER_TRAVEL_M = FRANKA_HAND.finger_travel_m
FINGER_DAMPING_NS_M = 200.0  # with a 20 N force limit the fingers close at about 0.1 m/s
FINGER_KP_N_M = 3000.0
PAD_FRICTION = (1.2, 0.01, 0.0002)
OBJECT_FRICTION = (1.0, 0.005, 0.0001)


def _vec(values) -> str:
    return " ".join(f"{float(v):.9g}" for v in values)


def _quat_wxyz(rotation: NDArray) -> NDArray:
    import mujoco

    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rotation, dtype=float).reshape(-1))
    return quat


WALL_SEGMENTS = 24
"""Boxes around a hollow cylinder's wall in MuJoCo (the wall is round to 0.9% of its radius)."""


def part_volume_m3(part: PartSpec) -> float:
    """Volume of a primitive part [m^3]."""
    if isinstance(part, HollowCylinderPart):
        inner = part.inner_radius_m
        return math.pi * (part.radius**2 - inner**2) * part.height + math.pi * inner**2 * part.floor
    if isinstance(part, BoxPart):
        return float(np.prod(part.size))
    if isinstance(part, CylinderPart):
        return math.pi * part.radius**2 * part.height
    if isinstance(part, SpherePart):
        return 4.0 / 3.0 * math.pi * part.radius**3
    raise TypeError(f"unsupported part {type(part).__name__}")


def geom_name(index: int, piece: int | None = None) -> str:
    """The MJCF name of part ``index``'s geom (``object_<index>``), or of one piece of a part
    built from several (``object_<index>_<piece>``); :func:`part_of_geom` reads it back."""
    return f"object_{index}" if piece is None else f"object_{index}_{piece}"


def part_of_geom(name: str) -> int | None:
    """The part index a geom named by :func:`geom_name` belongs to (``None``: not a part's geom)."""
    fields = name.split("_")
    if len(fields) < 2 or fields[0] != "object" or not fields[1].isdigit():
        return None
    return int(fields[1])


def _hollow_geoms(part: HollowCylinderPart, index: int, mass_kg: float, rgba) -> list[str]:
    """A hollow cylinder as a floor disc and :data:`WALL_SEGMENTS` wall boxes, the outer corners
    of neighbouring boxes meeting on the outer radius."""
    inner, x, y, z = part.inner_radius_m, *part.pos
    bottom = z - part.height / 2
    volume = part_volume_m3(part)
    floor_volume = math.pi * inner**2 * part.floor
    common = f'rgba="{_vec(rgba)}" friction="{_vec(OBJECT_FRICTION)}" solref="{solref_attr()}" solimp="{solimp_attr()}"'
    geoms = [
        (
            f'<geom name="{geom_name(index, 0)}" type="cylinder" size="{inner:.9g} {part.floor / 2:.9g}" '
            f'pos="{_vec((x, y, bottom + part.floor / 2))}" mass="{mass_kg * floor_volume / volume:.9g}" {common}/>'
        )
    ]
    half_chord = part.radius * math.tan(math.pi / WALL_SEGMENTS)
    wall_mass = mass_kg * (1 - floor_volume / volume) / WALL_SEGMENTS
    mid = part.radius - part.wall / 2
    for k in range(WALL_SEGMENTS):
        angle = 2 * math.pi * k / WALL_SEGMENTS
        pos = (x + mid * math.cos(angle), y + mid * math.sin(angle), z)
        quat = (math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2))
        geoms.append(
            f'<geom name="{geom_name(index, k + 1)}" type="box" size="{part.wall / 2:.9g} {half_chord:.9g} {part.height / 2:.9g}" '
            f'pos="{_vec(pos)}" quat="{_vec(quat)}" mass="{wall_mass:.9g}" {common}/>'
        )
    return geoms


def part_geoms(part: PartSpec, index: int, mass_kg: float, rgba) -> list[str]:
    """The MJCF ``geom`` elements of one part, named by :func:`geom_name`, with the stiff contacts
    of :mod:`rtgrasp_robot.sim.hand_rules`."""
    if isinstance(part, HollowCylinderPart):
        return _hollow_geoms(part, index, mass_kg, rgba)
    common = (
        f'name="{geom_name(index)}" pos="{_vec(part.pos)}" mass="{mass_kg:.9g}" rgba="{_vec(rgba)}" '
        f'friction="{_vec(OBJECT_FRICTION)}" solref="{solref_attr()}" solimp="{solimp_attr()}"'
    )
    if isinstance(part, BoxPart):
        return [f'<geom type="box" size="{_vec(np.array(part.size) / 2)}" {common}/>']
    if isinstance(part, SpherePart):
        return [f'<geom type="sphere" size="{part.radius:.9g}" {common}/>']
    if isinstance(part, CylinderPart):
        # a quaternion, not Euler angles, so the element reads the same under either compiler angle unit
        quat = {"x": "0.70710678 0 0.70710678 0", "y": "0.70710678 0.70710678 0 0", "z": "1 0 0 0"}[part.axis]
        return [f'<geom type="cylinder" size="{part.radius:.9g} {part.height / 2:.9g}" quat="{quat}" {common}/>']
    raise TypeError(f"unsupported part {type(part).__name__}")


def camera_element(calibration: Calibration) -> str:
    """A MuJoCo camera with the calibration's pose and pinhole intrinsics.

    MuJoCo cameras look along their -z with y up; the optical frame looks along +z with y down,
    so the two differ by a half turn about x. ``principalpixel`` is the principal point's offset
    from the image centre, with y up.
    """
    k = calibration.intrinsics
    T = calibration.base_T_camera
    rotation_mj = T[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    offset_u = k.cx_px - (k.width_px - 1) / 2
    offset_v = (k.height_px - 1) / 2 - k.cy_px
    return (
        f'<camera name="kinect" pos="{_vec(T[:3, 3])}" quat="{_vec(_quat_wxyz(rotation_mj))}" '
        f'resolution="{k.width_px} {k.height_px}" focalpixel="{k.fx_px:.9g} {k.fy_px:.9g}" '
        f'principalpixel="{offset_u:.9g} {offset_v:.9g}" sensorsize="1 1"/>'
    )


BOARD_TEXTURE = "board.png"
BOARD_PX_PER_SQUARE = 96
BOARD_MARGIN_SQUARES = 0.5


@dataclass(frozen=True)
class BoardPlacement:
    """A calibration board in the scene: on the hand (``parent_T_board`` is ``tcp_T_board``) or
    lying still (``parent_T_board`` is ``base_T_board``), as a flat textured plate.

    Attributes:
        board: The board.
        on_hand: Whether it moves with the TCP (rigidly: it is attached to the mocap target).
        parent_T_board: Its pose in the TCP or base frame, as a tuple of rows [m].
    """

    board: BoardConfig
    on_hand: bool
    parent_T_board: tuple[tuple[float, ...], ...]


def board_texture_png(board: BoardConfig) -> bytes:
    """The board's texture: the pattern with a white margin, :data:`BOARD_PX_PER_SQUARE` px per square."""
    import cv2

    margin_px = int(round(BOARD_MARGIN_SQUARES * BOARD_PX_PER_SQUARE))
    ok, png = cv2.imencode(".png", board_image(board, BOARD_PX_PER_SQUARE, margin_px=margin_px))
    if not ok:
        raise OSError("could not encode the board texture")
    return png.tobytes()


def _board_xml(placement: BoardPlacement) -> tuple[str, str]:
    """The board's asset and geom elements."""
    b = placement.board
    m = BOARD_MARGIN_SQUARES * b.square_m
    x0, y0, x1, y1 = -m, -m, b.width_m + m, b.height_m + m
    # A flat quad in the board frame, both windings so either side renders; the texture's first
    # row is the board's top edge (board y = 0).
    vertex = f"{x0} {y0} 0  {x1} {y0} 0  {x1} {y1} 0  {x0} {y1} 0"
    texcoord = "0 0  1 0  1 1  0 1"
    asset = (
        f'<texture name="board" type="2d" file="{BOARD_TEXTURE}"/>\n'
        '    <material name="board" texture="board" specular="0" shininess="0" reflectance="0" emission="0.35"/>\n'
        f'    <mesh name="board" vertex="{vertex}" texcoord="{texcoord}" face="0 1 2  0 2 3  0 2 1  0 3 2" inertia="shell"/>'
    )
    T = np.array(placement.parent_T_board)
    geom = (
        f'<geom name="board" type="mesh" mesh="board" material="board" pos="{_vec(T[:3, 3])}" '
        f'quat="{_vec(_quat_wxyz(T[:3, :3]))}" contype="0" conaffinity="0" mass="0.001"/>'
    )
    return asset, geom


def build_mjcf(
    obj: ObjectSpec | None,
    base_T_table: NDArray,
    calibration: Calibration,
    *,
    timestep_s: float = 0.002,
    table_rgba=(0.74, 0.64, 0.50, 1.0),
    board: BoardPlacement | None = None,
) -> str:
    """The workcell as an MJCF document.

    Args:
        obj: The object on the table (``None``: an empty table).
        base_T_table: Table pose; its origin is on the top surface [m].
        calibration: Where the camera is and how it images.
        timestep_s: Physics step [s].
        table_rgba: Table colour.
        board: A calibration board to show; its texture is the asset :data:`BOARD_TEXTURE`
            (:func:`board_texture_png`), which the caller passes to MuJoCo.

    Returns:
        The MJCF XML text.
    """
    board_asset, hand_board, world_board = "", "", ""
    if board is not None:
        board_asset, geom = _board_xml(board)
        if board.on_hand:
            hand_board = geom
        else:
            world_board = geom
    k = calibration.intrinsics
    table_pos = np.asarray(base_T_table)[:3, 3] - [0.0, 0.0, TABLE_HALF_M[2]]
    object_xml = ""
    if obj is not None:
        volumes = [part_volume_m3(p) for p in obj.shape]
        masses = [obj.mass_kg * v / sum(volumes) for v in volumes]
        geoms = "\n      ".join(g for i, (p, m) in enumerate(zip(obj.shape, masses)) for g in part_geoms(p, i, m, obj.rgba))
        object_xml = f"""
    <body name="object" pos="0 0 1">
      <freejoint name="object"/>
      {geoms}
    </body>"""
    fx, fy, fz = FINGER_HALF_M
    return f"""<mujoco model={quoteattr("rtgrasp-sim-" + (obj.name if obj else "empty"))}>
  <compiler angle="degree"/>
  <option timestep="{timestep_s:.9g}" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <visual>
    <global offwidth="{k.width_px}" offheight="{k.height_px}"/>
    <quality shadowsize="2048"/>
    <map znear="0.02" zfar="4"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.25 0.25 0.25" specular="0 0 0"/>
  </visual>
  <statistic extent="1.5" center="0.5 0 0.2"/>
  <asset>
    {board_asset}
  </asset>
  <worldbody>
    <light name="top" pos="0.5 -0.3 1.8" dir="-0.1 0.15 -1" diffuse="0.55 0.55 0.55" specular="0.05 0.05 0.05" castshadow="true"/>
    <geom name="table" type="box" pos="{_vec(table_pos)}" size="{_vec(TABLE_HALF_M)}" rgba="{_vec(table_rgba)}" friction="0.8 0.005 0.0001"/>
    {camera_element(calibration)}{object_xml}
    {world_board}
    <body name="hand_target" mocap="true" pos="0.3 0 0.5">{hand_board}</body>
    <body name="hand" pos="0.3 0 0.5" gravcomp="1">
      <freejoint name="hand"/>
      <geom name="palm" type="box" pos="0 0 {PALM_CENTRE_Z_M}" size="{_vec(PALM_HALF_M)}" mass="{HAND_MASS_KG}" rgba="0.9 0.9 0.9 1"/>
      <body name="finger_left" gravcomp="1">
        <joint name="finger_left" type="slide" axis="0 1 0" range="0 {FINGER_TRAVEL_M}" damping="{FINGER_DAMPING_NS_M}" armature="{FINGER_ARMATURE_KG}" solreflimit="{solref_attr()}" solimplimit="{solimp_attr()}"/>
        <geom name="pad_left" type="box" pos="0 {fy:.9g} {FINGER_CENTRE_Z_M}" size="{fx:.9g} {fy:.9g} {fz:.9g}" mass="{FINGER_MASS_KG}" condim="4" friction="{_vec(PAD_FRICTION)}" solref="{solref_attr()}" solimp="{solimp_attr()}" rgba="0.2 0.2 0.2 1"/>
      </body>
      <body name="finger_right" gravcomp="1">
        <joint name="finger_right" type="slide" axis="0 -1 0" range="0 {FINGER_TRAVEL_M}" damping="{FINGER_DAMPING_NS_M}" armature="{FINGER_ARMATURE_KG}" solreflimit="{solref_attr()}" solimplimit="{solimp_attr()}"/>
        <geom name="pad_right" type="box" pos="0 {-fy:.9g} {FINGER_CENTRE_Z_M}" size="{fx:.9g} {fy:.9g} {fz:.9g}" mass="{FINGER_MASS_KG}" condim="4" friction="{_vec(PAD_FRICTION)}" solref="{solref_attr()}" solimp="{solimp_attr()}" rgba="0.2 0.2 0.2 1"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="hand_to_target" body1="hand" body2="hand_target" solref="0.005 1" solimp="0.95 0.99 0.001"/>
  </equality>
  <contact>
    <exclude body1="finger_left" body2="finger_right"/>
  </contact>
  <actuator>
    <position name="finger_left" joint="finger_left" kp="{FINGER_KP_N_M}" ctrlrange="0 {FINGER_TRAVEL_M}" forcerange="-20 20"/>
    <position name="finger_right" joint="finger_right" kp="{FINGER_KP_N_M}" ctrlrange="0 {FINGER_TRAVEL_M}" forcerange="-20 20"/>
  </actuator>
</mujoco>
"""
