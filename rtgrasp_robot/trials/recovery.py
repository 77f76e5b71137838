"""One way to ready the arm, before every trial and after every failed step: release, retreat up, home.

A trial that failed part-way may leave the hand closed on an object, or pressing on one, with the
arm pushed off the position it holds. Going home first would drag what the hand holds or presses
across the table; so the fingers open first, then the hand backs straight up from where the arm
is, then it goes home. Each motion is planned from the state re-read after the arm settled and
passes the plan checks before the driver gets it (and the bridge checks it again).

When the robot reports an error (a reflex), or contact pushed the arm off its hold so far that no
motion can start, the driver's recovery clears it (libfranka's automatic error recovery through
the bridge, which then moves its hold onto the measured state); a step that fails is tried once
more after a recovery. Only when the arm is still not home after that does :func:`ready_arm`
raise :class:`~rtgrasp_robot.errors.ArmNotHomeError`, which names the joint, its offset and what
was tried; the session then stops.

Calibration goes home the same way but only the last step (:func:`go_home`): its fingers may hold
the board, which a release would drop.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.drivers.driver import Driver, ExecutionRecord, GripperEvent
from rtgrasp_robot.errors import ArmNotHomeError, ConnectionLostError, DriverError, PlanningError
from rtgrasp_robot.planning.cartesian import plan_straight_motion
from rtgrasp_robot.planning.plan_checker import plan_checker
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.planning.trajectory_checks import SafetyEnvelope
from rtgrasp_robot.robot.model import RobotModel

if TYPE_CHECKING:
    from rtgrasp_robot.workcell.cell import Workcell

HOME_TOLERANCE_RAD = 1e-3
"""The held position counts as home within this, per joint [rad]."""
PUSHED_RAD = 0.01
"""A measured q further than this from the held one, per joint, is pushed off its hold [rad]."""
OPEN_TOLERANCE_M = 0.001
"""Fingers within this of the full opening count as open [m]: fingers that closed on something
nearly as wide as the hand (a mug's body) must still open first."""
MIN_RETREAT_M = 0.005
"""A retreat shorter than this is not worth a motion [m]."""
SETTLE_TIMEOUT_S = 2.0
RETREAT_NAME = "recovery: retreat up"
HOME_NAME = "recovery: current->home"
GO_HOME_NAME = "current->home"


@dataclass
class Readiness:
    """What readying the arm did.

    Attributes:
        steps: What was done and what failed, in order, in words (empty: the arm was ready).
        records: The motions it ran.
        gripper: The gripper actions it ran.
    """

    steps: list[str] = field(default_factory=list)
    records: list[ExecutionRecord] = field(default_factory=list)
    gripper: list[GripperEvent] = field(default_factory=list)

    def summary(self) -> str:
        """The steps in one line."""
        return "; ".join(self.steps) if self.steps else "the arm was home and open"


@dataclass(frozen=True)
class ArmReadier:
    """Readies one arm: see the module's docstring.

    Args:
        driver: The connected arm.
        robot: Its kinematics, limits and collision model.
        envelope: The workspace every motion must stay in.
        home_q_rad: Home (7,) [rad].
        speed_scale: Share of the limits motions use.
        retreat_m: How far the hand backs up, at most up to the envelope's top [m].
    """

    driver: Driver
    robot: RobotModel
    envelope: SafetyEnvelope
    home_q_rad: tuple[float, ...]
    speed_scale: float
    retreat_m: float

    @classmethod
    def for_cell(cls, cell: Workcell) -> ArmReadier:
        """The readier of a workcell's arm; the retreat is the pick's pre-grasp height."""
        cfg = cell.config
        return cls(cell.driver, cell.robot, cell.envelope, tuple(cfg.robot.home_q_rad), cfg.motion.speed_scale, cfg.grasp.pregrasp_height_m)

    def ready(self) -> Readiness:
        """Release, retreat up from the measured state, then go home; see the module's docstring.

        Raises:
            ArmNotHomeError: The arm is not home after the recovery.
            ConnectionLostError: The arm stopped answering.
        """
        done = Readiness()
        self._release(done)
        self._unpush(done)
        if self._home_offset()[1] > HOME_TOLERANCE_RAD:
            if not self._attempt("the retreat up", self._retreat, done):
                self._raise_not_home(done)
            self._attempt("the way home", self._home, done)
            self.driver.settle(SETTLE_TIMEOUT_S)  # the arm trails its last command
        _joint, offset = self._home_offset()
        if offset > HOME_TOLERANCE_RAD or self._pushed()[1] > PUSHED_RAD:
            self._raise_not_home(done)
        return done

    # ------------------------------------------------------------------ steps
    def _release(self, done: Readiness) -> None:
        driver = self.driver
        if driver.gripper_width_m >= driver.max_width_m - OPEN_TOLERANCE_M:
            return

        def release(done: Readiness) -> None:
            done.gripper.append(driver.gripper_move(driver.max_width_m))

        if self._attempt("the release", release, done):
            done.steps.append(f"released (fingers at {driver.gripper_width_m * 1000:.1f} mm)")

    def _unpush(self, done: Readiness) -> None:
        """Recover when the robot reports an error or contact pushed the arm off its hold."""
        self.driver.settle(SETTLE_TIMEOUT_S)
        fault = self.driver.fault
        joint, offset = self._pushed()
        if fault is not None:
            done.steps.append(f"the robot reported: {fault}")
        elif offset > PUSHED_RAD:
            done.steps.append(f"the arm settled {offset:.4g} rad off its hold at joint {joint}")
        else:
            return
        self._recover(done)

    def _retreat(self, done: Readiness) -> None:
        """Back straight up from the state the arm settled at, up to the envelope's top."""
        q_start = self._settled_hold()
        base_T_tcp = self.robot.fk(q_start)
        rise_m = min(self.retreat_m, self.envelope.z_m[1] - base_T_tcp[2, 3])
        if rise_m < MIN_RETREAT_M:
            done.steps.append("no retreat: the hand is at the top of the workspace")
            return
        goal = base_T_tcp.copy()
        goal[2, 3] += rise_m
        limits = self.robot.limits.scaled(self.speed_scale)
        trajectory, _ = plan_straight_motion(self.robot, goal, q_start, limits, name=RETREAT_NAME)
        plan_checker(self.robot, self.envelope).check(trajectory, q_start).raise_for_failure()
        done.records.append(self.driver.execute(trajectory))
        done.steps.append(f"retreated {rise_m * 1000:.0f} mm up")

    def go_home(self) -> ExecutionRecord | None:
        """Only the joint motion home from the held position, fingers as they are: for calibration,
        whose fingers may hold the board. ``None`` when the arm is home already.

        Raises:
            PlanningError: The motion home fails the plan checks.
            DriverError: The arm refused the motion.
        """
        if self._home_offset()[1] <= HOME_TOLERANCE_RAD:
            return None
        return self._move_home(self.driver.q_rad, GO_HOME_NAME)

    def _home(self, done: Readiness) -> None:
        done.records.append(self._move_home(self._settled_hold(), HOME_NAME))
        done.steps.append("went home")

    def _move_home(self, q_start: NDArray[np.float64], name: str) -> ExecutionRecord:
        """Plan the joint motion from ``q_start`` home, check it, and run it."""
        limits = self.robot.limits.scaled(self.speed_scale)
        trajectory = plan_joint_motion(q_start, np.array(self.home_q_rad), limits, name=name)
        plan_checker(self.robot, self.envelope).check(trajectory, q_start).raise_for_failure()
        return self.driver.execute(trajectory)

    # ------------------------------------------------------------------ helpers
    def _attempt(self, what: str, step: Callable[[Readiness], None], done: Readiness) -> bool:
        """Run a step; when it fails, recover and run it once more. Returns whether it succeeded."""
        for attempt in (1, 2):
            try:
                step(done)
                return True
            except ConnectionLostError:
                raise
            except (DriverError, PlanningError) as err:
                done.steps.append(f"{what} failed ({err})" + (", again" if attempt == 2 else ""))
                if attempt == 1:
                    self._recover(done)
        return False

    def _recover(self, done: Readiness) -> None:
        """The driver's recovery, logged in ``done``; a recovery that fails is noted, not raised."""
        try:
            result = self.driver.recover()
        except ConnectionLostError:
            raise
        except DriverError as err:
            done.steps.append(f"recovery failed ({err})")
            return
        self.driver.settle(SETTLE_TIMEOUT_S)
        done.steps.append(f"recovered: {result}")

    def _settled_hold(self) -> NDArray[np.float64]:
        """The held position, re-read after the arm settled; it must be where the arm is.

        Raises:
            DriverError: The arm is still pushed off its hold, so no motion can start.
        """
        self.driver.settle(SETTLE_TIMEOUT_S)
        joint, offset = self._pushed()
        if offset > PUSHED_RAD:
            raise DriverError(f"the arm is {offset:.4g} rad off its hold at joint {joint}; no motion can start from there")
        return self.driver.q_rad

    def _pushed(self) -> tuple[int, float]:
        """The joint (1 to 7) whose measured q is furthest from its hold, and by how much [rad]."""
        offset = np.abs(self.driver.q_measured_rad - self.driver.q_rad)
        joint = int(np.argmax(offset))
        return joint + 1, float(offset[joint])

    def _home_offset(self) -> tuple[int, float]:
        """The joint (1 to 7) whose held position is furthest from home, and by how much [rad]."""
        offset = np.abs(self.driver.q_rad - np.array(self.home_q_rad))
        joint = int(np.argmax(offset))
        return joint + 1, float(offset[joint])

    def _raise_not_home(self, done: Readiness) -> None:
        home = np.array(self.home_q_rad)
        offset = np.abs(self.driver.q_measured_rad - home)
        joint = int(np.argmax(offset))
        raise ArmNotHomeError(joint + 1, float(offset[joint]), done.steps)


def ready_arm(cell: Workcell) -> Readiness:
    """Ready a workcell's arm: release, retreat up, home (:meth:`ArmReadier.ready`).

    Raises:
        ArmNotHomeError: The arm is not home after the recovery.
        ConnectionLostError: The arm stopped answering.
    """
    return ArmReadier.for_cell(cell).ready()


def go_home(cell: Workcell) -> None:
    """Move a workcell's arm home if it is not there, planned and checked, without releasing or
    retreating first (:meth:`ArmReadier.go_home`): calibration's way home, with the board in the fingers.

    Raises:
        PlanningError: The motion home fails the plan checks.
        DriverError: The arm refused the motion.
    """
    ArmReadier.for_cell(cell).go_home()
