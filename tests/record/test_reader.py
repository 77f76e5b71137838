"""Reading .rrd files back, including ones cut short mid-write."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.errors import TrialLogError
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.reader import FILE_HEADER_BYTES, complete_prefix, read_trial_log
from rtgrasp_robot.record.trial_log import TrialLog

VIEWER_GUARD_S = 100.0
"""How long the viewer test waits for the server to listen, then for what it saved [s]: a guard
against a hang on a loaded machine (twice this stays under pytest's 300 s timeout), not a measure."""


def write_log(path: Path, samples: int = 500) -> None:
    log = TrialLog(path, "thing-1", "test")
    log.info(
        trial_id="thing-1",
        object_name="thing",
        category="toy",
        placement=1,
        x_m=0.0,
        y_m=0.01,
        yaw_rad=0.2,
        instruction="grab",
        predictor="geometric",
        driver="mock",
    )
    log.phase("captured")
    log.predictor_text("a text")
    log.phase("predicted")
    log._send_q(E.PLANNED_Q, np.arange(samples) * 0.001, np.random.default_rng(0).random((samples, 7)))
    log.phase("planned")
    log.outcome(status="failure", reason="empty_grasp", detail="nothing held", gripper_width_m=0.0)
    log.phase("outcome")
    log.close()


def test_a_complete_log_reads_back(tmp_path: Path) -> None:
    path = tmp_path / "thing-1.rrd"
    write_log(path)
    readout = read_trial_log(path)
    assert not readout.truncated
    assert readout.count(E.PLANNED_Q) == 500
    summary = readout.summary()
    assert (summary["object"], summary["placement"], summary["text"]) == ("thing", 1, "a text")
    assert (summary["status"], summary["reason"], summary["gripper_width_m"]) == ("failure", "empty_grasp", 0.0)
    assert summary["events"] == ["captured", "predicted", "planned", "outcome"]


def test_a_log_cut_anywhere_reads_up_to_its_last_whole_frame(tmp_path: Path) -> None:
    path = tmp_path / "thing-1.rrd"
    write_log(path)
    data = path.read_bytes()
    rng = np.random.default_rng(7)
    cuts = sorted({int(c) for c in rng.integers(FILE_HEADER_BYTES + 100, len(data), 12)})
    for cut in cuts:
        broken = tmp_path / f"cut-{cut}.rrd"
        broken.write_bytes(data[:cut])
        readout = read_trial_log(broken)
        assert readout.summary()["object"] == "thing"
        assert complete_prefix(data[:cut]) <= cut


def test_a_log_killed_before_its_first_flush_is_empty_not_an_error(tmp_path: Path) -> None:
    path = tmp_path / "thing-1.rrd"
    write_log(path)
    for data in (b"", path.read_bytes()[:FILE_HEADER_BYTES]):
        path.write_bytes(data)
        readout = read_trial_log(path)
        assert readout.truncated and readout.entities == set()


def test_garbage_is_a_clear_error(tmp_path: Path) -> None:
    path = tmp_path / "x.rrd"
    path.write_bytes(b"hello world, not rerun")
    with pytest.raises(TrialLogError, match="not a readable Rerun file"):
        read_trial_log(path)
    with pytest.raises(TrialLogError, match="does not exist"):
        read_trial_log(tmp_path / "missing.rrd")


def test_a_live_sink_streams_the_trial_to_a_viewer_while_the_file_is_written(tmp_path: Path) -> None:
    """``--interactive`` streams each trial to the viewer over gRPC; a headless ``rerun``
    server that saves what it receives stands in for the viewer."""
    import os
    import signal
    import socket
    import subprocess
    import sys
    import time

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    received = tmp_path / "received.rrd"
    rerun_cli = Path(sys.executable).parent / "rerun"
    server = subprocess.Popen(
        [str(rerun_cli), "--bind", "127.0.0.1", "--port", str(port), "--save", str(received)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + VIEWER_GUARD_S
        while time.monotonic() < deadline:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.1)
        log = TrialLog(tmp_path / "thing-1.rrd", "thing-1", "test", live_url=f"rerun+http://127.0.0.1:{port}/proxy")
        log.info(
            trial_id="thing-1",
            object_name="thing",
            category="toy",
            placement=1,
            x_m=0.0,
            y_m=0.0,
            yaw_rad=0.0,
            instruction="grab",
            predictor="p",
            driver="d",
        )
        log.turn(0, "user", "grab it by the handle")
        log.phase("started")
        log.close()
        deadline = time.monotonic() + VIEWER_GUARD_S
        while time.monotonic() < deadline:
            if received.exists() and read_trial_log(received).count(E.CONVERSATION):
                break
            time.sleep(0.1)
    finally:
        # the rerun script starts the viewer binary as its child: stop the whole group
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=10)
    assert read_trial_log(tmp_path / "thing-1.rrd").summary()["object"] == "thing"
    assert read_trial_log(received).values(E.CONVERSATION, "TextLog:text") == [["[0] user: grab it by the handle"]]
