"""What a trial log holds of the simulated world, read back with Rerun's reader."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.arm import thin
from rtgrasp_robot.record.reader import read_trial_log
from rtgrasp_robot.record.trial_log import TrialLog
from rtgrasp_robot.sim.world import LiftEvidence
from tests.conftest import guard_s


def test_the_object_s_recorded_poses_move_its_frame_over_robot_time(tmp_path: Path) -> None:
    times = 10.0 + np.arange(0.0, 1.0, 0.01)
    poses = [np.eye(4) for _ in times]
    for pose, t in zip(poses, times):
        pose[:3, 3] = [0.5, 0.0, t - 10.0]
    log = TrialLog(tmp_path / "thing-1.rrd", "thing-1", "test")
    log.world_evidence(LiftEvidence(times_s=list(times), lift_m=list(times - 10.0), base_T_object=poses))
    log.close()
    readout = read_trial_log(tmp_path / "thing-1.rrd")
    keep = thin(times - times[0])
    assert readout.count(E.LIFT) == len(times)
    heights = [v[0][2] for v in readout.values(E.OBJECT, "Transform3D:translation")]
    np.testing.assert_allclose(heights, times[keep] - 10.0, atol=1e-6)
    assert readout.values(E.OBJECT, "TransformAxes3D:axis_length")


def _recording_threads() -> int:
    """Threads of this process that belong to a Rerun recording stream (its batcher)."""
    tasks = Path("/proc/self/task")
    return sum(1 for task in tasks.iterdir() if (task / "comm").read_text().startswith("RecordingStream"))


def test_a_session_of_trial_logs_keeps_no_finished_recording_alive(tmp_path: Path) -> None:
    import rerun as rr

    image = np.zeros((100, 100, 3), np.uint8)

    def one_trial(k: int) -> None:
        log = TrialLog(tmp_path / f"thing-{k}.rrd", f"thing-{k}", "test")
        log.rec.log(E.CROP, rr.Image(image))
        log.close()

    one_trial(0)
    one_trial(1)
    settled = _recording_threads()
    for k in range(2, 12):
        one_trial(k)
    assert _recording_threads() <= settled, "every finished trial's recording stream is freed, with its threads and data"
    assert read_trial_log(tmp_path / "thing-11.rrd").count(E.CROP) == 1
    printed = subprocess.run(
        [str(Path(sys.executable).parent / "rerun"), "rrd", "print", "-v", str(tmp_path / "thing-11.rrd")],
        capture_output=True,
        check=False,
        text=True,
        timeout=guard_s(120),
    )
    assert printed.returncode == 0 and "Blueprint" in printed.stdout, "a later trial's file still carries the viewer's layout"


class _DeadWriter:
    """A recording stream whose file writer died, as Rerun's on a full disk: every flush fails, and
    finishing it would block forever."""

    def __init__(self, real) -> None:
        self.real = real
        self.flushes = 0

    def flush(self, timeout_sec: float) -> None:
        self.flushes += 1
        raise RuntimeError("Flush timed out - not all log messages were sent")

    def disconnect(self) -> None:
        raise AssertionError("disconnect() blocks forever on a stream whose writer died")

    def __getattr__(self, name: str):
        return getattr(self.real, name)


def test_a_log_whose_flush_failed_is_never_flushed_or_finished_again_and_the_program_must_leave_hard(tmp_path: Path, monkeypatch) -> None:
    from rtgrasp_robot.record import trial_log

    monkeypatch.setattr(trial_log, "_WEDGED_STREAMS", [])
    log = TrialLog(tmp_path / "thing-1.rrd", "thing-1", "test")
    real = log.rec
    log.rec = dead = _DeadWriter(real)
    assert not trial_log.wedged_recordings()
    try:
        for _ in range(2):
            with pytest.raises(RuntimeError, match="timed out"):
                log.phase("capture")
        assert dead.flushes == 1, "the second phase does not wait on the dead writer again"
        log.close()  # returns: no flush, no disconnect
        assert dead.flushes == 1 and trial_log.wedged_recordings()
    finally:
        log.rec = real
        real.disconnect()


def test_the_entry_point_leaves_through_os_exit_only_when_a_log_is_wedged(monkeypatch) -> None:
    import os

    from rtgrasp_robot.cli import main as cli_main
    from rtgrasp_robot.record import trial_log

    class HardExit(Exception):
        pass

    def hard_exit(code: int) -> None:
        raise HardExit(code)

    monkeypatch.setattr(cli_main, "main", lambda argv=None: 2)
    monkeypatch.setattr(os, "_exit", hard_exit)
    monkeypatch.setattr(trial_log, "_WEDGED_STREAMS", [])
    with pytest.raises(SystemExit) as done:
        cli_main.entry()
    assert done.value.code == 2
    monkeypatch.setattr(trial_log, "_WEDGED_STREAMS", [object()])
    with pytest.raises(HardExit) as hard:
        cli_main.entry()
    assert hard.value.args == (2,), "a wedged log ends the process with os._exit, keeping the exit code"


def _blueprint_entities(path: Path) -> list[str]:
    """The entity paths of the file's layout, each view's and container's id replaced by ``ID``."""
    import re

    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    (store,) = reader.blueprints()
    paths = {chunk.entity_path for chunk in reader.stream(store=store).collect().stream()}
    return sorted(re.sub(r"[0-9a-f]{8}(-[0-9a-f]{4}){3}-[0-9a-f]{12}", "ID", p) for p in paths)


def test_every_trial_log_holds_the_whole_default_layout(tmp_path: Path) -> None:
    for i in range(3):  # the layout goes through one blueprint stream, whose sink each send drains
        log = TrialLog(tmp_path / f"thing-{i}.rrd", f"thing-{i}", "test")
        log.phase("started")
        log.close()
    layouts = [_blueprint_entities(tmp_path / f"thing-{i}.rrd") for i in range(3)]
    assert layouts[0].count("/view/ID") == 6 and "/container/ID" in layouts[0], layouts[0]  # the six views of replay_blueprint
    assert layouts[1] == layouts[0] and layouts[2] == layouts[0]
