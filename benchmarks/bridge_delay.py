"""The bridge's timing contract under network delay: motions on franky-sim through a TCP delay
proxy on 127.0.0.1 (``tests/drivers/delay_proxy.py``), at several one-way delays, against the
direct connection as the baseline in the same run.

For each delay it prints the heartbeat round trip (p50, p99), and how many motions of 1 s ended
``done`` and how many the bridge's 250 ms watchdog braked. The contract (``PROTOCOL.md``,
"Timing contract") says a motion stays whole while 50 ms + 2 x delay + both ends' time < 250 ms.

Run: ``MUJOCO_GL=egl python benchmarks/bridge_delay.py`` (starts franky-sim and the bridge as
child processes on 127.0.0.1 and stops them at the end; needs the ``sim`` extra).
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "drivers" / "franka_bridge"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bridge import free_port, percentiles, spawn  # benchmarks/bridge.py
from franka_bridge.protocol import Command

from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver
from rtgrasp_robot.errors import MotionStoppedError
from rtgrasp_robot.planning.trajectory import plan_joint_motion
from rtgrasp_robot.robot.limits import FR3_LIMITS
from tests.drivers.delay_proxy import DelayProxy

REPO = Path(__file__).resolve().parents[1]


def measure(endpoint: str, state_endpoint: str, delay_s: float, motions: int, trips: int) -> str:
    """One row: the heartbeat round trip and the motions' endings through ``endpoint``."""
    driver = BridgeDriver(endpoint, state_endpoint=state_endpoint, timeout_s=1.0 + 10 * delay_s)
    driver.connect()
    try:
        driver.state(timeout_s=10.0)  # the stream's first message, after its handshake
        round_trips = []
        for _ in range(trips):
            start = time.perf_counter()
            driver.client.call(Command.HEARTBEAT)
            round_trips.append(time.perf_counter() - start)
        done = braked = 0
        for k in range(motions):
            q0 = driver.q_rad
            sign = 1.0 if k % 2 == 0 else -1.0
            trajectory = plan_joint_motion(q0, q0 + sign * np.array([0.15, 0, 0, -0.1, 0, 0, 0]), FR3_LIMITS.scaled(0.2), name="delayed")
            try:
                driver.execute(trajectory)
                done += 1
            except MotionStoppedError:
                braked += 1
            driver.settle(5.0)
        return f"| {delay_s * 1000:5.0f} ms | {percentiles(round_trips)} | {done}/{motions} | {braked}/{motions} |"
    finally:
        driver.disconnect()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--delays-ms", default="0,25,50,75,100,125,150", help="one-way delays to try, comma-separated [ms]")
    parser.add_argument("--motions", type=int, default=4, help="motions per delay")
    parser.add_argument("--round-trips", type=int, default=40, help="heartbeats timed per delay")
    args = parser.parse_args()

    env = dict(os.environ, PYTHONUNBUFFERED="1", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(REPO / "drivers" / "franka_bridge"), env.get("PYTHONPATH", "")])
    host = f"127.{random.randint(100, 250)}.{random.randint(1, 250)}.{random.randint(1, 250)}"
    children = []
    try:
        children.append(
            spawn([sys.executable, "-m", "franky_sim.run_server", "-s", "mujoco", "--hostname", host], "Connect to the server", env)
        )
        endpoint, state_endpoint = f"tcp://127.0.0.1:{free_port()}", f"tcp://127.0.0.1:{free_port()}"
        children.append(
            spawn(
                [
                    sys.executable,
                    "-m",
                    "franka_bridge",
                    "--robot-ip",
                    host,
                    "--bind",
                    endpoint,
                    "--state-bind",
                    state_endpoint,
                    "--realtime",
                    "ignore",
                ],
                "franka-bridge ready",
                env,
            )
        )
        print("| one-way delay | heartbeat round trip | motions done | braked by the watchdog |")
        print("| --- | --- | --- | --- |")
        print(measure(endpoint, state_endpoint, 0.0, args.motions, args.round_trips).replace("|     0 ms |", "| direct (baseline) |", 1))
        for delay_ms in (float(d) for d in args.delays_ms.split(",")):
            with DelayProxy(endpoint, delay_ms / 1000) as commands, DelayProxy(state_endpoint, delay_ms / 1000) as states:
                print(measure(commands.endpoint, states.endpoint, delay_ms / 1000, args.motions, args.round_trips), flush=True)
    finally:
        for child in reversed(children):
            if child.poll() is None:
                os.killpg(child.pid, signal.SIGTERM)
                child.wait(timeout=10)


if __name__ == "__main__":
    main()
