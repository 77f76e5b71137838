"""The physics workcell: franky-sim's FR3 with the table, objects and camera, behind the real bridge.

``run --world physics`` starts the simulator process and the franka bridge as children, and the
whole chain runs: app -> ZeroMQ -> bridge -> pylibfranka -> libfranka protocol -> MuJoCo.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from tests.conftest import (
    HANG_GUARD_S,
    HOME_Q_RAD,
    HOUSEHOLD,
    REPO,
    guard_s,
    popen_at_a_terminal,
    subprocess_env,
    wait_for_motion,
    write_objects,
)

pytest.importorskip("franky_sim", reason="franky-sim is in the sim extra")
pytest.importorskip("pylibfranka", reason="pylibfranka is in the sim extra")
pytestmark = pytest.mark.timeout(400)

CHILD_MARKERS = ("rtgrasp_robot.sim.physics.server", "franka_bridge")


# ---------------------------------------------------------------------------- the scene, in process
def test_scene_parks_every_object_and_places_one_on_the_table(household_doc, tmp_path):
    import mujoco
    from franky_sim.mujoco_simulator import MujocoSimulator

    from rtgrasp_robot.geometry.calibration_file import load_calibration
    from rtgrasp_robot.geometry.transforms import make_transform, rot_z
    from rtgrasp_robot.objects.object_set import load_objects
    from rtgrasp_robot.sim.physics.mujoco_scene import ObjectSlots, extend_scene, park_position_m

    objects = load_objects(write_objects(tmp_path / "o.yaml", household_doc, ["blue_cup", "banana"])).objects
    base_T_table = make_transform(np.eye(3), (0.5, 0.0, 0.0))
    sim = MujocoSimulator()
    sim.init()
    sim.add_robot()
    extend_scene(sim.scene, sim.worldbody, objects, base_T_table, load_calibration(REPO / "calibration" / "sim.yaml"))
    sim.start()
    try:
        m, d = sim.model, sim.data
        for body in range(m.nbody):  # no controller runs here: keep the arm from collapsing onto the table
            if m.body(body).name.startswith("robot0_"):
                m.body_gravcomp[body] = 1.0
        slots = ObjectSlots(m, d, len(objects))
        base_T_object = base_T_table @ make_transform(rot_z(0.3), (0.05, -0.1, 0.0005))
        slots.place(1, base_T_object)
        for _ in range(600):
            mujoco.mj_step(m, d)
        rest = slots.pose()
        assert abs(rest[2, 3] - 0.0) < 0.003, "the banana rests on the table top (z = 0)"
        assert np.allclose(rest[:2, 3], base_T_object[:2, 3], atol=0.005)
        parked = m.body(slots.slots[0].body).id
        assert np.allclose(d.xpos[parked], park_position_m(0), atol=1e-6), "a parked object floats still"
        parked_geoms = set(slots.slots[0].geoms)
        assert not any({d.contact[i].geom1, d.contact[i].geom2} & parked_geoms for i in range(d.ncon))
        slots.place(0, base_T_object)  # swap: the banana goes back to its parking place
        for _ in range(300):
            mujoco.mj_step(m, d)
        assert np.allclose(d.xpos[slots.slots[1].body], park_position_m(1), atol=1e-6)
        assert abs(slots.pose()[2, 3]) < 0.003
    finally:
        sim.cleanup()


def test_simulator_requests_that_are_malformed_get_error_replies(household_doc, tmp_path):
    import msgpack

    from rtgrasp_robot.sim.physics import protocol as P
    from rtgrasp_robot.sim.physics.server import PhysicsServer

    spec = {
        "objects": [],
        "calibration": str(REPO / "calibration" / "sim.yaml"),
        "base_T_table": np.eye(4).tolist(),
        "home_q_rad": HOME_Q_RAD.tolist(),
        "hand_width_m": 0.08,
        "hostname_candidates": ["127.0.0.1"],
    }
    server = PhysicsServer(spec)
    for message in (b"\xc1", msgpack.packb([1, 2]), msgpack.packb({"v": 99, "op": "ping"}), P.request("fly")):
        reply = server.handle(message)
        assert reply["ok"] is False and reply["error"], message


def _juice_box_scene(tmp_path: Path, household_doc, host: str) -> dict:
    """A simulator's scene spec holding the juice box, its libfranka servers on ``host``."""
    from rtgrasp_robot.config.loader import to_plain
    from rtgrasp_robot.objects.object_set import load_objects

    objects = load_objects(write_objects(tmp_path / "o.yaml", household_doc, ["juice_box"])).objects
    return {
        "objects": [to_plain(o) for o in objects],
        "calibration": str(REPO / "calibration" / "sim.yaml"),
        "base_T_table": [[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],
        "home_q_rad": HOME_Q_RAD.tolist(),
        "hand_width_m": 0.08,
        "hostname_candidates": [host],
    }


def test_the_simulation_keeps_stepping_while_a_frame_renders(household_doc, tmp_path, monkeypatch):
    """libfranka drops a robot that sends no state for about a second, so a slow render (the
    first frame of an EGL context on a loaded machine) must not hold the 1 kHz loop."""
    import random

    import mujoco

    from rtgrasp_robot.sim.physics import protocol as P
    from rtgrasp_robot.sim.physics.server import PhysicsServer

    rng = random.Random(os.getpid())  # seeded, and another address in each concurrent run
    spec = _juice_box_scene(tmp_path, household_doc, f"127.{rng.randint(2, 99)}.{rng.randint(1, 250)}.{rng.randint(1, 250)}")
    real_renderer = mujoco.Renderer

    class SlowRenderer(real_renderer):
        def render(self, *args, **kwargs):
            time.sleep(0.25)  # the slow render under test
            return super().render(*args, **kwargs)

    monkeypatch.setattr(mujoco, "Renderer", SlowRenderer)
    server = PhysicsServer(spec)
    server.start()
    try:
        assert server.handle(P.request("render")) is None, "a render is answered when the frame is done"
        started, steps = server.time_s, 0
        reply = None
        while reply is None:
            server.server.run_once(realtime=True)
            steps += 1
            reply = server._advance_pending()
        assert reply["ok"], reply
        assert steps > 200 and server.time_s - started > 0.2, "the loop went on for the whole render"
        color = P.unpack_image(reply["color"])
        assert color.shape == (720, 1280, 3) and color.std() > 5
    finally:
        server.close()


def test_a_window_rendered_alone_is_the_full_frame_there_and_a_bad_window_is_refused(household_doc, tmp_path):
    from rtgrasp_robot.sim.physics import protocol as P
    from rtgrasp_robot.sim.physics.server import PhysicsServer

    spec = _juice_box_scene(tmp_path, household_doc, f"127.{os.getpid() % 200 + 2}.7.{os.getpid() % 250 + 1}")
    server = PhysicsServer(spec)
    server.start()
    try:
        server._slots.place(0, np.array([[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0.05], [0, 0, 0, 1]], dtype=float))

        def render(**fields):
            assert server.handle(P.request("render", **fields)) is None
            reply = None
            while reply is None:
                reply = server._advance_pending()
            assert reply["ok"], reply
            return P.unpack_image(reply["color"]), P.unpack_image(reply["depth"])

        full_color, full_depth = render()
        for u0, v0, width, height in ((440, 165, 400, 400), (0, 0, 64, 48), (1000, 600, 280, 120)):
            color, depth = render(window=[u0, v0, width, height])
            np.testing.assert_array_equal(depth, full_depth[v0 : v0 + height, u0 : u0 + width])
            # the rasteriser's rounding in a framebuffer of another size: a few edge pixels of each window differ
            off = np.abs(color.astype(int) - full_color[v0 : v0 + height, u0 : u0 + width]).max(axis=2)
            assert (off > 0).mean() < 1e-3, f"{(off > 0).sum()} of {off.size} pixels differ, by up to {off.max()}"
        assert (full_depth[165:565, 440:840] > 0).any() and full_color[165:565, 440:840].std() > 5, "the window holds the scene"
        assert render()[0].tobytes() == full_color.tobytes(), "the camera is put back after a window"
        for window, message in (([1200, 0, 100, 100], "leaves the 1280x720 image"), ([0, 0, 10], "whole pixels")):
            reply = server.handle(P.request("render", window=window))
            assert reply["ok"] is False and message in reply["error"], reply
    finally:
        server.close()


def test_the_crops_renderer_is_made_before_the_loop_serves_and_a_capture_makes_none(household_doc, tmp_path, monkeypatch):
    """Making a renderer holds the GIL while it uploads the scene (0.3 s idle, more under load), which
    stopped the 1 kHz loop at the first capture: the bridge, blocked in its read, fell silent."""
    import mujoco

    from rtgrasp_robot.sim.physics import protocol as P
    from rtgrasp_robot.sim.physics.server import PhysicsServer

    made: list[tuple[int, int]] = []
    real_renderer = mujoco.Renderer

    class CountedRenderer(real_renderer):
        def __init__(self, model, height, width, *args, **kwargs):
            made.append((width, height))
            super().__init__(model, height, width, *args, **kwargs)

    monkeypatch.setattr(mujoco, "Renderer", CountedRenderer)
    spec = _juice_box_scene(tmp_path, household_doc, f"127.{os.getpid() % 200 + 2}.9.{os.getpid() % 250 + 1}")
    spec["window_sizes_px"] = [[400, 400]]
    assert P.SceneSpec.from_dict(spec).to_dict()["window_sizes_px"] == [[400, 400]]
    server = PhysicsServer(spec)
    server.start()
    try:
        assert made == [(1280, 720), (400, 400)], "the full frame's and the crop's renderers, before serving"
        assert server.handle(P.request("render", window=[440, 165, 400, 400])) is None
        reply = None
        while reply is None:
            reply = server._advance_pending()
        assert reply["ok"] and P.unpack_image(reply["color"]).shape == (400, 400, 3), reply.get("error")
        assert made == [(1280, 720), (400, 400)], "a capture of the crop makes no renderer"
    finally:
        server.close()


def test_a_physics_workcell_asks_its_simulator_for_the_crops_renderer():
    from rtgrasp_robot.workcell.build import build_workcell
    from rtgrasp_robot.workcell.schema import load_workcell

    config = load_workcell(
        {"robot": {"model": "fr3"}, "driver": {"type": "bridge", "world": {"type": "physics"}}, "predictor": {"type": "geometric"}},
        "<test>",
    )
    cell = build_workcell(config, "<test>", (), with_predictor=False)
    assert cell.world.window_sizes_px == [(cell.crop.width_px, cell.crop.height_px)] == [(400, 400)]


# ---------------------------------------------------------------------------- the chain, as children
def _physics_run(tmp_path: Path, limit: int, *extra: str, objects: Path = HOUSEHOLD) -> subprocess.Popen:
    command = [
        sys.executable,
        "-m",
        "rtgrasp_robot",
        "run",
        "--objects",
        str(objects),
        "--world",
        "physics",
        "--limit",
        str(limit),
        "--predictor",
        "geometric",
        "--yes",
        "--out",
        str(tmp_path / "logs"),
        *extra,
    ]
    env = subprocess_env() | {"MUJOCO_GL": "egl"}
    return popen_at_a_terminal(command, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


class _Lines:
    """Collects a process's stderr (tqdm writes carriage returns) as lines."""

    def __init__(self, stream) -> None:
        self.text = ""
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        for chunk in iter(lambda: stream.read(1), ""):
            self.text += chunk

    def wait_for(self, prefix: str, count: int, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if sum(line.startswith(prefix) for line in self.text.replace("\r", "\n").splitlines()) >= count:
                return
            time.sleep(0.1)
        pytest.fail(f"no {count} lines starting with {prefix!r} in {timeout_s} s:\n{self.text[-3000:]}")

    def trial_lines(self) -> list[str]:
        self._thread.join(timeout=5.0)
        return [line for line in self.text.replace("\r", "\n").splitlines() if line.startswith(("ok ", "-- "))]


def _children(pid: int) -> list[psutil.Process]:
    """The simulator and bridge processes below ``pid``."""
    found = []
    for child in psutil.Process(pid).children(recursive=True):
        try:
            if any(marker in " ".join(child.cmdline()) for marker in CHILD_MARKERS):
                found.append(child)
        except psutil.NoSuchProcess:
            continue
    return found


def _wait_for_children(pid: int, timeout_s: float = 60.0) -> list[psutil.Process]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        children = _children(pid)
        if len({m for c in children for m in CHILD_MARKERS if m in " ".join(c.cmdline())}) == 2:
            return psutil.Process(pid).children(recursive=True)
        time.sleep(0.1)
    pytest.fail("the simulator and the bridge did not both start")


def _assert_all_gone(processes: list[psutil.Process], timeout_s: float = 15.0) -> None:
    _gone, alive = psutil.wait_procs(processes, timeout=timeout_s)
    assert not alive, f"orphans left behind: {[(p.pid, p.cmdline()) for p in alive]}"


def _journal(tmp_path: Path) -> list[dict]:
    session = next(p for p in (tmp_path / "logs").iterdir() if p.is_dir())
    return [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]


@pytest.mark.slow
def test_a_five_trial_physics_session_grasps_a_box_physically_with_one_log_per_trial(tmp_path, household_doc):
    """The toothpaste box's five placements (a second box added five trials of the same grasp:
    the chain's other sessions are the part-held, recovery and interruption tests below)."""
    box = write_objects(tmp_path / "box.yaml", household_doc, ["toothpaste_box"])
    process = _physics_run(tmp_path, 5, objects=box)
    lines = _Lines(process.stderr)
    descendants = _wait_for_children(process.pid)
    try:
        process.wait(timeout=guard_s(360))
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, lines.text[-3000:]
    _assert_all_gone(descendants, 5.0)
    records = _journal(tmp_path)
    assert len(records) == 5 and all(r["status"] in ("success", "failure") for r in records), lines.text[-2000:]
    session = next(p for p in (tmp_path / "logs").iterdir() if p.is_dir())
    assert sorted(p.stem for p in session.glob("*.rrd")) == sorted(r["trial"] for r in records)
    successes = [r for r in records if r["status"] == "success"]
    # the FR3's fingers in MuJoCo hold the box by friction alone, and the width the gripper reports is the box's
    assert len(successes) >= 4, [(r["trial"], r["reason"], r["detail"]) for r in records]
    assert all(r["reason"] == "lifted" and abs(r["gripper_width_m"] - 0.040) < 0.003 for r in successes), successes
    for record in records:  # each trial records the parts the fingers touched and how the hand held it
        assert "held_parts" in record and record["hand"]["max_width_m"] is not None, record
    assert all(r["held_parts"] == ["body"] and r["hand"]["max_width_m"] <= 0.0805 and r["hand"]["max_sink_m"] <= 0.002 for r in successes)

    from rtgrasp_robot.record import entities as E
    from rtgrasp_robot.record.reader import read_trial_log

    readout = read_trial_log(session / f"{successes[0]['trial']}.rrd")
    assert readout.count(E.EXECUTED_Q) > 0.9 * readout.count(E.PLANNED_Q) > 1000, "q(t) measured by the bridge is in the log"


@pytest.mark.slow
@pytest.mark.parametrize(
    ("signum", "code"),
    [
        pytest.param(signal.SIGINT, 130, id="ctrl-c"),
        pytest.param(
            signal.SIGTERM,
            143,
            id="sigterm",
            marks=pytest.mark.covered_by(
                "tests/sim/test_physics_world.py::test_ctrl_c_and_sigterm_brake_record_the_trial_as_aborted_and_stop_both_children[ctrl-c]",
                reason="one handler takes both signals (rtgrasp_robot/stops.py): past it the signal changes only its name and exit code, "
                "which tests/cli/test_stop_signals.py's SIGTERM in a trial's motion checks",
            ),
        ),
    ],
)
def test_ctrl_c_and_sigterm_brake_record_the_trial_as_aborted_and_stop_both_children(tmp_path, signum, code):
    process = _physics_run(tmp_path, 5)
    lines = _Lines(process.stderr)
    descendants = _wait_for_children(process.pid)
    lines.wait_for("ok ", 1, 120)
    wait_for_motion(tmp_path / "logs")
    process.send_signal(signum)
    process.wait(timeout=HANG_GUARD_S)
    assert process.returncode == code, lines.text[-3000:]
    _assert_all_gone(descendants)
    last = _journal(tmp_path)[-1]
    assert (last["status"], last["reason"]) == ("aborted", "interrupted"), last
    assert "the robot was brought to rest" in last["detail"], last["detail"]
    assert "--resume" in lines.text


@pytest.mark.slow
def test_a_crashed_application_leaves_no_orphans(tmp_path):
    process = _physics_run(tmp_path, 5)
    lines = _Lines(process.stderr)
    descendants = _wait_for_children(process.pid)
    lines.wait_for("ok ", 1, 120)
    process.kill()
    process.wait(timeout=10)
    _assert_all_gone(descendants, 10.0)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("marker", "child"), [("franka_bridge", "franka bridge"), ("rtgrasp_robot.sim.physics.server", "physics simulator")]
)
def test_a_dead_child_aborts_the_trial_naming_the_child_its_signal_and_its_log(tmp_path, marker, child):
    process = _physics_run(tmp_path, 5)
    lines = _Lines(process.stderr)
    descendants = _wait_for_children(process.pid)
    lines.wait_for(("ok ", "-- "), 1, guard_s(120))  # the first trial is over, lifted or not
    wait_for_motion(tmp_path / "logs", "blue_cup-2")  # heartbeats in flight
    victim = next(c for c in _children(process.pid) if marker in " ".join(c.cmdline()))
    os.killpg(victim.pid, signal.SIGKILL)
    process.wait(timeout=HANG_GUARD_S)
    assert process.returncode == 1, lines.text[-3000:]
    _assert_all_gone(descendants)
    records = _journal(tmp_path)
    last = records[-1]
    assert (last["status"], last["reason"]) == ("aborted", "connection_lost"), last
    assert last["detail"].startswith(f"the {child} (pid {victim.pid}) was killed by SIGKILL; the last lines of "), last["detail"]
    assert "CurveZMQ" not in last["detail"], "the bridge hint is for a bridge that cannot be reached, not a dead child"
    assert len(lines.trial_lines()) == len(records) == 2, "the session stops at the lost connection"
    assert "resume" in lines.text


class _HeldFingers:
    """franky-sim's robot as its gripper server sees it: the fingers stop where something holds them."""

    def __init__(self, width_m: float) -> None:
        self.hand_width = width_m

    def set_hand_goal(self, width: float, speed: float, force: float) -> None:
        pass


def _grasp_answer(width_m: float, held_at_m: float):
    """What franky-sim's gripper server answers a grasp for ``width_m`` whose fingers settle at ``held_at_m``."""
    import socket
    import struct

    from franky_sim.franka_gripper_protocol import GripperCommandStatus
    from franky_sim.franka_gripper_server import _SETTLE_STEPS, FrankaGripperServer
    from franky_sim.franka_server import MessageHeader

    server = FrankaGripperServer(_HeldFingers(held_at_m), "127.0.0.1")  # binds nothing until init()
    ours, theirs = socket.socketpair()
    with ours, theirs:
        server.start_grasp(width_m, 0.1, 20.0, 0.005, 0.005, 7, ours)
        for _ in range(_SETTLE_STEPS + 1):
            server._check_motion_state()
        reply = theirs.recv(64)
    return GripperCommandStatus(struct.unpack_from("<H", reply, MessageHeader.get_header_size("H"))[0])


def test_a_grasp_outside_tolerance_is_unsuccessful_as_on_the_hand_not_a_failure(monkeypatch):
    from franky_sim import franka_gripper_server as gripper
    from franky_sim.franka_gripper_protocol import GripperCommandStatus as Status

    from rtgrasp_robot.sim.physics.server import answer_grasps_as_the_hand_does

    pristine = gripper.BaseCommand
    while getattr(pristine, "answers_as_the_hand", False):  # a simulator built earlier in this process installed it
        pristine = pristine.__mro__[1]
    monkeypatch.setattr(gripper, "BaseCommand", pristine)  # restored after the test
    assert _grasp_answer(0.04, 0.041) == Status.kSuccess
    assert _grasp_answer(0.04, 0.0) == Status.kFail, "franky-sim's own answer, which libfranka raises as an error"
    answer_grasps_as_the_hand_does()
    answer_grasps_as_the_hand_does()
    assert _grasp_answer(0.04, 0.0) == Status.kUnsuccessful, "the simulator process answers as the hand: grasp() returns false"
    assert _grasp_answer(0.04, 0.041) == Status.kSuccess


def test_the_physics_scene_stiffens_franky_sims_fingers_and_names_the_parts(household_doc, tmp_path):
    from franky_sim.mujoco_simulator import MujocoSimulator

    from rtgrasp_robot.geometry.calibration_file import load_calibration
    from rtgrasp_robot.geometry.transforms import make_transform
    from rtgrasp_robot.objects.object_set import load_objects
    from rtgrasp_robot.sim.hand_rules import solref_attr
    from rtgrasp_robot.sim.physics.mujoco_scene import extend_scene, scene_part_of_geom

    objects = load_objects(write_objects(tmp_path / "o.yaml", household_doc, ["red_mug", "small_bowl"])).objects
    sim = MujocoSimulator()
    sim.init()
    sim.add_robot()
    extend_scene(
        sim.scene, sim.worldbody, objects, make_transform(np.eye(3), (0.5, 0.0, 0.0)), load_calibration(REPO / "calibration" / "sim.yaml")
    )
    joints = [j for j in sim.worldbody.iter("joint") if "finger_joint" in (j.get("name") or "")]
    assert len(joints) == 2 and all(j.get("solreflimit") == solref_attr() for j in joints)
    pads = [
        g
        for b in sim.worldbody.iter("body")
        if (b.get("name") or "").endswith("finger")
        for g in b.findall("geom")
        if g.get("class") != "visual"
    ]
    assert pads and all(g.get("solref") == solref_attr() for g in pads)
    names = [g.get("name") for b in sim.worldbody.iter("body") if b.get("name") == "object1" for g in b.findall("geom")]
    assert len(names) == 2 + 24, "the bowl's foot, its floor and 24 wall pieces"
    assert {scene_part_of_geom(n) for n in names} == {0, 1}


@pytest.mark.slow
@pytest.mark.covered_by(
    "tests/sim/test_physics_world.py::test_a_five_trial_physics_session_grasps_a_box_physically_with_one_log_per_trial",
    reason="that session's journal is held to the same: every trial records the parts held and the hand's widest opening "
    "and sink, and each lift holds the body within the stroke; this block is another one-part box",
)
def test_a_physics_session_records_the_part_held_and_judges_the_fingers(tmp_path, household_doc):
    block = write_objects(tmp_path / "block.yaml", household_doc, ["toy_block"])
    process = _physics_run(tmp_path, 3, objects=block)
    lines = _Lines(process.stderr)
    try:
        process.wait(timeout=300)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, lines.text[-3000:]
    records = _journal(tmp_path)
    assert len(records) == 3
    for record in records:
        assert "held_parts" in record and record["hand"]["max_width_m"] is not None, record
        if record["status"] == "success":
            assert record["held_parts"] == ["body"]
            assert record["hand"]["max_width_m"] <= 0.0805 and record["hand"]["max_sink_m"] <= 0.002
    assert sum(r["status"] == "success" for r in records) >= 2, [(r["trial"], r["reason"], r["detail"]) for r in records]
