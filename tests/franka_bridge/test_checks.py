"""The bridge's plan check agrees with the application's, and the wire codec round-trips."""

from __future__ import annotations

import numpy as np
import pytest
from franka_bridge.checks import LIMITS_BY_MODEL, CheckFailed, check_trajectory
from franka_bridge.protocol import (
    Command,
    ErrorCode,
    ProtocolError,
    Reply,
    decode_reply,
    decode_request,
    encode_reply,
    encode_request,
    new_request,
    pack_array,
    unpack_array,
)

from rtgrasp_robot.errors import TrajectoryRejectedError
from rtgrasp_robot.planning.trajectory import JointTrajectory, plan_joint_motion
from rtgrasp_robot.planning.validation import check_limits
from rtgrasp_robot.robot.limits import FR3_LIMITS, PANDA_LIMITS

HOME = np.array([0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785])


@pytest.mark.parametrize("model, app_limits", [("fr3", FR3_LIMITS), ("panda", PANDA_LIMITS)])
def test_bridge_limits_are_the_applications(model, app_limits):
    bridge = LIMITS_BY_MODEL[model]
    for name in ("q_min_rad", "q_max_rad", "dq_max_rad_s", "ddq_max_rad_s2", "dddq_max_rad_s3"):
        np.testing.assert_array_equal(getattr(bridge, name), getattr(app_limits, name))


def _variants():
    good = plan_joint_motion(HOME, HOME + np.array([0.3, -0.2, 0.1, 0.2, 0.0, 0.1, -0.3]), FR3_LIMITS.scaled(0.5))
    q = good.q_rad
    yield "good", q, HOME
    fast = q.copy()
    fast[len(q) // 2 :, 0] += 0.005
    yield "velocity step", fast, HOME
    jerky = q.copy()
    jerky[len(q) // 2, 3] += 1e-4
    yield "jerk spike", jerky, HOME
    beyond = q.copy()
    beyond[:, 5] += 3.0
    yield "position", beyond, beyond[0]
    yield "start offset", q, HOME + np.array([0, 0.1, 0, 0, 0, 0, 0])
    nan = q.copy()
    nan[10, 2] = np.nan
    yield "non-finite", nan, HOME


@pytest.mark.parametrize("label, q, measured", list(_variants()), ids=[v[0] for v in _variants()])
def test_bridge_and_application_checks_agree(label, q, measured):
    limits = LIMITS_BY_MODEL["fr3"]
    trajectory = JointTrajectory(label, 0.001, q, np.zeros_like(q), np.zeros_like(q))
    try:
        check_limits(trajectory, FR3_LIMITS, measured)
        app_refuses = False
    except (TrajectoryRejectedError, ValueError):
        app_refuses = True
    try:
        check_trajectory(q, 0.001, limits, measured)
        bridge_refuses = False
    except CheckFailed as error:
        bridge_refuses = True
        assert error.code in (ErrorCode.REJECTED_LIMIT, ErrorCode.REJECTED_START, ErrorCode.REJECTED_SHAPE)
    assert app_refuses == bridge_refuses == (label != "good")


def test_start_offset_is_reported_as_such():
    q = plan_joint_motion(HOME, HOME + 0.1, FR3_LIMITS.scaled(0.5)).q_rad
    with pytest.raises(CheckFailed, match="starts 0.1") as caught:
        check_trajectory(q, 0.001, LIMITS_BY_MODEL["fr3"], HOME - np.array([0, 0, 0.1, 0, 0, 0, 0]))
    assert caught.value.code is ErrorCode.REJECTED_START


def test_requests_replies_and_arrays_round_trip():
    q = np.random.default_rng(0).normal(size=(1234, 7))
    request = new_request(Command.EXECUTE, {"seq": 3, "q_rad": pack_array(q)}, timeout_s=2.0)
    decoded = decode_request(encode_request(request))
    assert decoded.command is Command.EXECUTE and decoded.request_id == request.request_id
    np.testing.assert_array_equal(unpack_array(decoded.args["q_rad"], columns=7, max_rows=2000), q)
    reply = decode_reply(encode_reply(Reply("abc", ErrorCode.BUSY, "still moving", {"x": 1})))
    assert reply.code is ErrorCode.BUSY and not reply.ok and reply.data == {"x": 1}


@pytest.mark.parametrize(
    "frame, code",
    [
        (b"\xc1", ErrorCode.MALFORMED),
        (b"\x93\x01\x02\x03", ErrorCode.MALFORMED),
        (b"\x81\xa1v\x02", ErrorCode.VERSION_MISMATCH),
        (b"x" * 100, ErrorCode.TOO_LARGE),
    ],
)
def test_bad_frames_raise_typed_errors(frame, code):
    with pytest.raises(ProtocolError) as caught:
        decode_request(frame, max_bytes=64)
    assert caught.value.code is code


def test_arrays_of_the_wrong_shape_are_refused():
    with pytest.raises(ProtocolError, match="shape"):
        unpack_array(pack_array(np.zeros((5, 6))), columns=7, max_rows=10)
    packed = pack_array(np.zeros((5, 7)))
    packed["f8"] = packed["f8"][:-8]
    with pytest.raises(ProtocolError, match="bytes"):
        unpack_array(packed, columns=7, max_rows=10)
