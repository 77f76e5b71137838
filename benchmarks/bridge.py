"""The franka bridge on franky-sim: state-stream latency, command round trip, 10 s trajectory
upload, and missed 1 kHz cycles, with raw pyzmq REQ/REP on loopback as the baseline in the same run.

Run: ``MUJOCO_GL=egl python benchmarks/bridge.py`` (starts franky-sim and the bridge as child
processes on 127.0.0.1 and stops them at the end; needs the ``sim`` extra).
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import zmq

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "drivers" / "franka_bridge"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from franka_bridge.protocol import Command, pack_array

from rtgrasp_robot.drivers.bridge.bridge_driver import BridgeDriver

REPO = Path(__file__).resolve().parents[1]

ECHO_SERVER = """
import sys, zmq
s = zmq.Context().socket(zmq.REP); s.bind(sys.argv[1]); print("ready", flush=True)
while True:
    s.send(s.recv())
"""


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def spawn(args: list[str], marker: str, env: dict[str, str]) -> subprocess.Popen:
    process = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env, start_new_session=True)
    deadline = time.monotonic() + 60
    for line in process.stdout:
        if marker in line:
            return process
        if time.monotonic() > deadline:
            break
    os.killpg(process.pid, signal.SIGKILL)
    raise RuntimeError(f"{args[:3]} did not start")


def percentiles(values_s: list[float]) -> str:
    ms = np.array(values_s) * 1000
    return f"p50 {np.percentile(ms, 50):.3f} ms, p99 {np.percentile(ms, 99):.3f} ms (n={len(ms)})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--round-trips", type=int, default=500)
    parser.add_argument("--states", type=int, default=1000)
    parser.add_argument("--trajectory-s", type=float, default=10.0)
    args = parser.parse_args()

    env = dict(os.environ, PYTHONUNBUFFERED="1", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(REPO / "drivers" / "franka_bridge"), env.get("PYTHONPATH", "")])
    host = f"127.{random.randint(100, 250)}.{random.randint(1, 250)}.{random.randint(1, 250)}"
    children = []
    try:
        echo_endpoint = f"tcp://127.0.0.1:{free_port()}"
        children.append(spawn([sys.executable, "-c", ECHO_SERVER, echo_endpoint], "ready", env))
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

        request = zmq.Context.instance().socket(zmq.REQ)
        request.connect(echo_endpoint)
        payload = b"x" * 64
        baseline = []
        for _ in range(args.round_trips):
            start = time.perf_counter()
            request.send(payload)
            request.recv()
            baseline.append(time.perf_counter() - start)
        request.close()
        print(f"baseline raw pyzmq REQ/REP round trip (64 B): {percentiles(baseline)}")

        driver = BridgeDriver(endpoint, state_endpoint=state_endpoint)
        driver.connect()
        trips = []
        for _ in range(args.round_trips):
            start = time.perf_counter()
            driver.client.call(Command.HEARTBEAT)
            trips.append(time.perf_counter() - start)
        print(f"bridge command round trip (heartbeat): {percentiles(trips)}")

        latencies = []
        for _ in range(args.states):
            state = driver.state()
            latencies.append(time.time() - state["pub_unix_s"])
        print(f"state-stream latency (publish -> receive): {percentiles(latencies)}")
        times = []
        for _ in range(200):
            times.append(driver.state()["time_s"])
        print(f"state-stream rate: {len(set(times)) / max(1e-9, (times[-1] - times[0])):.0f} distinct states per robot-clock second")

        q0 = driver.q_rad
        t = np.arange(0.0, args.trajectory_s + 1e-9, 0.001)
        q = np.repeat(q0[None], len(t), axis=0)
        q[:, 0] += 0.3 * (1 - np.cos(2 * np.pi * t / args.trajectory_s)) / 2
        seq = driver._next_seq
        driver._next_seq += 1
        upload = {"session": driver._session, "seq": seq, "name": "benchmark", "dt_s": 0.001, "q_rad": pack_array(q)}
        start = time.perf_counter()
        driver.client.call(Command.EXECUTE, upload, timeout_s=10.0)
        upload_s = time.perf_counter() - start
        print(
            f"upload of a {args.trajectory_s:g} s trajectory ({q.nbytes / 1e6:.2f} MB, validated by the bridge): {upload_s * 1000:.1f} ms"
        )
        wall_start = time.monotonic()
        while driver.client.call(Command.HEARTBEAT)["motion"]["phase"] in ("running", "braking"):
            time.sleep(0.05)
        wall_s = time.monotonic() - wall_start
        result = driver.client.call(Command.RESULT, {"seq": seq}, timeout_s=5.0)
        robot_t = np.frombuffer(result["t_s"]["f8"], dtype="<f8")
        cycles = len(robot_t)
        robot_s = robot_t[-1] - robot_t[0]
        print(
            f"{args.trajectory_s:g} s trajectory: {result['missed_cycles']} missed 1 kHz cycles of {cycles + result['missed_cycles']} "
            f"({100 * result['missed_cycles'] / (cycles + result['missed_cycles']):.2f}%); robot clock {robot_s:.2f} s, wall clock {wall_s:.2f} s "
            f"(franky-sim's clock runs at {robot_s / wall_s:.2f}x real time here); phase {result['motion']['phase']}"
        )
        driver.disconnect()
    finally:
        for child in reversed(children):
            if child.poll() is None:
                os.killpg(child.pid, signal.SIGTERM)
                try:
                    child.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    os.killpg(child.pid, signal.SIGKILL)
                    child.wait()


if __name__ == "__main__":
    main()
