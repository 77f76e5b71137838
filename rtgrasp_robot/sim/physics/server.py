"""``python -m rtgrasp_robot.sim.physics.server SPEC.json [--parent-pid PID] [--speed X]``: the physics workcell's simulator process.

It runs franky-sim (the libfranka robot and gripper servers over MuJoCo, one 1 ms step per
control cycle, held to real time by a :class:`~rtgrasp_robot.sim.physics.pacing.Pacer`, or to
``--speed`` times it) with the workcell added to its scene, and answers the application on a
ZeroMQ REP socket:
``place`` an object, ``render`` the camera, report the object's ``pose`` and the trial's
``evidence``. Requests are read between two physics steps of the simulation thread, which owns
the MuJoCo data. The 1 kHz loop must not stall: libfranka drops a robot that sends no state
for about a second, and the first render of an EGL context takes that long on a loaded
machine. So a render thread owns the renderer (made and warmed up before the process reports
ready) and draws a copy of the data while the simulation goes on; its reply is sent when the
image is done.

It prints ``physics-sim ready robot_ip=<address> rpc=<endpoint>`` once both servers listen, and
exits on SIGTERM or SIGINT, logging the pace it kept (simulated seconds per wall-clock second);
with ``--parent-pid`` it also dies with its parent (:func:`franka_bridge.lifetime.die_with_parent`).

A grasp whose fingers settle outside ``[width - epsilon_inner, width + epsilon_outer]`` is
answered as a Franka Hand answers it, ``kUnsuccessful`` (libfranka's ``grasp()`` returns
false), where franky-sim says ``kFail``, which libfranka raises as an error
(:func:`answer_grasps_as_the_hand_does`).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import logging
import math
import os
import queue
import signal
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rtgrasp_robot.sim.physics import protocol as P
from rtgrasp_robot.sim.physics.pacing import MAX_LAG_S, Pacer

if TYPE_CHECKING:
    from rtgrasp_robot.geometry.calibration_file import CropConfig, Intrinsics
    from rtgrasp_robot.sim.physics.mujoco_scene import ObjectSlots

log = logging.getLogger("rtgrasp_robot.sim.physics")

POLL_EVERY_STEPS = 5
SETTLED_SPEED_M_S = 0.002
EVIDENCE_PERIOD_S = 0.01
PLACE_CLEARANCE_M = 0.0005
RENDER_WARMUP_TIMEOUT_S = 120.0
STEP_S = 0.001
"""franky-sim's physics step, one libfranka control cycle [s]."""


def _window(window: Any, k: Intrinsics) -> CropConfig | None:
    """A render request's ``window`` (``[u0, v0, width, height]`` [px], or absent) as a crop.

    Raises:
        ValueError: Not four whole numbers, or a window that leaves the image.
    """
    from rtgrasp_robot.geometry.calibration_file import CropConfig

    if window is None:
        return None
    if not (isinstance(window, list) and len(window) == 4 and all(isinstance(v, int) and not isinstance(v, bool) for v in window)):
        raise ValueError(f"a render's window is [u0, v0, width, height] in whole pixels, got {window!r}")
    u0, v0, width, height = window
    if u0 < 0 or v0 < 0 or width <= 0 or height <= 0 or u0 + width > k.width_px or v0 + height > k.height_px:
        raise ValueError(f"the window {window} leaves the {k.width_px}x{k.height_px} image")
    return CropConfig(u0_px=u0, v0_px=v0, width_px=width, height_px=height)


def answer_grasps_as_the_hand_does() -> None:
    """Make franky-sim's gripper server answer a grasp outside its tolerance with
    ``kUnsuccessful``, as the Franka Hand does, instead of ``kFail``.

    libfranka raises on ``kFail`` (a command the gripper could not carry out), so the bridge
    reported a grasp that closed on nothing, or on something of another width, as a driver
    error rather than as a grasp that did not hold. The gripper server sends every reply through
    its module's ``BaseCommand.send_response``; the replacement changes only that one answer.
    Installing it twice changes nothing.
    """
    from franky_sim import franka_gripper_server as gripper
    from franky_sim.franka_gripper_protocol import GripperCommand, GripperCommandStatus

    base = gripper.BaseCommand
    if getattr(base, "answers_as_the_hand", False):
        return

    class HandCommand(base):  # type: ignore[misc, valid-type]  # franky-sim ships no types: its BaseCommand is a variable here
        answers_as_the_hand = True

        @classmethod
        def send_response(cls, client_socket, command_type, command_id, status, *args, **kwargs):
            if command_type == GripperCommand.kGrasp and status == GripperCommandStatus.kFail:
                status = GripperCommandStatus.kUnsuccessful
            return base.send_response(client_socket, command_type, command_id, status, *args, **kwargs)

    gripper.BaseCommand = HandCommand


