"""The panda-py backend (Panda, system 4.x, libfranka 0.9.2) driven through the bridge server.

franky-sim speaks robot server version 10 only, so nothing here reaches a simulated robot: a fake
``panda_py`` (``fake_panda_py.py``, written against panda-python 1.1.1) stands in at the panda-py
API boundary, put into ``sys.modules`` by the ``world`` fixture. The server is driven through
:meth:`BridgeServer.handle` with real protocol requests, on inproc sockets.
"""

from __future__ import annotations

import itertools
import subprocess
import sys
import time

import numpy as np
import pytest
import zmq
from franka_bridge import __main__ as bridge_main
from franka_bridge.backend import (
    COMPATIBILITY,
    BackendError,
    GripperInThread,
    PylibfrankaBackend,
)
from franka_bridge.checks import LIMITS_BY_MODEL
from franka_bridge.panda_py_backend import PandaPyBackend
from franka_bridge.protocol import (
    PROTOCOL_VERSION,
    Command,
    ErrorCode,
    Reply,
    decode_reply,
    encode_reply,
    encode_request,
    new_request,
    pack_array,
    unpack_array,
)
from franka_bridge.server import BridgeConfig, BridgeServer

from tests.conftest import HOME_Q_RAD, guard_s, subprocess_env
from tests.franka_bridge import fake_panda_py
from tests.franka_bridge.fake_panda_py import FakeFranka

ROBOT_IP = "172.16.0.2"
DELTA_RAD = np.array([0.05, -0.04, 0.03, 0.05, -0.02, 0.04, -0.05])
RESULT_TIMEOUT_S = guard_s(30.0)
_endpoint_ids = itertools.count()


def quintic(duration_s: float, delta_rad: np.ndarray = DELTA_RAD) -> np.ndarray:
    """A rest-to-rest joint motion from HOME_Q_RAD by ``delta_rad`` [rad], sampled at 1 kHz (N, 7)."""
    tau = np.linspace(0.0, 1.0, round(duration_s / 0.001) + 1)[:, None]
    return np.array(HOME_Q_RAD) + (10 * tau**3 - 15 * tau**4 + 6 * tau**5) * delta_rad


@pytest.fixture
def world(monkeypatch) -> FakeFranka:
    """The fake robot behind a fake ``panda_py`` in ``sys.modules``."""
    world = FakeFranka()
    panda_py, libfranka = fake_panda_py.modules(world)
    monkeypatch.setitem(sys.modules, "panda_py", panda_py)
    monkeypatch.setitem(sys.modules, "panda_py.libfranka", libfranka)
    return world


def in_thread_gripper(robot_ip: str) -> GripperInThread:
    return GripperInThread(robot_ip, "panda_py.libfranka")


def make_server(**config) -> tuple[BridgeServer, zmq.Context]:
    """A bridge on the panda-py backend with the Panda's limits; not started."""
    n = next(_endpoint_ids)
    bridge_config = BridgeConfig(
        command_endpoint=f"inproc://pandapy-commands-{n}",
        state_endpoint=f"inproc://pandapy-state-{n}",
        robot_model="panda",
        limits=LIMITS_BY_MODEL["panda"],
        **{"watchdog_s": 5.0, **config},
    )
    backend = PandaPyBackend(ROBOT_IP, enforce_realtime=False, gripper_factory=in_thread_gripper)
    context = zmq.Context()
    return BridgeServer(bridge_config, backend, context=context), context


@pytest.fixture
def serve(world):
    """Starts bridges on the fake (``serve(**config)``) and closes them afterwards."""
    started = []

    def start(**config) -> BridgeServer:
        server, context = make_server(**config)
        started.append((server, context))
        server.start()
        return server

    yield start
    for server, context in started:
        server.close()
        context.destroy(linger=0)


def ask(server: BridgeServer, command: Command, **args) -> Reply:
    """One request through :meth:`BridgeServer.handle`, and its reply as the client decodes it."""
    return decode_reply(encode_reply(server.handle([encode_request(new_request(command, args, timeout_s=10.0))])))


def upload(server: BridgeServer, q_rad: np.ndarray, seq: int = 1) -> None:
    reply = ask(
        server,
        Command.EXECUTE,
        session="test",
        seq=seq,
        name="quintic",
        dt_s=0.001,
        q_rad=pack_array(q_rad),
    )
    assert reply.ok, reply.message


def result(server: BridgeServer, seq: int = 1, poll_s: float = 0.01) -> dict:
    deadline = time.monotonic() + RESULT_TIMEOUT_S
    while (reply := ask(server, Command.RESULT, seq=seq)).code is ErrorCode.BUSY:
        assert time.monotonic() < deadline, "the motion did not finish"
        time.sleep(poll_s)
    assert reply.ok, reply.message
    return reply.data


