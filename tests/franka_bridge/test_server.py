"""The bridge server's dispatch and typed arguments, on a fake backend and inproc sockets."""

from __future__ import annotations

import itertools
import threading

import numpy as np
import pytest
import zmq
from franka_bridge.backend import Backend, Sample
from franka_bridge.checks import LIMITS_BY_MODEL
from franka_bridge.messages import ARGS_BY_COMMAND, GRASP_MAX_FORCE_N, GRIPPER_MAX_WIDTH_M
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
)
from franka_bridge.server import BridgeConfig, BridgeServer

from tests.conftest import HOME_Q_RAD, guard_s

_ids = itertools.count()


class StillArm(Backend):
    """An arm that holds home and a gripper that records its calls."""

    def __init__(self) -> None:
        self.gripper_calls: list[tuple] = []

    def connect(self) -> None:
        pass

    def read_once(self) -> Sample:
        return Sample(0.0, HOME_Q_RAD.copy(), np.zeros(7), HOME_Q_RAD.copy(), tuple(np.eye(4).flatten()), "Idle")

    def run_joint_position_control(self, cycle) -> None:
        finished = False
        while not finished:
            _, finished = cycle(self.read_once(), 0.001)

    def recover(self) -> None:
        pass

    def gripper_width_m(self) -> float:
        return 0.08

    def gripper_homing(self) -> tuple[bool, float]:
        self.gripper_calls.append(("homing",))
        return True, 0.08

    def gripper_move(self, width_m: float, speed_m_s: float) -> tuple[bool, float]:
        self.gripper_calls.append(("move", width_m, speed_m_s))
        return True, width_m

    def gripper_grasp(self, width_m, speed_m_s, force_n, epsilon_inner_m, epsilon_outer_m) -> tuple[bool, float]:
        self.gripper_calls.append(("grasp", width_m, speed_m_s, force_n, epsilon_inner_m, epsilon_outer_m))
        return True, width_m

    @property
    def versions(self) -> dict[str, object]:
        return {"sdk": "still-arm"}


@pytest.fixture
def bridge():
    """A started server on :class:`StillArm`; yields (server, backend)."""
    n = next(_ids)
    context = zmq.Context()
    backend = StillArm()
    config = BridgeConfig(
        command_endpoint=f"inproc://server-commands-{n}",
        state_endpoint=f"inproc://server-state-{n}",
        robot_model="fr3",
        limits=LIMITS_BY_MODEL["fr3"],
        watchdog_s=5.0,
        allow_recovery=True,
    )
    server = BridgeServer(config, backend, context=context)
    server.start()
    yield server, backend
    server.close()
    context.destroy(linger=0)


def ask(server: BridgeServer, command: Command, **args) -> Reply:
    return decode_reply(encode_reply(server.handle([encode_request(new_request(command, args, timeout_s=10.0))])))


VALID_ARGS = {
    Command.HELLO: {"protocol_version": PROTOCOL_VERSION},
    Command.EXECUTE: {"session": "s", "seq": 1, "name": "hold", "dt_s": 0.001, "q_rad": pack_array(np.tile(HOME_Q_RAD, (3, 1)))},
    Command.RESULT: {"seq": 1},
    Command.GRIPPER_MOVE: {"width_m": 0.04, "speed_m_s": 0.1},
    Command.GRIPPER_GRASP: {"width_m": 0.03, "speed_m_s": 0.1, "force_n": 20.0, "epsilon_inner_m": 0.005, "epsilon_outer_m": 0.005},
}


def test_every_command_has_typed_arguments_and_a_handler(bridge):
    server, _ = bridge
    assert set(ARGS_BY_COMMAND) == set(Command)
    for command in Command:  # in the enum's order: execute comes before result
        reply = ask(server, command, **VALID_ARGS.get(command, {}))
        assert reply.code in (ErrorCode.OK, ErrorCode.BUSY), (command, reply.message)
    assert ask(server, Command.HELLO, **VALID_ARGS[Command.HELLO]).data["versions"] == {"sdk": "still-arm"}


