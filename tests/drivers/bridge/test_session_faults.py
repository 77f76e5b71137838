"""Faults of the real chain during a ``run --bridge`` session on franky-sim, and the resume.

The bridge is stopped (SIGSTOP) or killed (SIGKILL) while the arm moves, or killed and its port
taken by something that answers garbage or an old protocol version. Each time the trial is
recorded as aborted with the cause named, the user sees the same cause in the session's last
lines, and ``run --resume`` finishes the plan once a healthy bridge serves the same address. A
50 ms delay each way between the application and the bridge leaves the session whole: the
heartbeat's budget (``PROTOCOL.md``, "Timing contract") holds up to about 90 ms.
"""

from __future__ import annotations

import contextlib
import json
import signal
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.drivers.bridge.client import StateSubscriber
from tests.conftest import HANG_GUARD_S, guard_s, python_cli, record_frames, write_objects
from tests.drivers.bridge.conftest import Bridge, arm_still, driver_for, spawn, start_bridge, wait_until
from tests.drivers.delay_proxy import DelayProxy
from tests.drivers.fake_bridge import EXPECTED_MESSAGE, FAULTY_ANSWERS, FAULTY_STATES, answering_frames, publishing

pytestmark = pytest.mark.timeout(180)

FINISHED = ("success", "failure")
STOPPED_ANSWERING = "it stopped answering within "
"""The cause of a silent bridge (then the time, the request and "its process stopped or killed")."""


@pytest.fixture(scope="module")
def one_trial(tmp_path_factory, household_doc, sim_cell) -> tuple[Path, Path, str]:
    """The screwdriver's object file and its first trial's frame, for the ``files`` camera;
    returns the object file, the frames folder and the trial id."""
    root = tmp_path_factory.mktemp("session_faults")
    objects = write_objects(root / "screwdriver.yaml", household_doc, ["screwdriver"])
    (trial_id,) = record_frames(sim_cell, objects, root / "frames", 1)
    return objects, root / "frames", trial_id


def _run(args: list[str]):
    return spawn([*python_cli(), "run", *args] + ([] if "--resume" in args else ["--predictor", "geometric"]))


def _new_session(one_trial, logs: Path, endpoint: str, state_endpoint: str):
    objects, frames, _ = one_trial
    return _run(
        [
            "--objects",
            str(objects),
            "--camera",
            "files",
            "--set",
            f"camera.folder={frames}",
            "--bridge",
            endpoint,
            "--set",
            f"driver.state_endpoint={state_endpoint}",
            "--limit",
            "1",
            "--yes",
            "--out",
            str(logs),
        ]
    )


def _journal(logs: Path) -> tuple[Path, list[dict]]:
    (session,) = [p for p in logs.iterdir() if p.is_dir()]
    return session, [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]


def _in_motion(subscriber: StateSubscriber) -> bool:
    motion = subscriber.latest(2.0)["motion"]
    return bool(motion) and motion["phase"] == "running" and motion["progress"] > 0.1


def _healthy_bridge(franky_sim: str, like: Bridge) -> Bridge:
    """A bridge on the same endpoints as ``like`` (argparse keeps the last ``--bind``)."""
    return start_bridge(franky_sim, "--allow-recovery", "--bind", like.endpoint, "--state-bind", like.state_endpoint)


def _at_rest_then_home(bridge: Bridge, home_q_rad) -> None:
    """Check through ``bridge`` that the arm came to rest after the fault, then take it home, as
    the operator's check before the resume would: on plain franky-sim, gravity leaves some poses
    of a braked arm more than ``trials/recovery.py``'s 10 mrad off their hold after its retreat,
    and the resume's own readying would then stop at ``not_home`` (the recovery's matter, not this test's)."""
    from rtgrasp_robot.planning.trajectory import plan_joint_motion
    from rtgrasp_robot.robot.limits import FR3_LIMITS

    driver = driver_for(bridge)
    try:
        assert wait_until(lambda: arm_still(driver)), "the arm came to rest"
        driver.execute(plan_joint_motion(driver.q_rad, np.array(home_q_rad), FR3_LIMITS.scaled(0.3), name="the operator's way home"))
    finally:
        driver.disconnect()


@contextlib.contextmanager
def _fault(name: str, bridge: Bridge):
    """Inflict fault ``name`` on the running ``bridge``; the fake that took its port (if any)
    serves until the block ends, and a stopped bridge is woken and killed then."""
    if name == "sigstop":
        bridge.child.process.send_signal(signal.SIGSTOP)
        try:
            yield
        finally:
            bridge.child.process.send_signal(signal.SIGCONT)
            bridge.child.kill()
        return
    bridge.child.kill(signal.SIGKILL)  # reaped: its ports are free
    if name == "sigkill":
        yield
        return
    with answering_frames(FAULTY_ANSWERS[name], bridge.endpoint), publishing(FAULTY_STATES[name], bridge.state_endpoint):
        yield


CAUSES = {
    "sigstop": STOPPED_ANSWERING,
    "sigkill": STOPPED_ANSWERING,
    "garbage": EXPECTED_MESSAGE["garbage"],
    "old-version": EXPECTED_MESSAGE["old-version"],
}
"""What the trial's record and the user's message say of each fault."""


