"""Sampling Ruckig's plans: the vectorised sampler gives ``at_time``'s numbers bit for bit."""

from __future__ import annotations

import numpy as np
import pytest
from franka_bridge.profiles import rest_to_rest, to_rest

from rtgrasp_robot.planning.trajectory import CONTROL_PERIOD_S, plan_joint_motion, sample_profile
from rtgrasp_robot.robot import PANDA_LIMITS
from tests.conftest import HOME_Q_RAD


def at_times(trajectory, times_s: np.ndarray) -> np.ndarray:
    return np.array([trajectory.at_time(float(t))[:3] for t in times_s])


def control_times(trajectory) -> np.ndarray:
    steps = int(np.ceil(trajectory.duration / CONTROL_PERIOD_S - 1e-9))
    return np.append(np.arange(steps) * CONTROL_PERIOD_S, trajectory.duration)


@pytest.mark.parametrize("seed", range(6))
def test_rest_to_rest_samples_are_ruckigs_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    limits = PANDA_LIMITS.scaled(rng.uniform(0.1, 1.0))
    start = HOME_Q_RAD + rng.uniform(-0.5, 0.5, 7)
    goal = start + rng.uniform(-1.5, 1.5, 7) * (rng.uniform(size=7) > 0.25)  # some joints stay
    trajectory = rest_to_rest(start, goal, limits.dq_max_rad_s, limits.ddq_max_rad_s2, limits.dddq_max_rad_s3, CONTROL_PERIOD_S)
    times = control_times(trajectory)
    times = np.concatenate([times, times[-1] + [0.0005, 0.01]])  # and past the end
    assert np.array_equal(sample_profile(trajectory, times), at_times(trajectory, times))


def test_a_one_degree_path_profile_is_ruckigs_bit_for_bit() -> None:
    trajectory = rest_to_rest([0.0], [1.0], [0.7], [3.0], [40.0], CONTROL_PERIOD_S)
    times = control_times(trajectory)
    assert np.array_equal(sample_profile(trajectory, times), at_times(trajectory, times))


def test_a_profile_from_motion_to_rest_is_ruckigs_bit_for_bit() -> None:
    limits = PANDA_LIMITS
    moving = np.full(7, 0.3)
    trajectory = to_rest(
        HOME_Q_RAD, moving, np.zeros(7), limits.dq_max_rad_s, limits.ddq_max_rad_s2, limits.dddq_max_rad_s3, CONTROL_PERIOD_S
    )
    times = control_times(trajectory)
    assert np.array_equal(sample_profile(trajectory, times), at_times(trajectory, times))


def test_a_joint_motion_starts_and_ends_exactly_at_rest() -> None:
    goal = HOME_Q_RAD + np.array([0.4, -0.2, 0.1, 0.3, 0.0, -0.1, 0.6])
    trajectory = plan_joint_motion(HOME_Q_RAD, goal, PANDA_LIMITS.scaled(0.5))
    assert np.array_equal(trajectory.q_rad[0], HOME_Q_RAD) and np.array_equal(trajectory.q_rad[-1], goal)
    assert not trajectory.dq_rad_s[-1].any() and not trajectory.ddq_rad_s2[-1].any()
    assert len(trajectory.q_rad) == int(np.ceil(trajectory.duration_s / CONTROL_PERIOD_S - 1e-9)) + 1


def test_a_plan_that_starts_past_the_velocity_limit_brakes_first_and_is_still_ruckigs() -> None:
    import ruckig

    inp = ruckig.InputParameter(2)
    inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0, 0.0], [3.0, 0.0], [0.0, 0.0]
    inp.target_position, inp.target_velocity, inp.target_acceleration = [1.0, 0.5], [0.0, 0.0], [0.0, 0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1.0, 1.0], [5.0, 5.0], [50.0, 50.0]
    trajectory = ruckig.Trajectory(2)
    ruckig.Ruckig(2, CONTROL_PERIOD_S).calculate(inp, trajectory)
    assert trajectory.profiles[0][0].brake.duration > 0  # the braking prelude sample_profile leaves to at_time
    times = control_times(trajectory)
    assert np.array_equal(sample_profile(trajectory, times), at_times(trajectory, times))
