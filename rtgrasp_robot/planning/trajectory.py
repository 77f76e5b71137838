"""Time-optimal, jerk-limited joint trajectories from Ruckig, sampled for a 1 kHz controller."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from franka_bridge.profiles import ProfileFailed, rest_to_rest
from numpy.typing import NDArray

from rtgrasp_robot.errors import TrajectoryGenerationError
from rtgrasp_robot.robot.limits import JointLimits

CONTROL_PERIOD_S = 0.001
"""libfranka's control period: trajectories are sampled at 1 kHz."""


@dataclass(frozen=True)
class JointTrajectory:
    """A joint trajectory sampled at a fixed period.

    Attributes:
        name: What the motion is for, e.g. ``"home->pregrasp"``.
        dt_s: Sample period [s].
        q_rad: Positions (N, 7) [rad]; sample k is at time ``k * dt_s``.
        dq_rad_s: Velocities (N, 7) [rad/s].
        ddq_rad_s2: Accelerations (N, 7) [rad/s^2].
    """

    name: str
    dt_s: float
    q_rad: NDArray[np.float64]
    dq_rad_s: NDArray[np.float64]
    ddq_rad_s2: NDArray[np.float64]

    @property
    def times_s(self) -> NDArray[np.float64]:
        """Sample times from the start [s]."""
        return np.arange(len(self.q_rad), dtype=np.float64) * self.dt_s

    @property
    def duration_s(self) -> float:
        """Time of the last sample [s]."""
        return (len(self.q_rad) - 1) * self.dt_s

    @property
    def start_rad(self) -> NDArray[np.float64]:
        """First configuration [rad]."""
        return self.q_rad[0]

    @property
    def goal_rad(self) -> NDArray[np.float64]:
        """Last configuration [rad]."""
        return self.q_rad[-1]


def plan_joint_motion(
    q_start_rad: NDArray,
    q_goal_rad: NDArray,
    limits: JointLimits,
    *,
    dt_s: float = CONTROL_PERIOD_S,
    name: str = "motion",
) -> JointTrajectory:
    """Plan a rest-to-rest motion with Ruckig within ``limits``.

    Args:
        q_start_rad: Start configuration (7,) [rad].
        q_goal_rad: Goal configuration (7,) [rad].
        limits: Limits to plan within (already scaled by the speed factor).
        dt_s: Sample period [s].
        name: Name of the motion.

    Returns:
        The sampled trajectory; its last sample is exactly the goal.

    Raises:
        TrajectoryGenerationError: Ruckig rejected the input.
    """
    try:
        trajectory = rest_to_rest(q_start_rad, q_goal_rad, limits.dq_max_rad_s, limits.ddq_max_rad_s2, limits.dddq_max_rad_s3, dt_s)
    except ProfileFailed as err:
        raise TrajectoryGenerationError(f"Ruckig could not plan '{name}': {err.result}") from None
    steps = int(np.ceil(trajectory.duration / dt_s - 1e-9))
    states = sample_profile(trajectory, np.append(np.arange(steps) * dt_s, trajectory.duration))
    q, dq, ddq = states[:, 0].copy(), states[:, 1].copy(), states[:, 2].copy()
    q[0] = np.asarray(q_start_rad, dtype=float)
    q[-1], dq[-1], ddq[-1] = np.asarray(q_goal_rad, dtype=float), 0.0, 0.0
    return JointTrajectory(name=name, dt_s=dt_s, q_rad=q, dq_rad_s=dq, ddq_rad_s2=ddq)


def sample_profile(trajectory: Any, times_s: NDArray) -> NDArray[np.float64]:
    """Ruckig's ``at_time`` at many times at once: the same numbers, as one array.

    A one-section trajectory without a braking prelude (every rest-to-rest plan) is evaluated
    in numpy with Ruckig's own formulas in Ruckig's order of operations (the phase where each
    time falls, then ``p + t (v + t (a/2 + t j/6))``, ``v + t (a + t j/2)``, ``a + t j``), so the
    samples are bit for bit ``at_time``'s (``tests/planning/test_trajectory.py``); any other
    trajectory is sampled with ``at_time`` itself.

    Args:
        trajectory: A calculated ``ruckig.Trajectory``.
        times_s: Times from its start (N,) [s].

    Returns:
        ``(N, 3, dof)``: position, velocity and acceleration of each degree of freedom at each time.
    """
    times = np.asarray(times_s, dtype=float)
    sections = trajectory.profiles
    if len(sections) != 1 or any(p.brake.duration > 0 for p in sections[0]):
        return np.array([trajectory.at_time(float(t))[:3] for t in times])
    out = np.empty((len(times), 3, len(sections[0])))
    end = times >= trajectory.duration
    for dof, profile in enumerate(sections[0]):
        t_sum = np.cumsum(profile.t)  # Ruckig's running sum, in the same order
        p, v, a, j = (np.asarray(x, dtype=float) for x in (profile.p, profile.v, profile.a, profile.j))
        # past the end of this degree's phases (or of the whole trajectory): its last state, constant acceleration
        after = end | (times >= t_sum[-1])
        phase = np.minimum(np.searchsorted(t_sum, times, side="right"), len(j) - 1)
        dt = times - np.where(phase > 0, t_sum[np.maximum(phase - 1, 0)], 0.0)
        p0, v0, a0, jerk = p[phase], v[phase], a[phase], j[phase]
        dt = np.where(after, times - t_sum[-1], dt)
        p0, v0, a0 = (np.where(after, x[-1], x0) for x, x0 in ((p, p0), (v, v0), (a, a0)))
        jerk = np.where(after, 0.0, jerk)
        out[:, 0, dof] = p0 + dt * (v0 + dt * (a0 / 2 + dt * jerk / 6))
        out[:, 1, dof] = v0 + dt * (a0 + dt * jerk / 2)
        out[:, 2, dof] = a0 + dt * jerk
    return out
