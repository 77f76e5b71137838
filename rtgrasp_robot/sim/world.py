"""The interface of a simulated world: place objects, render them, judge; and move a hand (:class:`HandWorld`)."""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Self

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import BackendConfig
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.sim.hand_rules import HandContact

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig
    from rtgrasp_robot.objects.object_set import ObjectSpec, Placement
    from rtgrasp_robot.rgbd import Frame
    from rtgrasp_robot.sim.mjcf import BoardPlacement


@dataclass(frozen=True, kw_only=True)
class WorldConfig(BackendConfig):
    """Settings shared by every simulated world."""

    kind = "world"


@dataclass
class LiftEvidence:
    """What the world saw of the object during a trial.

    Attributes:
        times_s: Robot-clock times of the samples [s].
        lift_m: Height of the object above its rest height at each time [m].
        collision: The first hand-table contact, as ``"<hand geom>/<table> at t=..."``, if any.
        base_T_object: The object's pose at each time (4, 4) [m], where the world records it
            (the MuJoCo and kinematic worlds; empty otherwise).
        hand: The fingers' widest opening and deepest sink into the object so far.
    """

    times_s: list[float] = field(default_factory=list)
    lift_m: list[float] = field(default_factory=list)
    collision: str | None = None
    base_T_object: list[NDArray[np.float64]] = field(default_factory=list)
    hand: HandContact = field(default_factory=HandContact)


@dataclass(frozen=True)
class GraspSnapshot:
    """What the fingers did up to now, taken at the end of the hold, which the judge reads.

    Attributes:
        hand: The widest opening and the deepest sink since the object was placed.
        held_parts: The object's parts a pad touches now, by name (``None``: the world has no
            contacts to tell, as the kinematic world and hardware).
    """

    hand: HandContact
    held_parts: tuple[str, ...] | None