def test_an_uploaded_trajectory_runs_sample_by_sample_inside_the_callback(world, serve):
    server = serve()
    q_rad = quintic(0.4)
    upload(server, q_rad)
    data = result(server)

    assert data["motion"]["phase"] == "done", data["motion"]
    commanded = np.array([q for q, _ in world.commands])
    np.testing.assert_array_equal(commanded, q_rad)  # every sample once, in order
    assert [finished for _, finished in world.commands] == [False] * (len(q_rad) - 1) + [True]
    measured = unpack_array(data["q_rad"], columns=7, max_rows=len(q_rad))
    np.testing.assert_array_equal(measured[0], HOME_Q_RAD)
    np.testing.assert_array_equal(measured[1:], q_rad[:-1])  # each state follows the last write
    np.testing.assert_array_equal(server.backend.read_once().q_rad, q_rad[-1])
    assert data["missed_cycles"] == 0
    libfranka = sys.modules["panda_py.libfranka"]
    assert world.control_calls == [
        {
            "controller_mode": libfranka.ControllerMode.kJointImpedance,
            "limit_rate": False,
            "cutoff_frequency": 1000.0,
        }
    ]


def test_the_period_libfranka_reports_indexes_the_trajectory(world, serve):
    world.late_cycles_ms = {100: 3}  # cycle 100 comes 3 ms after cycle 99
    server = serve()
    q_rad = quintic(0.3)
    upload(server, q_rad)
    data = result(server)

    expected = [*range(100), *range(102, len(q_rad))]
    np.testing.assert_array_equal([q for q, _ in world.commands], q_rad[expected])
    assert data["missed_cycles"] == 2
    assert data["motion"]["phase"] == "done"


def test_the_watchdog_brakes_inside_the_callback_and_finishes_the_motion(world, serve):
    world.cycle_sleep_s = 0.001  # about the robot's pace
    server = serve(watchdog_s=0.05)
    q_rad = quintic(3.0)
    upload(server, q_rad)
    time.sleep(0.3)  # silence: no request reaches the bridge
    data = result(server, poll_s=0.1)

    assert data["motion"]["phase"] == "stopped", data["motion"]
    assert "watchdog" in data["motion"]["reason"]
    assert len(world.commands) < len(q_rad)
    assert [finished for _, finished in world.commands].count(True) == 1
    assert world.commands[-1][1] is True
    step_rad = np.subtract(world.commands[-1][0], world.commands[-2][0])
    assert np.max(np.abs(step_rad)) < 1e-6  # at rest: under 1 mrad/s in the last cycle


def test_heartbeats_get_through_while_libfranka_keeps_the_gil(world, serve):
    # panda-py keeps the GIL through control_joint_position; the fake keeps it 0.9 ms per cycle,
    # as libfranka waits for the next state. The bridge's threads run in the callback's gaps.
    world.gil_held_wait_s = 0.0009
    interval = sys.getswitchinterval()
    sys.setswitchinterval(0.0002)  # what franka_bridge.__main__ sets
    try:
        server = serve(watchdog_s=0.25)
        q_rad = quintic(1.0)
        upload(server, q_rad)
        answered = []  # (cycles run before the ask, the reply's commanded sample, cycles run after it)
        while True:
            before = len(world.commands)
            motion = ask(server, Command.HEARTBEAT).data["motion"]
            if motion["phase"] == "running":
                answered.append((before, motion["progress"] * (len(q_rad) - 1), len(world.commands)))
            elif motion["phase"] != "idle":  # idle: not picked up yet
                break
            time.sleep(0.02)  # the client's heartbeat period, not a wait for anything
        data = result(server)
    finally:
        sys.setswitchinterval(interval)
    # The watchdog brakes after 0.25 s without a request: a motion that ran to the end got every heartbeat in time.
    assert data["motion"]["phase"] == "done", data["motion"]
    assert len(answered) > 10
    for before, sample, after in answered:  # each was answered mid-motion, with the cycle it was asked in
        assert before - 1 <= sample <= after + 1, (before, sample, after)


def test_a_reflex_fails_the_motion_and_recovers_when_allowed(world, serve):
    world.reflex_at_cycle = 50
    server = serve(allow_recovery=True)
    upload(server, quintic(0.3))
    data = result(server)

    assert data["motion"]["phase"] == "failed"
    assert "reflex" in data["motion"]["reason"]
    assert len(world.commands) == 50
    assert world.recoveries == 1


