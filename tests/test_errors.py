import inspect
import multiprocessing
import pickle
import typing

import pytest

import rtgrasp_robot.errors as errors_module
from rtgrasp_robot.errors import (
    BridgeConnectionError,
    ConfigError,
    ConnectionLostError,
    DriverError,
    RtGraspError,
    SimulatorProcessError,
    TooFewSamplesError,
    TrajectoryLimitError,
)
from rtgrasp_robot.training.launchers import CellsFailedError
from tests.conftest import guard_s


def test_each_lost_link_is_a_connection_lost_error():
    bridge = BridgeConnectionError("tcp://127.0.0.1:5555", "no reply")
    simulator = SimulatorProcessError("physics simulator", "died (exit code 1)")
    assert isinstance(bridge, ConnectionLostError) and isinstance(bridge, DriverError)
    assert isinstance(simulator, ConnectionLostError)
    assert bridge.peer == "the bridge" and "watchdog" in bridge.on_its_own
    assert simulator.on_its_own == ""


SAMPLE = {str: "x", int: 3, float: 0.25, object: "x", bool: True}


def _every_error_class() -> list[type[RtGraspError]]:
    found, todo = [], [RtGraspError]
    while todo:
        cls = todo.pop()
        found.append(cls)
        todo.extend(cls.__subclasses__())
    return sorted(set(found), key=lambda c: c.__qualname__)


def _instance(cls: type[RtGraspError]) -> RtGraspError:
    if issubclass(cls, TrajectoryLimitError):
        return cls(2, "jerk", 9.0, 5.0, 0.1)
    if cls is TooFewSamplesError:
        return cls(3, 8, [(1, "blurred")])
    if cls is CellsFailedError:
        return cls([("lora/rt/image-wise/fold0", "jobs/1.err")], 60)
    hints = typing.get_type_hints(cls.__init__, vars(errors_module)) if cls.__init__ is not Exception.__init__ else {}
    params = [p for p in inspect.signature(cls.__init__).parameters.values() if p.name != "self" and p.kind is p.POSITIONAL_OR_KEYWORD]
    if cls.__init__ is Exception.__init__ or not params:
        return cls("what went wrong")
    args = []
    for p in params:
        hint = hints.get(p.name, str)
        origin = typing.get_origin(hint) or hint
        sequence = origin in (tuple, list) or "Sequence" in str(hint)
        args.append(("mock", "sim") if sequence and "str" in str(hint) else (0.5, 0.0, 0.2) if sequence else SAMPLE.get(origin, "x"))
    return cls(*args)


@pytest.mark.parametrize("cls", _every_error_class(), ids=lambda c: c.__name__)
def test_every_error_survives_pickling_with_its_message_and_attributes(cls: type[RtGraspError]) -> None:
    error = _instance(cls)
    again = pickle.loads(pickle.dumps(error))
    assert type(again) is cls
    assert str(again) == str(error)
    assert vars(again) == vars(error)


def _raise_config_error(path: str) -> None:
    raise ConfigError(path, "", "cannot be decoded")


def test_a_worker_processes_config_error_reaches_the_parent() -> None:
    with multiprocessing.get_context("spawn").Pool(1) as pool, pytest.raises(ConfigError, match="img.png: cannot be decoded") as caught:
        pool.apply_async(_raise_config_error, ("img.png",)).get(timeout=guard_s(120.0))
    assert caught.value.source == "img.png"
