"""Ruckig's inputs, built in one place for every jerk-limited profile of the bridge and the application.

Two kinds of profile are planned: rest to rest between two positions (the application's joint
motions, and the 1-D path parameter of its straight lines), and from a moving state to rest
(braking, in the mock driver and the bridge). Both are sampled with ``at_time(t)`` by the caller.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


class ProfileFailed(Exception):
    """Ruckig found no profile for the input.

    Attributes:
        result: Ruckig's ``Result``.
    """

    def __init__(self, result) -> None:
        super().__init__(str(result))
        self.result = result


def rest_to_rest(start: ArrayLike, goal: ArrayLike, max_velocity: ArrayLike, max_acceleration: ArrayLike, max_jerk: ArrayLike, dt_s: float):
    """A time-optimal profile from rest at ``start`` to rest at ``goal``.

    Its duration is a whole number of ``dt_s`` cycles, so every sample falls on the control grid.

    Args:
        start: Start positions (dof,) [rad, or the path parameter's unit].
        goal: Goal positions (dof,), same unit.
        max_velocity: Velocity bounds (dof,) [unit/s].
        max_acceleration: Acceleration bounds (dof,) [unit/s^2].
        max_jerk: Jerk bounds (dof,) [unit/s^3].
        dt_s: Control period [s].

    Returns:
        The ``ruckig.Trajectory``.

    Raises:
        ProfileFailed: Ruckig rejected the input.
    """
    import ruckig

    start = np.asarray(start, dtype=float)
    inp = _input(len(start), max_velocity, max_acceleration, max_jerk)
    inp.duration_discretization = ruckig.DurationDiscretization.Discrete
    inp.current_position = start.tolist()
    inp.target_position = np.asarray(goal, dtype=float).tolist()
    return _calculate(inp, dt_s)


def to_rest(
    q: ArrayLike, dq: ArrayLike, ddq: ArrayLike, max_velocity: ArrayLike, max_acceleration: ArrayLike, max_jerk: ArrayLike, dt_s: float
):
    """A jerk-limited profile from a moving state to rest, wherever that is reached.

    Args:
        q: Current positions (dof,) [rad].
        dq: Current velocities (dof,) [rad/s].
        ddq: Current accelerations (dof,) [rad/s^2].
        max_velocity: Velocity bounds (dof,) [rad/s].
        max_acceleration: Acceleration bounds (dof,) [rad/s^2].
        max_jerk: Jerk bounds (dof,) [rad/s^3].
        dt_s: Control period [s].

    Returns:
        The ``ruckig.Trajectory``.

    Raises:
        ProfileFailed: Ruckig found no braking profile.
    """
    import ruckig

    q = np.asarray(q, dtype=float)
    v_max, a_max = np.asarray(max_velocity, dtype=float), np.asarray(max_acceleration, dtype=float)
    inp = _input(len(q), v_max, a_max, max_jerk)
    inp.control_interface = ruckig.ControlInterface.Velocity
    inp.current_position = q.tolist()
    # A state from differenced commands may sit a hair beyond a bound; Ruckig rejects that.
    inp.current_velocity = np.clip(np.asarray(dq, dtype=float), -v_max, v_max).tolist()
    inp.current_acceleration = np.clip(np.asarray(ddq, dtype=float), -a_max, a_max).tolist()
    return _calculate(inp, dt_s)


def _input(dof: int, max_velocity: ArrayLike, max_acceleration: ArrayLike, max_jerk: ArrayLike):
    """An input at rest with zero targets for velocity and acceleration, and the given bounds."""
    import ruckig

    inp = ruckig.InputParameter(dof)
    inp.current_velocity = [0.0] * dof
    inp.current_acceleration = [0.0] * dof
    inp.target_velocity = [0.0] * dof
    inp.target_acceleration = [0.0] * dof
    inp.max_velocity = np.asarray(max_velocity, dtype=float).tolist()
    inp.max_acceleration = np.asarray(max_acceleration, dtype=float).tolist()
    inp.max_jerk = np.asarray(max_jerk, dtype=float).tolist()
    return inp


def _calculate(inp, dt_s: float):
    import ruckig

    dof = len(inp.current_position)
    trajectory = ruckig.Trajectory(dof)
    result = ruckig.Ruckig(dof, dt_s).calculate(inp, trajectory)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise ProfileFailed(result)
    return trajectory
