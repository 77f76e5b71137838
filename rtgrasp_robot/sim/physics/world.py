"""The ``physics`` world: the whole real chain runs, and MuJoCo decides the grasp.

``open()`` starts two children and waits until both are ready: the simulator
process (:mod:`rtgrasp_robot.sim.physics.server`: franky-sim's FR3 with the table, the objects
and the camera) and the franka bridge connected to it through pylibfranka. The bridge driver
then moves the arm as it would a real one (app → ZeroMQ → bridge → pylibfranka → libfranka
protocol → MuJoCo), while this world places objects, serves the camera's frames and reports
what the object did. ``close()`` stops the bridge, then the simulator. Their output goes to
``simulator.log`` and ``bridge.log`` in :attr:`log_dir` (the session folder, under ``run``).
"""

from __future__ import annotations

import json
import math
import os
import random
import shutil
import sys
import tempfile
import uuid
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from franka_bridge.facts import FRANKA_HAND
from numpy.typing import NDArray

from rtgrasp_robot.errors import SimulatorProcessError
from rtgrasp_robot.geometry.transforms import make_transform, rot_z
from rtgrasp_robot.net.zmq_request import request_reply
from rtgrasp_robot.rgbd import Frame
from rtgrasp_robot.sim.hand_rules import HandContact
from rtgrasp_robot.sim.physics import protocol as P
from rtgrasp_robot.sim.physics.processes import ChildProcess, first_ending
from rtgrasp_robot.sim.world import GraspSnapshot, LiftEvidence, World

if TYPE_CHECKING:
    import zmq

    from rtgrasp_robot.geometry.calibration_file import Calibration, CropConfig
    from rtgrasp_robot.objects.object_set import ObjectSpec, Placement
    from rtgrasp_robot.sim.physics.config_physics import PhysicsWorldConfig

HAND_OPEN_WIDTH_M = FRANKA_HAND.max_width_m


def _loopback_candidates(rng: random.Random, count: int = 64) -> list[str]:
    """Random 127.x.y.z addresses: franky-sim binds the fixed libfranka ports on one of them."""
    return [f"127.{rng.randrange(1, 255)}.{rng.randrange(0, 256)}.{rng.randrange(1, 255)}" for _ in range(count)]


def _hand(reply: dict) -> HandContact:
    width = reply.get("max_width_m")
    return HandContact(math.nan if width is None else float(width), float(reply.get("max_sink_m") or 0.0), reply.get("sink_where"))