def test_without_allow_recovery_a_reflex_stays_until_the_operator_clears_it(world, serve):
    world.reflex_at_cycle = 50
    server = serve()
    upload(server, quintic(0.3))
    data = result(server)

    assert data["motion"]["phase"] == "failed"
    assert world.recoveries == 0, "recovery runs only when the config allows it"
    refused = ask(server, Command.RECOVER)
    assert refused.code == ErrorCode.READ_ONLY and "--allow-recovery" in refused.message
    assert world.recoveries == 0


def test_with_allow_recovery_the_client_may_ask_for_it(world, serve):
    server = serve(allow_recovery=True)
    assert ask(server, Command.RECOVER).code == ErrorCode.OK
    assert world.recoveries == 1


def _pushed(server: BridgeServer, world: FakeFranka, offset_rad: np.ndarray) -> np.ndarray:
    """Push the fake arm off the command it holds, as contact does; returns where it is now."""
    world.q_rad = np.array(HOME_Q_RAD) + offset_rad
    deadline = time.monotonic() + RESULT_TIMEOUT_S
    while not np.allclose(server.state().q_rad, world.q_rad):  # the control thread reads it
        assert time.monotonic() < deadline, "the bridge never read the pushed state"
        time.sleep(0.005)
    return world.q_rad.copy()


def test_recover_moves_the_hold_of_a_pushed_arm_onto_where_it_is_and_a_motion_may_start_there(world, serve):
    server = serve(allow_recovery=True)
    pushed = _pushed(server, world, np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.17, 0.0]))
    refused = ask(server, Command.EXECUTE, session="test", seq=1, name="from the hold", dt_s=0.001, q_rad=pack_array(quintic(0.3)))
    assert refused.code == ErrorCode.REJECTED_START and "measured joint 6" in refused.message, refused.message

    reply = ask(server, Command.RECOVER)

    assert reply.ok, reply.message
    assert reply.data["joint"] == 6 and abs(reply.data["relaxed_rad"] - 0.17) < 1e-9, reply.data
    assert world.recoveries == 1
    commanded = np.array([q for q, _ in world.commands])
    np.testing.assert_allclose(commanded[0], HOME_Q_RAD, atol=1e-12)  # it starts at the hold, as libfranka demands
    np.testing.assert_allclose(commanded[-1], pushed, atol=1e-12)  # and ends where the arm was pushed to
    steps = np.abs(np.diff(commanded, axis=0)).max(axis=0) / 0.001
    assert np.all(steps <= 0.1 * np.array(LIMITS_BY_MODEL["panda"].dq_max_rad_s) * (1 + 1e-6)), "within a tenth of the speed limits"
    np.testing.assert_allclose(world.q_desired_rad, pushed, atol=1e-12)
    upload(server, quintic(0.3) - np.array(HOME_Q_RAD) + pushed, seq=2)
    assert result(server, seq=2)["motion"]["phase"] == "done"


def test_recover_on_an_arm_at_its_hold_moves_nothing(world, serve):
    server = serve(allow_recovery=True)
    reply = ask(server, Command.RECOVER)
    assert reply.ok and reply.data == {"relaxed_rad": 0.0, "joint": 0}, reply
    assert world.commands == [] and world.control_calls == []


def test_the_handshake_names_panda_py_and_the_server_versions(world, serve):
    server = serve()
    versions = ask(server, Command.HELLO, protocol_version=PROTOCOL_VERSION, client="test").data["versions"]
    assert versions == {
        "sdk": "panda-py",
        "sdk_version": "1.1.1",
        "robot_server_version": 5,
        "gripper_server_version": 3,
    }
    assert ask(server, Command.STATE).data["robot_mode"] == "Idle"


@pytest.mark.parametrize(
    "attribute, words",
    [
        ("server_version", "incompatible robot server version 10"),
        ("gripper_server_version", "cannot connect to the gripper"),
    ],
)
def test_a_server_version_mismatch_stops_the_start_with_the_matrix(world, attribute, words):
    setattr(world, attribute, 10)
    server, context = make_server()
    try:
        with pytest.raises(BackendError) as caught:
            server.start()
    finally:
        server.close()
        context.destroy(linger=0)
    message = str(caught.value)
    assert words in message
    assert "speaks protocol version 10" in message  # panda-py's own words
    assert COMPATIBILITY in message


def test_an_unreadable_connect_reply_stops_the_start_with_the_matrix(world):
    # What panda-py's libfranka 0.9.2 raises against franky-sim (server version 10).
    world.connect_error = "libfranka: incorrect object size"
    server, context = make_server()
    try:
        with pytest.raises(BackendError) as caught:
            server.start()
    finally:
        server.close()
        context.destroy(linger=0)
    assert "cannot connect to the robot at 172.16.0.2" in str(caught.value)
    assert "incorrect object size" in str(caught.value)
    assert COMPATIBILITY in str(caught.value)


