"""A kinematic Franka: follows checked trajectories exactly; its hand acts in a simulated world."""

from __future__ import annotations

import threading
import time

import numpy as np
from franka_bridge.checks import TRACKING_TOLERANCE_RAD
from franka_bridge.facts import FRANKA_HAND
from franka_bridge.profiles import ProfileFailed, to_rest
from numpy.typing import NDArray

from rtgrasp_robot.drivers.driver import Driver, ExecutionRecord, GripperEvent, RecoveryResult
from rtgrasp_robot.errors import DriverError, MotionStoppedError, TrajectoryRejectedError, TrajectoryStartError
from rtgrasp_robot.planning.plan_checker import PlanChecker, PlanReport
from rtgrasp_robot.planning.trajectory import CONTROL_PERIOD_S, JointTrajectory
from rtgrasp_robot.robot.model import RobotModel
from rtgrasp_robot.sim import HandWorld
from rtgrasp_robot.stops import checkpoint

PACE_CHUNK_S = 0.01


class MockDriver(Driver):
    """A kinematic arm with a parallel gripper in a :class:`TableScene`.

    Args:
        robot: Kinematics and limits; trajectories are checked against these limits.
        world: The simulated world the hand acts in (``None``: the fingers close on air).
        q_start_rad: Initial configuration (7,) [rad].
        time_scale: 1 = real time, 0 = as fast as possible.
        max_width_m: Full opening of the gripper [m].
        plan_checker: The checks every trajectory must pass before the arm moves; default:
            start state, limits and self-collision (no workspace or table).
    """

    name = "mock"
    simulated = True

    def __init__(
        self,
        robot: RobotModel,
        world: HandWorld | None,
        *,
        q_start_rad: NDArray,
        time_scale: float = 0.0,
        max_width_m: float = FRANKA_HAND.max_width_m,
        plan_checker: PlanChecker | None = None,
    ) -> None:
        super().__init__()
        self.robot = robot
        self.plan_checker = plan_checker or PlanChecker(robot)
        self.last_report: PlanReport | None = None
        self.world = world
        self.time_scale = time_scale
        self.max_width_m = max_width_m
        self._q = np.asarray(q_start_rad, dtype=float).copy()
        self._dq = np.zeros_like(self._q)
        self._ddq = np.zeros_like(self._q)
        self._time_s = 0.0
        self._width_m = max_width_m
        self._stop = threading.Event()
        self._deflection_rad = np.zeros_like(self._q)
        self._released_by_opening = False
        self._fault: str | None = None
        self.recoveries = 0
        """How often :meth:`recover` ran."""

    @property
    def q_rad(self) -> NDArray[np.float64]:
        return self._q.copy()

    @property
    def q_measured_rad(self) -> NDArray[np.float64]:
        """Where the arm is: the held position, plus what :meth:`deflect` pushed it by."""
        return self._q + self._deflection_rad

    @property
    def fault(self) -> str | None:
        return self._fault

    @property
    def robot_time_s(self) -> float:
        return self._time_s

    def deflect(self, offset_rad: NDArray, *, until_opened: bool = False, fault: str | None = None) -> None:
        """Push the arm off the position it holds, as contact does (for tests).

        The bridge refuses motions that start more than its tracking tolerance from the measured
        q, and so does :meth:`execute` until :meth:`recover` moves the hold onto the measured q.

        Args:
            offset_rad: Measured minus held joint positions (7,) [rad].
            until_opened: The push ends when the fingers open (they held what pushed the arm).
            fault: A robot error to report (a reflex) until :meth:`recover` clears it.
        """
        self._deflection_rad = np.asarray(offset_rad, dtype=float).copy()
        self._released_by_opening = until_opened
        self._fault = fault

    def recover(self) -> RecoveryResult:
        """Clear the fault and move the hold onto the measured q, as the bridge's ``recover`` does."""
        self._require_connected()
        self.recoveries += 1
        offset = np.abs(self._deflection_rad)
        joint = int(np.argmax(offset))
        self._q = self.q_measured_rad
        self._deflection_rad[:] = 0.0
        self._fault = None
        return RecoveryResult(float(offset[joint]), joint + 1) if offset[joint] > 0 else RecoveryResult(0.0, 0)

    def _advance(self, duration_s: float) -> None:
        if self.time_scale > 0 and duration_s > 0:
            time.sleep(duration_s * self.time_scale)
        self._time_s += duration_s

    def execute(self, trajectory: JointTrajectory) -> ExecutionRecord:
        """Run the plan check (start state, limits, collisions, workspace), then follow the
        trajectory sample by sample. The check's report is kept in :attr:`last_report`.

        Raises:
            TrajectoryRejectedError: A check failed (the subclass says which); nothing moved.
            MotionStoppedError: :meth:`stop` was requested during the motion.
        """
        self._require_connected()
        if abs(trajectory.dt_s - CONTROL_PERIOD_S) > 1e-12:
            raise TrajectoryRejectedError(
                f"trajectory '{trajectory.name}' is sampled every {trajectory.dt_s * 1000:g} ms; "
                f"the controller runs at 1 kHz, so resample it to dt_s={CONTROL_PERIOD_S}"
            )
        self.last_report = self.plan_checker.check(trajectory, self._q)
        self.last_report.raise_for_failure()
        if self._fault is not None:
            raise DriverError(f"the robot refused '{trajectory.name}': {self._fault} (recover first)")
        pushed = np.abs(trajectory.q_rad[0] - self.q_measured_rad)
        if pushed.max() > TRACKING_TOLERANCE_RAD:
            joint = int(np.argmax(pushed))
            raise TrajectoryStartError(joint + 1, float(pushed[joint]), TRACKING_TOLERANCE_RAD)
        self._deflection_rad[:] = 0.0  # the arm moves away from what pushed it
        self._stop.clear()
        start_time = self._time_s
        n = len(trajectory.q_rad)
        if self.time_scale == 0:
            done = n
        else:
            done = 0
            chunk = max(1, int(round(PACE_CHUNK_S / trajectory.dt_s)))
            wall_start = time.monotonic()
            while done < n:
                if self._stop.is_set():
                    break
                begin, done = done, min(n, done + chunk)
                self._set_state(trajectory, done - 1)
                self._time_s = start_time + (done - 1) * trajectory.dt_s
                self._move_hand(trajectory, start_time, begin, done)
                lag = wall_start + (done - 1) * trajectory.dt_s * self.time_scale - time.monotonic()
                if lag > 0:
                    time.sleep(lag)
                checkpoint()  # a stop request ends the motion here (within a chunk), as the operator's stop would
        if self.time_scale == 0:
            self._move_hand(trajectory, start_time, 0, done)
        self._set_state(trajectory, done - 1)
        self._time_s = start_time + (done - 1) * trajectory.dt_s
        record = ExecutionRecord(
            name=trajectory.name,
            robot_time_s=start_time + trajectory.times_s[:done],
            q_rad=trajectory.q_rad[:done].copy(),
            completed=done == n,
        )
        if done < n:
            raise MotionStoppedError((done - 1) * trajectory.dt_s)
        self._dq[:] = 0.0
        self._ddq[:] = 0.0
        return record

    def _move_hand(self, trajectory: JointTrajectory, start_time_s: float, begin: int, end: int) -> None:
        """Show the world the TCP path of samples [begin, end), at the world's sample period."""
        if self.world is None or end <= begin:
            return
        stride = max(1, int(round(self.world.sample_period_s / trajectory.dt_s)))
        first = begin + (-begin) % stride
        indices = np.arange(first, end, stride)
        if not len(indices):
            return
        poses = np.array([self.robot.fk(trajectory.q_rad[k]) for k in indices])
        self.world.follow(start_time_s + indices * trajectory.dt_s, poses)

    def _set_state(self, trajectory: JointTrajectory, k: int) -> None:
        self._q = trajectory.q_rad[k].copy()
        self._dq = trajectory.dq_rad_s[k].copy()
        self._ddq = trajectory.ddq_rad_s2[k].copy()

    def request_stop(self) -> None:
        """Ask a running :meth:`execute` to stop at its next sample (thread-safe)."""
        self._stop.set()

    def stop(self) -> ExecutionRecord | None:
        """Brake to rest with a jerk-limited profile within the robot's limits."""
        self._stop.set()
        if not np.any(np.abs(self._dq) > 1e-9) and not np.any(np.abs(self._ddq) > 1e-9):
            return None
        limits = self.robot.limits
        try:
            brake = to_rest(
                self._q, self._dq, self._ddq, limits.dq_max_rad_s, limits.ddq_max_rad_s2, limits.dddq_max_rad_s3, CONTROL_PERIOD_S
            )
        except ProfileFailed as err:
            raise DriverError(f"could not compute a braking trajectory: {err.result}") from None
        times = np.arange(0.0, brake.duration + 1e-9, CONTROL_PERIOD_S)
        q = np.array([brake.at_time(t)[0] for t in times])
        start = self._time_s
        if self.world is not None:
            stride = max(1, int(round(self.world.sample_period_s / CONTROL_PERIOD_S)))
            self.world.follow(start + times[::stride], np.array([self.robot.fk(qk) for qk in q[::stride]]))
        self._advance(brake.duration)
        self._q = q[-1].copy()
        self._dq[:] = 0.0
        self._ddq[:] = 0.0
        return ExecutionRecord("stop", start + times, q, completed=True)

    def wait(self, duration_s: float) -> None:
        """Hold still; the world goes on (a held object may slip)."""
        self._require_connected()
        if self.world is not None:
            self.world.wait(duration_s, self._time_s)
        self._advance(duration_s)

    def _gripper_move(self, width_m: float, speed_m_s: float) -> GripperEvent:
        """Move the fingers; releasing a held object lets it fall."""
        start = self._time_s
        if self._released_by_opening and width_m > self.gripper_width_m:
            self._deflection_rad[:] = 0.0
        if self.world is not None:
            self._advance(self.world.open_fingers(width_m, speed_m_s, start))
            self._width_m = self.world.finger_width_m()
        else:
            self._advance(abs(width_m - self._width_m) / speed_m_s)
            self._width_m = width_m
        return GripperEvent("move", start, self._time_s, self._width_m, True)

    def _gripper_grasp(
        self, width_m: float, force_n: float, speed_m_s: float, epsilon_inner_m: float, epsilon_outer_m: float
    ) -> GripperEvent:
        """Close the fingers with ``force_n`` on whatever the world puts between them."""
        start = self._time_s
        if self.world is not None:
            final, duration = self.world.close_fingers(force_n, speed_m_s, start)
        else:
            final, duration = 0.0, self._width_m / speed_m_s
        self._advance(duration)
        self._width_m = final
        success = width_m - epsilon_inner_m <= final <= width_m + epsilon_outer_m
        return GripperEvent("grasp", start, self._time_s, final, success)

    @property
    def gripper_width_m(self) -> float:
        return self.world.finger_width_m() if self.world is not None else self._width_m
