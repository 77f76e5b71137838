"""``rtgrasp-robot run --bridge`` drives franky-sim through the real chain:
app -> ZeroMQ -> bridge -> pylibfranka -> libfranka protocol -> MuJoCo.

The camera replays frames rendered from the application's own simulated workcell; franky-sim's
world has no table or object yet (the physics workcell is not built), so the grasp outcome is
whatever the fingers meet there: the test checks the chain and the logs, not grasp success.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.reader import read_trial_log
from tests.conftest import record_frames
from tests.drivers.bridge.conftest import start_bridge

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]  # franky-sim and a bridge, as children


def test_run_with_bridge_executes_a_trial_on_franky_sim(tmp_path, sim_cell, screwdriver_objects, franky_sim):
    frames = tmp_path / "frames"
    trial_ids = record_frames(sim_cell, screwdriver_objects, frames, 1)
    bridge = start_bridge(franky_sim)
    try:
        rc = main(
            [
                "run",
                "--predictor",
                "geometric",
                "--objects",
                str(screwdriver_objects),
                "--camera",
                "files",
                "--set",
                f"camera.folder={frames}",
                "--bridge",
                bridge.endpoint,
                "--set",
                f"driver.state_endpoint={bridge.state_endpoint}",
                "--limit",
                "1",
                "--yes",
                "--out",
                str(tmp_path / "logs"),
            ]
        )
    finally:
        bridge.child.terminate()
    assert rc == 0, bridge.child.output[-2000:]
    session = next(p for p in (tmp_path / "logs").iterdir() if p.is_dir())
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    assert len(records) >= 1, records
    readout = read_trial_log(session / f"{trial_ids[0]}.rrd")
    events = [e.split(":")[0] for e in readout.summary()["events"]]
    assert events[:5] == ["started", "captured", "predicted", "planned", "executed"], records[-1].get("detail")
    planned = readout.count(E.PLANNED_Q)
    executed = readout.count(E.EXECUTED_Q)
    assert planned > 1000 and executed > 0.9 * planned, (planned, executed)
    assert np.isfinite(readout.count(E.GRIPPER_WIDTH))