class World(abc.ABC):
    """A table with one object at a time, seen by a camera; what judges a simulated grasp.

    Worlds whose hand the mock driver moves are :class:`HandWorld`; a world whose arm is
    driven through a real robot interface (the ``physics`` world) only places, renders and
    reports. A world is a context manager: :meth:`open` starts what it runs (child processes,
    say), :meth:`close` stops it.

    Args:
        base_T_table: Pose of the table frame (origin on the top surface, z up) [m].
    """

    name = "world"

    def __init__(self, base_T_table: NDArray[np.float64]) -> None:
        self.log_dir: Path | None = None
        """Where a world that runs processes keeps their output (set before :meth:`open`; a
        temporary folder otherwise)."""
        self.base_T_table = np.asarray(base_T_table, dtype=float)
        self._evidence = LiftEvidence()
        self.rest_z_m = 0.0
        """Height of the object's frame after it settled [m]."""

    @property
    def evidence(self) -> LiftEvidence:
        """What was seen of the object since the last :meth:`place`."""
        return self._evidence

    def open(self) -> None:
        """Start what the world needs to run; the in-process worlds need nothing."""

    def close(self) -> None:
        """Stop what :meth:`open` started."""

    def fault(self, wait_s: float = 0.0) -> str | None:
        """Why the world stopped working (a process it started died), or ``None`` while it works.

        Args:
            wait_s: How long to wait for a dying process to be seen dead [s] (a world that starts
                none answers at once).
        """
        return None

    def __enter__(self) -> Self:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def object_lift_m(self) -> float | None:
        """How far the object is above its rest height now [m], if there is an object."""
        pose = self.object_pose()
        return None if pose is None else float(pose[2, 3] - self.rest_z_m)

    @property
    def table_z_m(self) -> float:
        """Height of the table top in the base frame [m]."""
        return float(self.base_T_table[2, 3])

    @abc.abstractmethod
    def place(self, obj: ObjectSpec, placement: Placement, base_T_tcp: NDArray[np.float64], width_m: float) -> None:
        """Put ``obj`` on the table at ``placement`` and let it settle; the hand waits at
        ``base_T_tcp`` with its fingers ``width_m`` apart."""

    @abc.abstractmethod
    def render(self, calibration: Calibration) -> Frame:
        """Colour and aligned z-depth from the calibrated camera (depth 0 = invalid)."""

    def render_window(self, calibration: Calibration, crop: CropConfig) -> Frame:
        """Colour and z-depth of only the pixels of ``crop``, a window of the calibrated image,
        as :meth:`render` gives them there; a world that can draw a window alone overrides this
        (here: the whole image, cut)."""
        from rtgrasp_robot.rgbd import Frame

        frame = self.render(calibration)
        rows = slice(crop.v0_px, crop.v0_px + crop.height_px)
        cols = slice(crop.u0_px, crop.u0_px + crop.width_px)
        return Frame(np.ascontiguousarray(frame.color_rgb[rows, cols]), np.ascontiguousarray(frame.depth_m[rows, cols]), frame.timestamp_s)

    @abc.abstractmethod
    def object_pose(self) -> NDArray[np.float64] | None:
        """Ground-truth pose of the object in the base frame, if there is one."""

    def show_board(self, placement: BoardPlacement | None, base_T_tcp: NDArray[np.float64]) -> None:
        """Show a calibration board on the hand or lying still (``None``: remove it), in an empty
        scene with the hand at ``base_T_tcp``.

        Raises:
            ConfigError: This world cannot draw a board.
        """
        raise ConfigError("<workcell>", "driver.world.type", f"the {self.name} world cannot show a calibration board; use the mujoco world")

    def board_in_base(self) -> NDArray[np.float64] | None:
        """Where the shown board is, ``base_T_board`` [m], if there is one."""
        return None

    def start_evidence(self) -> None:
        """Forget what was seen of the previous trial."""
        self._evidence = LiftEvidence()

    judges_attempts = True
    """Whether :meth:`begin_attempt` can judge another grasp of the same placement afresh."""

    def begin_attempt(self) -> None:
        """Judge the next grasp of the placement afresh (``run --attempts``): the object stays
        where the last grasp left it, its rest height is where it lies now, and what was seen of
        the last grasp is forgotten."""
        pose = self.object_pose()
        if pose is not None:
            self.rest_z_m = float(pose[2, 3])
        self.start_evidence()

    def held_parts(self) -> tuple[str, ...] | None:
        """The object's parts a finger pad touches now, by name (``None``: this world cannot tell)."""
        return None

    def grasp_snapshot(self) -> GraspSnapshot:
        """The fingers' record so far and the parts they hold now."""
        hand = self.evidence.hand
        return GraspSnapshot(HandContact(hand.max_width_m, hand.max_sink_m, hand.sink_where), self.held_parts())


class HandWorld(World):
    """A world with a free Franka-sized hand that the ``mock`` driver moves along TCP poses."""

    @property
    def sample_period_s(self) -> float:
        """The spacing of the poses :meth:`follow` wants [s]."""
        return 0.01

    @abc.abstractmethod
    def follow(self, times_s: NDArray[np.float64], base_T_tcp: NDArray[np.float64]) -> None:
        """Move the hand through TCP poses (N, 4, 4) at robot-clock times (N,) [s]."""

    @abc.abstractmethod
    def close_fingers(self, force_n: float, speed_m_s: float, time_s: float) -> tuple[float, float]:
        """Close the fingers with ``force_n`` [N]; returns (final width [m], duration [s])."""

    @abc.abstractmethod
    def open_fingers(self, width_m: float, speed_m_s: float, time_s: float) -> float:
        """Open the fingers to ``width_m``; returns the duration [s]."""

    @abc.abstractmethod
    def wait(self, duration_s: float, time_s: float) -> None:
        """Let ``duration_s`` pass with the hand still."""

    @abc.abstractmethod
    def finger_width_m(self) -> float:
        """The distance between the finger pads [m]."""
