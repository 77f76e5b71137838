"""Config of the ``bridge`` driver."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.drivers.driver import DriverConfig
from rtgrasp_robot.sim import WorldConfig

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver
    from rtgrasp_robot.sim import World


def _is_endpoint(value: str) -> bool:
    return value.startswith(("tcp://", "ipc://")) and ":" in value[6:]


@DriverConfig.register("bridge")
@dataclass(frozen=True, kw_only=True)
class BridgeDriverConfig(DriverConfig):
    """A Franka arm behind the franka bridge, over ZeroMQ; or franky-sim's, with a ``physics`` world."""

    endpoint: str = setting(
        "tcp://127.0.0.1:5555", help="the bridge's command endpoint", pattern=_is_endpoint, pattern_help="tcp://HOST:PORT"
    )
    state_endpoint: str = setting("", help="the bridge's state stream endpoint (empty: the command port + 1 on the same host)")
    timeout_s: float = setting(1.0, help="how long one request waits for a reply before the socket is rebuilt [s]", gt=0.0, le=60.0)
    retries: int = setting(3, help="attempts per request before the bridge counts as lost", ge=1, le=20)
    heartbeat_period_s: float = setting(
        0.05, help="heartbeat period during a motion; the bridge brakes after 250 ms of silence [s]", gt=0.0, le=0.2
    )
    server_public_key: str = setting("", help="the bridge's zmq.auth public key file (enables CurveZMQ)", path=True)
    client_secret_key: str = setting("", help="this client's zmq.auth secret key file (with server_public_key)", path=True)
    max_width_m: float = setting(FRANKA_HAND.max_width_m, help="the gripper's full opening [m]", gt=0.0, le=0.2)
    settle_timeout_s: float = setting(
        2.0, help="how long a motion waits for the arm to reach its start before uploading [s]", ge=0.0, le=10.0
    )
    world: WorldConfig | None = setting(
        None, help="a simulated world that runs the bridge itself (physics: run --world physics); none on hardware"
    )

    @property
    def simulated(self) -> bool:
        """The bridge runs in a simulated world (physics), not on an arm."""
        return self.world is not None

    def make_world(self, context_without_world: BuildContext) -> World | None:
        """The physics world, when configured; ``None`` for a real arm."""
        return None if self.world is None else self.world.make(context_without_world)

    def make(self, context: BuildContext) -> BridgeDriver:
        """Build the driver; it talks to the bridge only on ``connect()``. With a simulated world it
        talks to the bridge that world starts."""
        from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver

        world = context.world
        simulated_endpoint = getattr(world, "bridge_endpoint", None)
        if world is not None and simulated_endpoint is None:
            raise ValueError(f"the bridge driver cannot drive the {world.name} world; use --world physics, or the mock driver")
        driver = BridgeDriver(
            simulated_endpoint or self.endpoint,
            state_endpoint=getattr(world, "bridge_state_endpoint", None) or self.state_endpoint or None,
            timeout_s=self.timeout_s,
            retries=self.retries,
            heartbeat_period_s=self.heartbeat_period_s,
            server_public_key_file=context.resolve(self.server_public_key) if self.server_public_key else None,
            client_secret_key_file=context.resolve(self.client_secret_key) if self.client_secret_key else None,
            max_width_m=self.max_width_m,
            settle_timeout_s=self.settle_timeout_s,
            robot=context.robot,
        )
        driver.simulated = world is not None
        return driver