def test_a_panda_python_without_joint_position_control_is_refused(world, monkeypatch):
    monkeypatch.delattr(sys.modules["panda_py.libfranka"].Robot, "control_joint_position")
    with pytest.raises(BackendError, match=r"no joint-position control.*pip install panda-python"):
        PandaPyBackend(ROBOT_IP, enforce_realtime=False).connect()


def test_gripper_grasp_passes_force_and_tolerances_and_returns_the_width(world, serve):
    world.object_width_m = 0.033
    server = serve()
    grasp = {"width_m": 0.03, "speed_m_s": 0.05, "force_n": 40.0}

    inside = ask(
        server,
        Command.GRIPPER_GRASP,
        **grasp,
        epsilon_inner_m=0.001,
        epsilon_outer_m=0.004,
    )
    assert inside.ok, inside.message
    assert world.gripper_calls[-1] == ("grasp", 0.03, 0.05, 40.0, 0.001, 0.004)
    assert inside.data["success"] is True
    assert inside.data["width_m"] == pytest.approx(0.033)

    # 3 mm past the target is outside an outer tolerance of 2 mm (and inside an inner one of 4 mm).
    outside = ask(
        server,
        Command.GRIPPER_GRASP,
        **grasp,
        epsilon_inner_m=0.004,
        epsilon_outer_m=0.002,
    )
    assert outside.ok, outside.message
    assert outside.data["success"] is False
    assert outside.data["width_m"] == pytest.approx(0.033)
    assert ask(server, Command.STATE).data["gripper_width_m"] == pytest.approx(0.033)


def test_gripper_move_and_homing_return_the_settled_width(world, serve):
    server = serve()
    moved = ask(server, Command.GRIPPER_MOVE, width_m=0.02, speed_m_s=0.1)
    assert moved.ok and moved.data["success"] is True
    assert moved.data["width_m"] == pytest.approx(0.02)
    assert world.gripper_calls[-1] == ("move", 0.02, 0.1)
    homed = ask(server, Command.GRIPPER_HOMING)
    assert homed.ok and homed.data["width_m"] == pytest.approx(0.08)
    assert world.gripper_calls[-1] == ("homing",)


def test_a_missing_panda_py_gives_the_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "panda_py", None)  # import panda_py raises ImportError
    with pytest.raises(BackendError, match=r"panda-py is not installed .*pip install panda-python"):
        PandaPyBackend(ROBOT_IP, enforce_realtime=True).connect()


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--sdk", "panda-py"], PandaPyBackend),
        (["--sdk", "pylibfranka"], PylibfrankaBackend),
        (["--model", "panda"], PandaPyBackend),
        (["--model", "panda", "--sdk", "pylibfranka"], PylibfrankaBackend),
        ([], PylibfrankaBackend),
    ],
)
def test_the_sdk_option_chooses_the_backend(monkeypatch, argv, expected):
    built = []

    class RefusingServer:
        def __init__(self, config, backend, **kwargs) -> None:
            built.append(backend)

        def start(self) -> None:
            raise BackendError("not started in this test")

    monkeypatch.setattr(bridge_main, "BridgeServer", RefusingServer)
    monkeypatch.setattr(sys, "setswitchinterval", lambda interval: None)
    assert bridge_main.main(["--robot-ip", ROBOT_IP, "--realtime", "ignore", *argv]) == 3
    [backend] = built
    assert type(backend) is expected
    assert (backend.robot_ip, backend.enforce_realtime) == (ROBOT_IP, False)


def test_the_help_says_which_sdk_runs_without_sdk(capsys):
    with pytest.raises(SystemExit):
        bridge_main.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "default: panda-py with --model panda, pylibfranka with --model fr3" in text


def test_the_cli_without_panda_py_exits_3_with_the_install_hint():
    blocked = "import sys; sys.modules['panda_py'] = None; from franka_bridge.__main__ import main; sys.exit(main(sys.argv[1:]))"
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            blocked,
            "--sdk",
            "panda-py",
            "--robot-ip",
            "127.0.0.254",
            "--bind",
            "tcp://127.0.0.1:0",
            "--state-bind",
            "tcp://127.0.0.1:0",
            "--realtime",
            "ignore",
        ],
        capture_output=True,
        text=True,
        env=subprocess_env(),
        timeout=guard_s(60),
        check=False,
    )
    assert out.returncode == 3, out.stderr
    assert "panda-py is not installed" in out.stderr
    assert "pip install panda-python" in out.stderr