RESUMED_AFTER = "sigstop"
"""The fault after which the test also resumes the session (see the test's docstring)."""

FAULTS = [
    pytest.param(
        fault,
        id=fault,
        marks=[
            pytest.mark.covered_by(
                "tests/drivers/bridge/test_session_faults.py::test_a_fault_mid_motion_aborts_the_trial_naming_it[sigstop]",
                reason="a killed bridge and a stopped one stop answering alike, with the same cause and message; "
                "tests/sim/test_physics_world.py's dead-child test kills the bridge with SIGKILL mid-motion",
            )
        ]
        if fault == "sigkill"
        else [],
    )
    for fault in CAUSES
]


@pytest.mark.parametrize("fault", FAULTS)
def test_a_fault_mid_motion_aborts_the_trial_naming_it(franky_sim, one_trial, sim_cell, tmp_path, fault):
    """After the stopped bridge, a resume against a healthy one finishes the plan. The other faults
    are not resumed too: a resume reads only the journal and talks to a new bridge, and every
    fault leaves the journal alike (one record, aborted for the lost connection, checked in each)."""
    logs = tmp_path / "logs"
    bridge = start_bridge(franky_sim, "--allow-recovery")
    healthy = None
    run = _new_session(one_trial, logs, bridge.endpoint, bridge.state_endpoint)
    try:
        subscriber = StateSubscriber(bridge.state_endpoint)
        try:
            assert wait_until(lambda: _in_motion(subscriber), guard_s(90.0)), run.output[-3000:]
        finally:
            subscriber.close()
        with _fault(fault, bridge):
            run.process.wait(timeout=HANG_GUARD_S)
        assert run.process.returncode == 1, run.output[-3000:]
        session, records = _journal(logs)
        (record,) = records
        assert (record["status"], record["reason"]) == ("aborted", "connection_lost"), record
        assert CAUSES[fault] in record["detail"] and bridge.endpoint in record["detail"], record["detail"]
        if fault in ("sigstop", "sigkill"):
            assert "its process stopped or killed" in record["detail"], record["detail"]
        stopped = [line for line in run.output.splitlines() if line.startswith("The session stopped: ")]
        assert len(stopped) == 1 and CAUSES[fault] in stopped[0], run.output[-3000:]
        assert f"resume with: rtgrasp-robot run --resume {session}" in run.output
        assert "Traceback" not in run.output

        healthy = _healthy_bridge(franky_sim, bridge)
        _at_rest_then_home(healthy, sim_cell.config.robot.home_q_rad)  # the next test's arm starts there too
        if fault != RESUMED_AFTER:
            return
        resumed = _run(["--resume", str(session), "--yes"])
        resumed.process.wait(timeout=HANG_GUARD_S)
        assert resumed.process.returncode == 0, resumed.output[-3000:]
        _, records = _journal(logs)
        assert [r["trial"] for r in records] == [one_trial[2]] * 2 and records[-1]["status"] in FINISHED, records[-1]
    finally:
        run.kill()
        if bridge.child.process.poll() is None:
            bridge.child.process.send_signal(signal.SIGCONT)
        bridge.child.kill()
        if healthy is not None:
            healthy.child.terminate()


def test_a_session_through_a_50_ms_delay_each_way_completes(franky_sim, one_trial, tmp_path):
    bridge = start_bridge(franky_sim, "--allow-recovery")
    try:
        with DelayProxy(bridge.endpoint, 0.05) as commands, DelayProxy(bridge.state_endpoint, 0.05) as states:
            run = _new_session(one_trial, tmp_path / "logs", commands.endpoint, states.endpoint)
            try:
                run.process.wait(timeout=HANG_GUARD_S)
            finally:
                run.kill()
            assert run.process.returncode == 0, run.output[-3000:]  # first: a failed session says why
            assert commands.chunks > 100 and states.chunks > 100, "the session went through the proxies"
        _, (record,) = _journal(tmp_path / "logs")
        assert record["status"] in FINISHED and record["reason"] != "driver_error", record
        assert "watchdog" not in record["detail"], run.output[-3000:]
    finally:
        bridge.child.terminate()


@pytest.mark.parametrize("fault", ["garbage", "old-version"])
def test_a_faulty_bridge_at_the_start_is_one_line_and_leaves_no_session(one_trial, tmp_path, fault):
    logs = tmp_path / "logs"
    with answering_frames(FAULTY_ANSWERS[fault]) as (endpoint, _):
        run = _new_session(one_trial, logs, endpoint, "tcp://127.0.0.1:1")
        run.process.wait(timeout=HANG_GUARD_S)
    assert run.process.returncode == 1, run.output
    errors = [line for line in run.output.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and errors[0].startswith(f"error: the bridge at {endpoint} ") and EXPECTED_MESSAGE[fault] in errors[0], (
        run.output
    )
    assert "Traceback" not in run.output and run.output.strip().splitlines()[-1] == errors[0]
    assert not logs.exists() or not any(logs.iterdir()), "nothing is recorded of a session whose arm never answered"
