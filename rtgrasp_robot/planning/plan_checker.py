"""The plan check every driver runs before it moves: start state, limits, collisions, workspace.

:meth:`PlanChecker.check` runs all four checks on a trajectory and returns a :class:`PlanReport`
with each one's verdict; :meth:`PlanReport.raise_for_failure` turns the first failure back into
its typed error (:class:`~rtgrasp_robot.errors.TrajectoryStartError`,
:class:`~rtgrasp_robot.errors.TrajectoryLimitError`, :class:`~rtgrasp_robot.errors.CollisionError`
or :class:`~rtgrasp_robot.errors.WorkspaceError`). The planner runs the same checks, so a driver's
refusal means a plan was changed or built elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.errors import TrajectoryRejectedError, TrajectoryStartError
from rtgrasp_robot.planning.collision import COLLISION_CHECK_PERIOD_S, CollisionChecker
from rtgrasp_robot.planning.trajectory import JointTrajectory
from rtgrasp_robot.planning.trajectory_checks import START_TOLERANCE_RAD, SafetyEnvelope, check_limits, check_workspace
from rtgrasp_robot.robot.model import RobotModel

PASSED, FAILED, SKIPPED = "passed", "failed", "skipped"
CHECKS = ("start", "limits", "collision", "workspace")


@dataclass(frozen=True)
class CheckResult:
    """One check's verdict.

    Attributes:
        name: ``"start"``, ``"limits"``, ``"collision"`` or ``"workspace"``.
        status: ``"passed"``, ``"failed"`` or ``"skipped"`` (nothing to check against).
        detail: What was checked, or what failed.
        error: The typed error of a failure.
    """

    name: str
    status: str
    detail: str
    error: TrajectoryRejectedError | None = None


@dataclass(frozen=True)
class PlanReport:
    """The verdicts of all checks on one trajectory.

    Attributes:
        trajectory: The trajectory's name.
        duration_s: Its duration [s].
        results: One :class:`CheckResult` per check, in the order of :data:`CHECKS`.
    """

    trajectory: str
    duration_s: float
    results: tuple[CheckResult, ...]

    @property
    def ok(self) -> bool:
        """Whether no check failed."""
        return all(r.status != FAILED for r in self.results)

    @property
    def failures(self) -> list[CheckResult]:
        """The failed checks."""
        return [r for r in self.results if r.status == FAILED]

    def __getitem__(self, name: str) -> CheckResult:
        for result in self.results:
            if result.name == name:
                return result
        raise KeyError(f"no check named {name!r}; the checks are {', '.join(CHECKS)}")

    def raise_for_failure(self) -> None:
        """Raise the first failed check's typed error; return quietly when all passed.

        Raises:
            TrajectoryRejectedError: The subclass that describes the failure.
        """
        for result in self.results:
            if result.error is not None:
                raise result.error

    def __str__(self) -> str:
        lines = [f"plan check of '{self.trajectory}' ({self.duration_s:.3f} s): {'ok' if self.ok else 'REFUSED'}"]
        lines += [f"  {r.name:<10} {r.status:<8} {r.detail}" for r in self.results]
        return "\n".join(lines)


class PlanChecker:
    """Checks trajectories for one robot in one workcell.

    Args:
        robot: The arm, its limits and its collision geometry.
        envelope: The workspace box and the table; ``None`` checks only the start state, the
            limits and self-collisions.
        start_tolerance_rad: Accepted start discrepancy per joint [rad].
    """

    def __init__(
        self, robot: RobotModel, envelope: SafetyEnvelope | None = None, *, start_tolerance_rad: float = START_TOLERANCE_RAD
    ) -> None:
        self.robot = robot
        self.envelope = envelope
        self.start_tolerance_rad = start_tolerance_rad
        table = envelope.table if envelope is not None else None
        margin = envelope.collision_margin_m if envelope is not None else 0.0
        self.collisions = CollisionChecker(robot, table, table_margin_m=margin)

    def check(self, trajectory: JointTrajectory, q_current_rad: NDArray | None = None) -> PlanReport:
        """Run every check on ``trajectory``.

        Args:
            trajectory: The trajectory to check.
            q_current_rad: The measured configuration (7,) [rad]; ``None`` skips the start check.

        Returns:
            The report; nothing is raised for a failed check.

        Raises:
            ValueError: The samples are not finite or the shape is wrong.
        """
        results = [
            self._start(trajectory, q_current_rad),
            self._run("limits", lambda: check_limits(trajectory, self.robot.limits), self._limits_detail()),
        ]
        what = "self-collision" + (" and the table" if self.collisions.table is not None else "")
        results.append(
            self._run(
                "collision",
                lambda: self.collisions.check_trajectory(trajectory),
                f"{what}, {self.collisions.pair_count} pairs, every {COLLISION_CHECK_PERIOD_S * 1000:g} ms",
            )
        )
        if self.envelope is None:
            results.append(CheckResult("workspace", SKIPPED, "no workspace envelope given"))
        else:
            results.append(
                self._run(
                    "workspace",
                    lambda: check_workspace(trajectory, self.robot, self.envelope),
                    "TCP in the box, wrist and hand frames above the table, every 10 ms",
                )
            )
        return PlanReport(trajectory.name, trajectory.duration_s, tuple(results))

    def _limits_detail(self) -> str:
        return f"position, velocity, acceleration and jerk within {self.robot.name} limits"

    def _start(self, trajectory: JointTrajectory, q_current_rad: NDArray | None) -> CheckResult:
        if q_current_rad is None:
            return CheckResult("start", SKIPPED, "no measured configuration given")
        q0 = np.asarray(trajectory.q_rad[0], dtype=float)
        offset = np.abs(q0 - np.asarray(q_current_rad, dtype=float))
        joint = int(np.argmax(offset))
        if offset[joint] > self.start_tolerance_rad:
            error = TrajectoryStartError(joint + 1, float(offset[joint]), self.start_tolerance_rad)
            return CheckResult("start", FAILED, str(error), error)
        return CheckResult("start", PASSED, f"starts within {self.start_tolerance_rad:g} rad of the measured state, at rest")

    @staticmethod
    def _run(name: str, check, detail: str) -> CheckResult:
        try:
            check()
        except TrajectoryRejectedError as error:
            return CheckResult(name, FAILED, str(error), error)
        return CheckResult(name, PASSED, detail)


@lru_cache(maxsize=8)
def plan_checker(robot: RobotModel, envelope: SafetyEnvelope | None = None) -> PlanChecker:
    """A cached :class:`PlanChecker` for a robot and an envelope."""
    return PlanChecker(robot, envelope)