class PhysicsServer:
    """franky-sim with the workcell, plus the application's RPC socket.

    Args:
        spec: The session's :class:`~rtgrasp_robot.sim.physics.protocol.SceneSpec` as a dict.
    """

    def __init__(self, spec: dict[str, Any]) -> None:
        import franky_sim
        from franky_sim.mujoco_simulator import MujocoSimulator

        from rtgrasp_robot.sim.physics.mujoco_scene import extend_scene

        answer_grasps_as_the_hand_does()
        scene = P.SceneSpec.from_dict(spec)
        self.scene = scene
        self.sim = MujocoSimulator()
        self.sim.init()
        self.robot = self.sim.add_robot(initial_q=scene.home_q_rad, initial_hand_width=scene.hand_width_m)
        extend_scene(self.sim.scene, self.sim.worldbody, scene.objects, scene.base_T_table, scene.calibration)
        self.server = franky_sim.SimulationServer(self.sim, hostname_candidates=scene.hostname_candidates)
        self._renderers: dict[tuple[int, int], Any] = {}
        self._render_jobs: queue.Queue = queue.Queue(maxsize=1)
        self._snapshot = None
        self._slots: ObjectSlots  # made by start(), once the scene is compiled
        self._pending: dict[str, Any] | None = None
        self._evidence = P.new_evidence()
        self._next_evidence_s = math.inf
        self.rest_z_m = 0.0

    @property
    def robot_ip(self) -> str:
        """The loopback address franky-sim's robot server bound."""
        return self.server.robot_servers[0].hostname

    def start(self) -> None:
        """Bind the libfranka servers and compile the scene."""
        import mujoco

        from rtgrasp_robot.objects.object_set import part_label
        from rtgrasp_robot.sim.physics.mujoco_scene import FINGER_BODIES, TABLE_GEOM, ObjectSlots, scene_part_of_geom

        self.server.init()
        m, d = self.sim.model, self.sim.data
        self._mj = mujoco
        self._slots = ObjectSlots(m, d, len(self.scene.objects))
        self._table_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, TABLE_GEOM)
        robot_bodies = {b for b in range(m.nbody) if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or "").startswith("robot0_")}
        self._robot_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] in robot_bodies and (m.geom_contype[g] or m.geom_conaffinity[g])}
        body_name = lambda g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or ""  # noqa: E731 - a one-line helper over this model
        self._pads = {g: body_name(g).removeprefix("robot0_") for g in self._robot_geoms if body_name(g).endswith(FINGER_BODIES)}
        self._fingers = [int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"robot0_finger_joint{k}")]) for k in (1, 2)]
        self._part_of_geom: list[dict[int, str]] = []
        for index, obj in enumerate(self.scene.objects):
            labels = {}
            for g in self._slots.slots[index].geoms:
                part = scene_part_of_geom(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "")
                if part is not None:
                    labels[g] = part_label(obj, part)
            self._part_of_geom.append(labels)
        mujoco.mj_forward(m, d)
        self._snapshot = mujoco.MjData(m)
        threading.Thread(target=self._render_loop, name="physics-render", daemon=True).start()
        self._render_now().result(timeout=RENDER_WARMUP_TIMEOUT_S)  # the EGL context's slow first frame
        self._prepare_windows()

    def _prepare_windows(self) -> None:
        """Make the renderer of each window size the session will ask for, and draw its first frame,
        before the loop serves.

        Making a renderer uploads the scene's meshes with the GIL held: 0.3 s on an idle machine
        and 0.6 s beside three busy processes for the household scene. Made at the first capture,
        that stopped the loop, so franky-sim sent no state, the bridge's blocked read held its own
        GIL, and its state stream fell silent past the application's 1 s deadline.
        """
        from rtgrasp_robot.geometry.calibration_file import CropConfig

        for width_px, height_px in self.scene.window_sizes_px:  # the workcell's crop, checked to fit the image
            window = CropConfig(u0_px=0, v0_px=0, width_px=width_px, height_px=height_px)
            self._render_now(window).result(timeout=RENDER_WARMUP_TIMEOUT_S)

    # ------------------------------------------------------------------ the loop
    def serve(self, socket, should_stop, speed: float = 1.0) -> Pacer:
        """Step at ``speed`` times real time, answering requests between steps, until
        ``should_stop()``; returns the pacer, which tells how fast it ran."""
        import zmq

        pacer = Pacer(STEP_S, speed)
        step = 0
        while not should_stop():
            self.step()
            self._observe()
            step += 1
            if self._pending is not None:
                reply = self._advance_pending()
                if reply is not None:
                    socket.send(P.pack(reply))
            elif step % POLL_EVERY_STEPS == 0 and socket.poll(0, zmq.POLLIN):
                reply = self.handle(socket.recv())
                if reply is not None:
                    socket.send(P.pack(reply))
            pacer.wait()
        return pacer

    def step(self) -> None:
        """One control cycle: franky-sim's ``SimulationServer.run_once`` (commands in, one physics
        step, states out) without its sleep, which yielded the core once a step; the pacer sleeps."""
        for robot_server in self.server.robot_servers:
            robot_server.process_commands()
        self.sim.step()
        for robot_server in self.server.robot_servers:
            robot_server.send_state()

    @property
    def time_s(self) -> float:
        """Simulation time [s]."""
        return float(self.sim.data.time)

    def _pad_contacts(self):
        """The contacts between a finger pad and the object on the table now."""
        if self._slots.active is None:
            return
        parts = self._part_of_geom[self._slots.active]
        d = self.sim.data
        for i in range(d.ncon):
            contact = d.contact[i]
            pad = self._pads.get(int(contact.geom1)) or self._pads.get(int(contact.geom2))
            part = parts.get(int(contact.geom1)) or parts.get(int(contact.geom2))
            if pad is not None and part is not None:
                yield pad, part, -float(contact.dist)

    def _observe_hand(self) -> None:
        """The fingers' widest opening and deepest sink into the object, every physics step."""
        hand = self._evidence
        width_m = float(sum(self.sim.data.qpos[a] for a in self._fingers))
        if hand["max_width_m"] is None or width_m > hand["max_width_m"]:
            hand["max_width_m"] = width_m
        for pad, part, depth in self._pad_contacts():
            if depth > hand["max_sink_m"]:
                hand["max_sink_m"], hand["sink_where"] = depth, f"{pad} on the {part} at t={self.time_s:.3f} s"

    def held_parts(self) -> list[str]:
        """The parts of the object on the table that a pad touches now, by name."""
        return sorted({part for _, part, _ in self._pad_contacts()})

    def _observe(self) -> None:
        """Record the object's lift and the first arm-table contact every 10 ms of sim time, and
        the fingers' opening and sink every step."""
        if self._slots.active is None or math.isinf(self._next_evidence_s):
            return
        self._observe_hand()
        if self.time_s < self._next_evidence_s:
            return
        self._next_evidence_s = self.time_s + EVIDENCE_PERIOD_S
        pose = self._slots.pose()
        if pose is None:  # no object on the table: no lift to record
            return
        self._evidence["times_s"].append(self.time_s)
        self._evidence["lift_m"].append(float(pose[2, 3] - self.rest_z_m))
        if self._evidence["collision"] is None:
            d = self.sim.data
            for i in range(d.ncon):
                contact = d.contact[i]
                pair = {int(contact.geom1), int(contact.geom2)}
                if self._table_geom in pair and pair & self._robot_geoms:
                    other = (pair - {self._table_geom}).pop()
                    name = self._mj.mj_id2name(self.sim.model, self._mj.mjtObj.mjOBJ_GEOM, other) or f"geom {other}"
                    self._evidence["collision"] = f"{name}/table at t={self.time_s:.3f} s"
                    break

    # ------------------------------------------------------------------ requests
    def handle(self, message: bytes) -> dict[str, Any] | None:
        """Answer one request; ``None`` when the reply comes later (``place`` settles first)."""
        try:
            request = P.unpack_request(message)
            op = request["op"]
            if op == "place":
                self._on_place(request)
                return None
            if op == "render":
                self._on_render(_window(request.get("window"), self.scene.calibration.intrinsics))
                return None
            if op == "pose":
                pose = self._slots.pose()
                return P.ok(pose=None if pose is None else pose.tolist(), rest_z_m=self.rest_z_m, time_s=self.time_s)
            if op == "evidence":
                return P.ok(**self._evidence)
            if op == "grasp":
                return P.ok(**self._evidence, held_parts=self.held_parts())
            if op == "ping":
                return P.ok(robot_ip=self.robot_ip, time_s=self.time_s)
            return P.error(f"unknown operation {op!r}")
        except (P.ProtocolError, ValueError, KeyError, TypeError) as error:
            return P.error(str(error))

    def _on_place(self, request: dict[str, Any]) -> None:
        index = int(request["index"])
        base_T_object = np.array(request["base_T_object"], dtype=float).reshape(4, 4)
        base_T_object[2, 3] += PLACE_CLEARANCE_M
        self._slots.place(index, base_T_object)
        self._mj.mj_forward(self.sim.model, self.sim.data)
        self._evidence = P.new_evidence()
        self._next_evidence_s = math.inf
        self._pending = {"op": "place", "until_s": self.time_s + float(request.get("settle_s", 0.4)), "min_s": self.time_s + 0.02}

    def _advance_pending(self) -> dict[str, Any] | None:
        pending = self._pending
        if pending is None:
            return None
        if pending["op"] == "render":
            if not pending["future"].done():
                return None
            self._pending = None
            try:
                color, depth, time_s = pending["future"].result()
            except Exception as error:  # noqa: BLE001 - reported to the application, which raises it
                return P.error(f"render failed: {error}")
            return P.ok(color=P.pack_image(color), depth=P.pack_image(depth), time_s=time_s)
        settled = self.time_s >= pending["min_s"] and self._slots.speed_m_s() < SETTLED_SPEED_M_S
        if not settled and self.time_s < pending["until_s"]:
            return None
        self._pending = None
        settled_pose = self._slots.pose()
        self.rest_z_m = 0.0 if settled_pose is None else float(settled_pose[2, 3])
        self._evidence = P.new_evidence()
        self._next_evidence_s = self.time_s
        return P.ok(rest_z_m=self.rest_z_m, time_s=self.time_s)

    def _on_render(self, window: CropConfig | None) -> None:
        self._pending = {"op": "render", "future": self._render_now(window)}

    def _render_now(self, window: CropConfig | None = None) -> concurrent.futures.Future:
        """Copy the data as it is now and hand it to the render thread, with the window of the
        image to draw (``None``: the whole image)."""
        self._mj.mj_copyData(self._snapshot, self.sim.model, self.sim.data)
        future: concurrent.futures.Future = concurrent.futures.Future()
        self._render_jobs.put((future, self.time_s, window))
        return future

    def _render_loop(self) -> None:
        """The render thread: owns the renderers, one per image size (an EGL context belongs to one
        thread). A window is drawn by a camera cut down to it (:func:`windowed_camera`)."""
        from rtgrasp_robot.sim.mujoco_world import render_rgbd, windowed_camera
        from rtgrasp_robot.sim.physics.mujoco_scene import CAMERA

        mj, m = self._mj, self.sim.model
        k = self.scene.calibration.intrinsics
        camera = mj.mj_name2id(m, mj.mjtObj.mjOBJ_CAMERA, CAMERA)
        while True:
            future, time_s, window = self._render_jobs.get()
            if future is None:
                break
            try:
                size = (k.height_px, k.width_px) if window is None else (window.height_px, window.width_px)
                if size not in self._renderers:
                    self._renderers[size] = mj.Renderer(m, *size)
                with windowed_camera(m, camera, window):
                    color, depth = render_rgbd(self._renderers[size], self._snapshot, CAMERA)
                future.set_result((color, depth, time_s))
            except Exception as error:  # noqa: BLE001 - handed to the waiting request
                future.set_exception(error)
        for renderer in self._renderers.values():
            renderer.close()

    def close(self) -> None:
        """Stop the libfranka servers and the render thread."""
        try:
            self._render_jobs.put((None, 0.0, None), timeout=2.0)
        except queue.Full:
            pass
        self.server.cleanup()
        self.sim.cleanup()