class PhysicsWorld(World):
    """The workcell in franky-sim, behind the real bridge.

    Args:
        base_T_table: Table pose [m].
        calibration: The camera's true pose and intrinsics.
        objects: Every object the session may place.
        config: Timeouts and settling.
        home_q_rad: Where the arm starts (7,) [rad].
        window_sizes_px: The (width, height) of each window the session renders alone (its
            crop) [px], whose renderers the simulator makes before it serves.
    """

    name = "physics"

    def __init__(
        self,
        base_T_table: NDArray[np.float64],
        calibration: Calibration,
        objects: list[ObjectSpec],
        config: PhysicsWorldConfig,
        *,
        home_q_rad: tuple[float, ...],
        window_sizes_px: list[tuple[int, int]] | None = None,
    ) -> None:
        super().__init__(base_T_table)
        self.window_sizes_px = list(window_sizes_px or [])
        self.calibration = calibration
        self.objects = list(objects)
        self._index = {obj: i for i, obj in enumerate(self.objects)}
        self.config = config
        self.home_q_rad = home_q_rad
        self._folder = Path(tempfile.gettempdir()) / f"rtgrasp-physics-{uuid.uuid4().hex[:16]}"
        self.bridge_endpoint = f"ipc://{self._folder / 'bridge'}"
        """Where the bridge this world starts will listen: a socket file of this world's own, so no
        other process can take it between choosing and binding, as a free TCP port can be."""
        self.bridge_state_endpoint = f"ipc://{self._folder / 'bridge-state'}"
        """Where that bridge streams its state."""
        self.robot_ip: str | None = None
        """The loopback address franky-sim's libfranka servers bound (after :meth:`open`)."""
        self.simulator: ChildProcess | None = None
        self.bridge: ChildProcess | None = None
        self._socket: zmq.Socket | None = None
        self._context: zmq.Context | None = None
        self._time_s = 0.0
        self._rpc_endpoint = ""

    # ------------------------------------------------------------------ lifecycle
    def open(self) -> None:
        """Start the simulator and the bridge and wait until both serve.

        Raises:
            SimulatorProcessError: One of them did not start; its output is in the message.
        """
        import zmq

        folder = self._folder
        folder.mkdir(mode=0o700)
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        env.setdefault("MUJOCO_GL", "egl")
        try:
            logs = Path(self.log_dir) if self.log_dir is not None else folder
            logs.mkdir(parents=True, exist_ok=True)
            spec = P.SceneSpec(
                self.objects,
                self.calibration,
                self.base_T_table,
                self.home_q_rad,
                HAND_OPEN_WIDTH_M,
                _loopback_candidates(random.Random(os.getpid())),
                self.window_sizes_px,
            )
            spec_path = folder / "scene.json"
            spec_path.write_text(json.dumps(spec.to_dict()), encoding="utf-8")
            self.simulator = ChildProcess(
                "physics simulator",
                [
                    sys.executable,
                    "-m",
                    "rtgrasp_robot.sim.physics.server",
                    str(spec_path),
                    "--parent-pid",
                    str(os.getpid()),
                    "--speed",
                    repr(self.config.speed),
                ],
                logs / "simulator.log",
                env,
            )
            self.simulator.start()
            ready = self.simulator.wait_for(r"physics-sim ready robot_ip=(\S+) rpc=(\S+)", self.config.start_timeout_s)
            self.robot_ip, self._rpc_endpoint = ready.group(1), ready.group(2)
            self._context = zmq.Context()
            self._connect(self._rpc_endpoint)
            self.bridge = ChildProcess(
                "franka bridge",
                [
                    sys.executable,
                    "-m",
                    "franka_bridge",
                    "--robot-ip",
                    self.robot_ip,
                    "--model",
                    "fr3",
                    "--realtime",
                    "ignore",
                    "--bind",
                    self.bridge_endpoint,
                    "--state-bind",
                    self.bridge_state_endpoint,
                    "--parent-pid",
                    str(os.getpid()),
                    "--allow-recovery",  # a failed trial's recovery clears errors and unpushes the arm (trials/recovery.py)
                ],
                logs / "bridge.log",
                env,
            )
            self.bridge.start()
            self.bridge.wait_for(r"franka-bridge ready", self.config.start_timeout_s)
        except BaseException:
            self.close()
            raise

    def _connect(self, endpoint: str) -> None:
        import zmq

        if self._socket is not None:
            self._socket.close(linger=0)
        if self._context is None:
            self._context = zmq.Context()
        self._socket = self._context.socket(zmq.REQ)
        self._socket.setsockopt(zmq.LINGER, 0)
        self._socket.connect(endpoint)

    def close(self) -> None:
        """Stop the bridge (it holds the arm until it exits), then the simulator."""
        for child in (self.bridge, self.simulator):
            if child is not None:
                child.stop()
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
        if self._context is not None:
            self._context.term()
            self._context = None
        shutil.rmtree(self._folder, ignore_errors=True)

    def fault(self, wait_s: float = 0.0) -> str | None:
        """Which child died, how (its signal or exit code) and its log's last lines, waiting up to
        ``wait_s`` [s] for one to be seen dead; ``None`` while both run (or before :meth:`open`)."""
        return first_ending([self.simulator, self.bridge], wait_s)

    @property
    def child_pids(self) -> list[int]:
        """The process ids of the simulator and the bridge (while they run)."""
        return [c.pid for c in (self.simulator, self.bridge) if c is not None and c.pid is not None]

    def _call(self, op: str, timeout_s: float | None = None, **fields) -> dict:
        """One request to the simulator process.

        Raises:
            SimulatorProcessError: Not open, no reply in time, or the simulator died.
        """
        simulator = self.simulator
        if self._socket is None or simulator is None:
            raise SimulatorProcessError("physics simulator", "is not running; use the world as a context manager (open() first)")
        timeout_s = timeout_s or self.config.request_timeout_s
        raw = request_reply(self._socket, P.request(op, **fields), timeout_s)
        if raw is None:
            endpoint = self._rpc_endpoint
            self._connect(endpoint)  # a REQ socket whose request went unanswered cannot send again
            ending = simulator.ending()
            if ending is not None:
                raise SimulatorProcessError(simulator.name, ending)
            raise SimulatorProcessError("physics simulator", f"did not answer '{op}' within {timeout_s:.0f} s:\n{simulator.tail()}")
        try:
            reply = P.unpack_reply(raw)
        except P.ProtocolError as error:
            raise SimulatorProcessError("physics simulator", str(error)) from None
        self._time_s = float(reply.get("time_s", self._time_s))
        return reply

    # ------------------------------------------------------------------ World
    def place(self, obj: ObjectSpec, placement: Placement, base_T_tcp: NDArray[np.float64], width_m: float) -> None:
        """Put ``obj`` at ``placement`` on the table and wait until it rests (the arm stays where it is).

        Raises:
            ValueError: ``obj`` was not among the objects the world was built with.
        """
        if obj not in self._index:
            raise ValueError(f"'{obj.name}' is not one of the objects this physics world was built with")
        base_T_object = self.base_T_table @ make_transform(rot_z(placement.yaw), [placement.x, placement.y, 0.0])
        reply = self._call(
            "place",
            self.config.settle_s + self.config.request_timeout_s,
            index=self._index[obj],
            base_T_object=base_T_object.tolist(),
            settle_s=self.config.settle_s,
        )
        self.rest_z_m = float(reply["rest_z_m"])

    def render(self, calibration: Calibration) -> Frame:
        """Colour and z-depth from the simulated Kinect, rendered in the simulator process."""
        return self._frame(self._call("render"))

    def render_window(self, calibration: Calibration, crop: CropConfig) -> Frame:
        """Only the crop's pixels, drawn alone in the simulator process (a camera cut down to the
        window), as :meth:`render` gives them there."""
        return self._frame(self._call("render", window=[crop.u0_px, crop.v0_px, crop.width_px, crop.height_px]))

    @staticmethod
    def _frame(reply: dict) -> Frame:
        return Frame(color_rgb=P.unpack_image(reply["color"]), depth_m=P.unpack_image(reply["depth"]), timestamp_s=float(reply["time_s"]))

    def object_pose(self) -> NDArray[np.float64] | None:
        reply = self._call("pose")
        return None if reply["pose"] is None else np.array(reply["pose"], dtype=float)

    @property
    def evidence(self) -> LiftEvidence:
        """The object's lift every 10 ms since it settled, and the first arm-table contact."""
        if self._socket is None:
            return LiftEvidence()
        reply = self._call("evidence")
        return LiftEvidence(times_s=list(reply["times_s"]), lift_m=list(reply["lift_m"]), collision=reply["collision"], hand=_hand(reply))

    def grasp_snapshot(self) -> GraspSnapshot:
        """The fingers' record so far and the parts they touch now, from the simulator's contacts."""
        reply = self._call("grasp")
        return GraspSnapshot(_hand(reply), tuple(reply["held_parts"]))

    judges_attempts = False
    """The simulator keeps one record of the fingers per placement, so a second grasp of it
    would be judged with the first one's; ``run --attempts`` refuses this world."""

    def start_evidence(self) -> None:
        """Nothing to do: the simulator starts a trial's evidence when the object has settled."""
