"""The driver base class checks every gripper command before any backend acts on it.

Each registered driver is built from its config, connected (the mock on its own, the bridge
driver to a stand-in bridge on a loopback ZeroMQ socket that records what it is asked), and
sent commands the hand cannot do: each is refused, naming the argument, and nothing reaches the
backend.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pytest
import zmq
from franka_bridge.protocol import Command, ErrorCode, Reply, Request

from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
from rtgrasp_robot.drivers.driver import Driver, DriverConfig
from rtgrasp_robot.errors import DriverNotConnectedError, GripperCommandError
from rtgrasp_robot.geometry.calibration_file import load_calibration
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.workcell.build_context import build_context
from rtgrasp_robot.workcell.schema import load_workcell
from tests.drivers.fake_bridge import answering, hello_data


@dataclass
class Connected:
    """A connected driver and what its backend was asked to do.

    Attributes:
        driver: The driver.
        acted: Whether its backend did anything with the gripper since it connected.
    """

    driver: Driver
    acted: Callable[[], bool]


def _built(name: str, overrides: dict) -> Driver:
    """The driver registered as ``name``, built by its config as a workcell builds it (no world)."""
    config = load_workcell({"driver": {"type": name, **overrides}}, "<test>")
    context = build_context(config, load_calibration(builtin_file(BUILTIN_CALIBRATION)), load_robot(config.robot.model))
    return config.driver.make(context)


@contextlib.contextmanager
def _mock() -> Iterator[Connected]:
    with _built("mock", {}) as driver:
        before = (driver.robot_time_s, driver.gripper_width_m)
        yield Connected(driver, lambda: (driver.robot_time_s, driver.gripper_width_m) != before)


@contextlib.contextmanager
def _bridge() -> Iterator[Connected]:
    asked: list[Command] = []

    def answer(request: Request) -> Reply:
        asked.append(request.command)
        data = hello_data() if request.command is Command.HELLO else {}
        return Reply(request.request_id, ErrorCode.OK, "", data)

    with answering(answer) as (endpoint, context):
        state = context.socket(zmq.PUB)  # a state stream that publishes nothing: the commands never read it
        state.setsockopt(zmq.LINGER, 0)
        try:  # a failed bind must close the socket too, or the context's term() waits forever
            # a free port of its own: the command port + 1 may be another process's (it was, once, in CI)
            state_endpoint = f"tcp://127.0.0.1:{state.bind_to_random_port('tcp://127.0.0.1')}"
            settings = {"endpoint": endpoint, "state_endpoint": state_endpoint, "timeout_s": 0.5, "retries": 1}
            with _built("bridge", settings) as driver:
                yield Connected(driver, lambda: any(c is not Command.HELLO for c in asked))
        finally:
            state.close()


CONNECT: dict[str, Callable[[], contextlib.AbstractContextManager[Connected]]] = {"mock": _mock, "bridge": _bridge}

BAD_COMMANDS = [
    ("move below zero width", lambda d: d.gripper_move(-0.001), "width_m"),
    ("move past the opening", lambda d: d.gripper_move(d.max_width_m + 0.001), "width_m"),
    ("move to no width at all", lambda d: d.gripper_move(math.nan), "width_m"),
    ("move at no speed", lambda d: d.gripper_move(0.04, 0.0), "speed_m_s"),
    ("grasp with no force", lambda d: d.gripper_grasp(0.0, 0.0), "force_n"),
    ("grasp pulling", lambda d: d.gripper_grasp(0.0, -20.0), "force_n"),
    ("grasp past the opening", lambda d: d.gripper_grasp(d.max_width_m + 0.01, 20.0), "width_m"),
    ("grasp at no speed", lambda d: d.gripper_grasp(0.0, 20.0, speed_m_s=0.0), "speed_m_s"),
    ("grasp with a negative inner tolerance", lambda d: d.gripper_grasp(0.0, 20.0, epsilon_inner_m=-0.001), "epsilon_inner_m"),
    ("grasp with a negative outer tolerance", lambda d: d.gripper_grasp(0.0, 20.0, epsilon_outer_m=-0.001), "epsilon_outer_m"),
]


def test_every_registered_driver_is_covered() -> None:
    assert sorted(CONNECT) == DriverConfig.choices(), "a new driver needs a way to connect it here"


@pytest.mark.parametrize("name", sorted(CONNECT))
@pytest.mark.parametrize("command, argument", [c[1:] for c in BAD_COMMANDS], ids=[c[0] for c in BAD_COMMANDS])
def test_a_command_the_hand_cannot_do_is_refused_before_the_backend_acts(name, command, argument) -> None:
    with CONNECT[name]() as connected:
        with pytest.raises(GripperCommandError) as info:
            command(connected.driver)
        assert info.value.argument == argument
        assert isinstance(info.value, ValueError), "callers that catch ValueError still do"
        assert not connected.acted(), f"the {name} backend acted on a refused command"


@pytest.mark.parametrize("name", sorted(CONNECT))
def test_a_gripper_command_before_connect_is_refused(name) -> None:
    overrides = {"endpoint": "tcp://127.0.0.1:9", "timeout_s": 0.1, "retries": 1} if name == "bridge" else {}
    driver = _built(name, overrides)
    with pytest.raises(DriverNotConnectedError, match="connect"):
        driver.gripper_move(0.04)
    with pytest.raises(DriverNotConnectedError, match="connect"):
        driver.gripper_grasp(0.0, 20.0)


def test_the_mock_acts_on_a_command_that_passes_the_checks() -> None:
    """The other side of the refusals above: the same connection shows a backend that acts."""
    with _mock() as connected:
        event = connected.driver.gripper_grasp(0.0, 20.0)
        assert event.action == "grasp" and connected.acted()
        np.testing.assert_allclose(connected.driver.gripper_width_m, 0.0)