@pytest.mark.parametrize(
    ("command", "change", "field"),
    [
        (Command.GRIPPER_MOVE, {"width_m": GRIPPER_MAX_WIDTH_M + 0.01}, "$.width_m"),
        (Command.GRIPPER_MOVE, {"speed_m_s": 0.0}, "$.speed_m_s"),
        (Command.GRIPPER_MOVE, {"speed_m_s": float("nan")}, "$.speed_m_s"),
        (Command.GRIPPER_GRASP, {"force_n": GRASP_MAX_FORCE_N + 1}, "$.force_n"),
        (Command.GRIPPER_GRASP, {"epsilon_outer_m": float("inf")}, "$.epsilon_outer_m"),
        (Command.GRIPPER_GRASP, {"width_m": True}, "$.width_m"),
        (Command.EXECUTE, {"seq": 0}, "$.seq"),
        (Command.EXECUTE, {"name": "x" * 201}, "$.name"),
        (Command.EXECUTE, {"session": ""}, "$.session"),
        (Command.EXECUTE, {"q_rad": [1.0, 2.0]}, "$.q_rad"),
        (Command.HELLO, {"protocol_version": "2"}, "$.protocol_version"),
    ],
)
def test_arguments_out_of_range_are_refused_by_name_before_anything_moves(bridge, command, change, field):
    server, backend = bridge
    reply = ask(server, command, **{**VALID_ARGS[command], **change})
    assert reply.code is ErrorCode.BAD_ARGUMENT, reply
    assert reply.message.startswith(f"{command.value}: ") and field in reply.message
    assert backend.gripper_calls == []
    assert ask(server, Command.HEARTBEAT).data["motion"] is None


def test_a_missing_argument_is_named():
    context = zmq.Context()
    server = BridgeServer(BridgeConfig(robot_model="fr3", limits=LIMITS_BY_MODEL["fr3"]), StillArm(), context=context)
    reply = decode_reply(encode_reply(server.handle([encode_request(new_request(Command.RESULT, timeout_s=10.0))])))
    assert reply.code is ErrorCode.BAD_ARGUMENT and "missing required field `seq`" in reply.message
    context.destroy(linger=0)


def test_the_gripper_gets_the_typed_arguments(bridge):
    server, backend = bridge
    assert ask(server, Command.GRIPPER_GRASP, **VALID_ARGS[Command.GRIPPER_GRASP]).data == {
        "success": True,
        "width_m": 0.03,
        "duration_s": pytest.approx(0.0, abs=5.0),
    }
    assert backend.gripper_calls == [("grasp", 0.03, 0.1, 20.0, 0.005, 0.005)]


def test_ports_the_system_picks_are_reported_as_bound():
    context = zmq.Context()
    config = BridgeConfig(
        command_endpoint="tcp://127.0.0.1:*", state_endpoint="tcp://127.0.0.1:*", robot_model="fr3", limits=LIMITS_BY_MODEL["fr3"]
    )
    server = BridgeServer(config, StillArm(), context=context)
    server.start()
    try:
        command_endpoint, state_endpoint = server.endpoints
        assert command_endpoint.startswith("tcp://127.0.0.1:") and not command_endpoint.endswith(":*")
        assert state_endpoint.startswith("tcp://127.0.0.1:") and state_endpoint != command_endpoint
        assert ask(server, Command.HELLO, protocol_version=PROTOCOL_VERSION).data["state_endpoint"] == state_endpoint
        stop = threading.Event()
        serving = threading.Thread(target=server.serve, kwargs={"until": stop})
        serving.start()
        client = context.socket(zmq.REQ)
        client.setsockopt(zmq.LINGER, 0)
        client.connect(command_endpoint)
        client.send(encode_request(new_request(Command.HEARTBEAT, timeout_s=guard_s(10.0))))
        assert client.poll(int(guard_s(10.0) * 1000)), "the bridge answers on the port it reported"
        assert decode_reply(client.recv()).ok
        client.close()
        stop.set()
        serving.join(timeout=guard_s(10.0))
    finally:
        server.close()
        context.destroy(linger=0)