def main(argv: list[str] | None = None) -> int:
    """Run the simulator process from a scene spec file."""
    import zmq
    from franka_bridge.lifetime import die_with_parent

    parser = argparse.ArgumentParser(prog="python -m rtgrasp_robot.sim.physics.server", description=main.__doc__)
    parser.add_argument("spec", type=Path, help="the scene spec (JSON) the physics world wrote")
    parser.add_argument("--parent-pid", type=int, default=None, help="die with this process, the launcher's (Linux)")
    parser.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall-clock second (default: 1, real time)")
    args = parser.parse_args(argv)
    die_with_parent(args.parent_pid)
    os.environ.setdefault("MUJOCO_GL", "egl")
    logging.basicConfig(level=logging.WARNING, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    spec = json.loads(args.spec.read_text(encoding="utf-8"))
    stop = {"now": False}

    def request_stop(*_: object) -> None:
        stop["now"] = True

    signal.signal(signal.SIGTERM, request_stop)
    signal.signal(signal.SIGINT, request_stop)
    server = PhysicsServer(spec)
    context = zmq.Context()
    socket = context.socket(zmq.REP)
    socket.setsockopt(zmq.LINGER, 0)
    socket.bind(spec.get("rpc_bind", "tcp://127.0.0.1:*"))
    endpoint = socket.getsockopt_string(zmq.LAST_ENDPOINT)
    try:
        server.start()
        print(f"physics-sim ready robot_ip={server.robot_ip} rpc={endpoint}", flush=True)
        started = time.monotonic()
        pacer = server.serve(socket, lambda: stop["now"], args.speed)
        log.warning(
            "stopped after %.1f s: %.3f simulated s per s (asked %.3f), %d stalls over %.0f ms",
            time.monotonic() - started,
            pacer.achieved_speed(STEP_S),
            args.speed,
            pacer.lags,
            1000 * MAX_LAG_S,
        )
    finally:
        server.close()
        socket.close()
        context.term()
    return 0


if __name__ == "__main__":
    sys.exit(main())
