"""When the bridge driver counts the arm as at rest (:class:`StillnessWindow`)."""

import numpy as np
import pytest

from rtgrasp_robot.drivers.bridge.stillness import STILL_WINDOW_S, StillnessWindow
from tests.conftest import HOME_Q_RAD

READ_PERIOD_S = 0.005
"""The state stream's period (200 Hz); a first still read is expected within one of the span."""
HOME = np.array(HOME_Q_RAD)


def _reads(q_of_t, count: int, start_s: float = 10.0):
    return [(start_s + k * READ_PERIOD_S, q_of_t(k * READ_PERIOD_S)) for k in range(count)]


def _first_still(window: StillnessWindow, reads) -> float | None:
    for time_s, q in reads:
        if window.add(time_s, q):
            return time_s - reads[0][0]
    return None


def test_a_joint_chattering_in_place_is_still_once_the_window_is_spanned() -> None:
    # franky-sim's joint 7 after a grasp: |dq| about 0.077 rad/s in every message, q within 8e-5 rad.
    def chatter(t_s: float) -> np.ndarray:
        q = HOME.copy()
        q[6] += 3.85e-5 * (-1) ** round(t_s / READ_PERIOD_S)
        return q

    assert _first_still(StillnessWindow(), _reads(chatter, 40)) == pytest.approx(STILL_WINDOW_S, abs=READ_PERIOD_S)


@pytest.mark.parametrize("speed_rad_s", [0.01, 0.005])
def test_a_slow_drift_is_never_still(speed_rad_s: float) -> None:
    assert _first_still(StillnessWindow(), _reads(lambda t: HOME + speed_rad_s * t, 400)) is None


def test_an_arm_trailing_its_command_is_still_only_after_it_stops() -> None:
    def trail(t_s: float) -> np.ndarray:
        return HOME + 0.02 * max(0.0, 0.2 - t_s)  # 0.1 rad/s until 0.2 s, then at rest

    assert _first_still(StillnessWindow(), _reads(trail, 200)) == pytest.approx(0.2 + STILL_WINDOW_S, abs=READ_PERIOD_S)


def test_a_clock_that_goes_back_starts_the_window_afresh() -> None:
    window = StillnessWindow()
    assert _first_still(window, _reads(lambda t: HOME, 11)) == pytest.approx(STILL_WINDOW_S, abs=READ_PERIOD_S)
    assert not window.add(1.0, HOME)  # a restarted simulator's clock
    assert _first_still(window, _reads(lambda t: HOME, 11, start_s=1.0 + READ_PERIOD_S)) == pytest.approx(STILL_WINDOW_S, abs=READ_PERIOD_S)


def test_a_window_needs_positive_bounds() -> None:
    with pytest.raises(ValueError, match="must be positive"):
        StillnessWindow(window_s=0.0)
