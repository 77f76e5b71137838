"""A reflex during the recovery is cleared through the bridge's ``recover`` and the arm still goes home.

franky-sim simulates no robot errors, so the bridge runs on the panda-py backend over the fake
``panda_py`` of ``tests/franka_bridge``, which raises libfranka's reflex; the application's bridge
driver talks to it over real ZeroMQ sockets on 127.0.0.1.
"""

from __future__ import annotations

import sys
import threading

import numpy as np
import pytest
import zmq
from franka_bridge.checks import LIMITS_BY_MODEL
from franka_bridge.panda_py_backend import PandaPyBackend
from franka_bridge.server import BridgeConfig, BridgeServer

from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver
from rtgrasp_robot.errors import DriverError
from rtgrasp_robot.geometry.transforms import make_transform, top_down_rotation
from rtgrasp_robot.planning.ik import solve_ik
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.trials.recovery import HOME_NAME, RETREAT_NAME, ArmReadier
from rtgrasp_robot.workcell.build_context import safety_envelope
from rtgrasp_robot.workcell.schema import load_workcell
from tests.conftest import HOME_Q_RAD, guard_s
from tests.franka_bridge import fake_panda_py
from tests.franka_bridge.fake_panda_py import FakeFranka
from tests.franka_bridge.test_pandapy_backend import in_thread_gripper

pytestmark = pytest.mark.slow  # a bridge server and the arm's motions at the fake robot's real-time pace


@pytest.fixture
def world(monkeypatch) -> FakeFranka:
    world = FakeFranka()
    panda_py, libfranka = fake_panda_py.modules(world)
    monkeypatch.setitem(sys.modules, "panda_py", panda_py)
    monkeypatch.setitem(sys.modules, "panda_py.libfranka", libfranka)
    return world


@pytest.fixture
def driver(world):
    """The bridge (``--allow-recovery``) on the fake Panda, serving on loopback, and a driver connected to it."""
    context = zmq.Context()
    config = BridgeConfig(
        command_endpoint="tcp://127.0.0.1:*",
        state_endpoint="tcp://127.0.0.1:*",
        robot_model="panda",
        limits=LIMITS_BY_MODEL["panda"],
        allow_recovery=True,
    )
    server = BridgeServer(config, PandaPyBackend("172.16.0.2", enforce_realtime=False, gripper_factory=in_thread_gripper), context=context)
    server.start()
    done = threading.Event()
    thread = threading.Thread(target=server.serve, kwargs={"until": done}, daemon=True)
    thread.start()
    command, state = server.endpoints
    bridge_driver = BridgeDriver(command, state_endpoint=state, timeout_s=2.0)
    try:
        with bridge_driver:
            yield bridge_driver
    finally:
        done.set()
        thread.join(timeout=guard_s(10.0))
        server.close()
        context.destroy(linger=0)


def test_a_reflex_on_the_retreat_is_recovered_through_the_bridge_and_the_arm_goes_home(world, driver):
    config = load_workcell({}, "<test>")
    robot = load_robot("panda")
    home = np.array(HOME_Q_RAD)
    q_low = solve_ik(robot, make_transform(top_down_rotation(0.0), [0.45, 0.0, 0.15]), home).q_rad
    driver.execute(plan_joint_motion(home, q_low, robot.limits.scaled(0.5), name="home->low"))
    driver.gripper_grasp(0.0, 20.0)
    world.reflex_at_cycle, world.reflex_once = 40, True  # the next motion, the retreat, hits a reflex
    before = len(world.commands)
    readier = ArmReadier(driver, robot, safety_envelope(config), tuple(home), 0.5, 0.1)

    done = readier.ready()

    retreat_failed = next(s for s in done.steps if s.startswith("the retreat up failed"))
    assert "reflex" in retreat_failed and f"'{RETREAT_NAME}'" in retreat_failed, done.steps
    # the bridge recovered on its own after the failed motion, then once more on the driver's request
    assert world.recoveries == 2
    assert "recovered: the arm was where it was held" in done.steps, done.steps
    assert driver.fault is None, "the recovery cleared the bridge's error"
    assert [r.name for r in done.records] == [RETREAT_NAME, HOME_NAME], "the retreat again, from where the reflex stopped it, then home"
    stopped_at, retried_from = np.array(world.commands[before + 39][0]), np.array(world.commands[before + 40][0])
    assert np.abs(stopped_at - q_low).max() > 1e-4, "the reflex stopped the retreat part-way"
    np.testing.assert_allclose(retried_from, stopped_at, atol=1e-9, err_msg="the retry is planned from where the arm stopped")
    np.testing.assert_allclose(driver.q_rad, home, atol=1e-9)
    assert world.gripper_calls[-1][0] == "move" and world.gripper_width_m == pytest.approx(0.08), "released first"


def test_a_robot_that_reflexes_on_every_motion_stops_the_readying_with_what_was_tried(world, driver):
    robot = load_robot("panda")
    home = np.array(HOME_Q_RAD)
    q_low = solve_ik(robot, make_transform(top_down_rotation(0.0), [0.45, 0.0, 0.15]), home).q_rad
    driver.execute(plan_joint_motion(home, q_low, robot.limits.scaled(0.5), name="home->low"))
    world.reflex_at_cycle = 40  # every motion: the robot keeps stopping
    readier = ArmReadier(driver, robot, safety_envelope(load_workcell({}, "<test>")), tuple(home), 0.5, 0.1)

    from rtgrasp_robot.errors import ArmNotHomeError

    with pytest.raises(ArmNotHomeError) as caught:
        readier.ready()
    message = str(caught.value)
    assert message.count("the retreat up failed") == 2 and "recovered" in message, message
    assert isinstance(caught.value, DriverError)
