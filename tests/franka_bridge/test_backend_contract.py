"""The default ``Backend.run_joint_position_control`` drives an active-control session (pylibfranka)."""

from __future__ import annotations

import numpy as np
import pytest
from franka_bridge.backend import ControlSession, PylibfrankaBackend, Sample


class RecordingSession(ControlSession):
    """An active-control session that counts reads and records writes."""

    def __init__(self) -> None:
        self.reads = 0
        self.writes: list[tuple[list[float], bool]] = []

    def read(self) -> tuple[Sample, float]:
        self.reads += 1
        q_rad = np.full(7, float(self.reads))
        sample = Sample(
            self.reads * 0.001,
            q_rad,
            np.zeros(7),
            q_rad,
            tuple(np.eye(4).flatten()),
            "Move",
        )
        return sample, 0.001 if self.reads > 1 else 0.0

    def write(self, q_rad: np.ndarray, finished: bool) -> None:
        self.writes.append((q_rad.tolist(), finished))


def test_the_default_loop_reads_calls_the_cycle_and_writes_until_finished(monkeypatch):
    session = RecordingSession()
    backend = PylibfrankaBackend("127.0.0.1", enforce_realtime=False)
    monkeypatch.setattr(backend, "start_joint_position_control", lambda: session)
    seen = []

    def cycle(sample: Sample, period_s: float) -> tuple[np.ndarray, bool]:
        seen.append((sample.time_s, period_s))
        return sample.q_rad + 0.5, len(seen) == 5

    backend.run_joint_position_control(cycle)

    assert session.reads == 5
    assert seen == [(pytest.approx(k * 0.001), 0.0 if k == 1 else 0.001) for k in range(1, 6)]
    assert session.writes == [([k + 0.5] * 7, k == 5) for k in range(1, 6)]
