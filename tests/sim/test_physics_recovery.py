"""A bad grasp in the physics world ends its trial, not the session: the chain app -> ZeroMQ ->
bridge -> pylibfranka -> franky-sim, with a scripted grasp that presses the hand on a wide box."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from rtgrasp_robot.geometry.deprojection import project_to_crop
from rtgrasp_robot.geometry.transforms import invert
from rtgrasp_robot.objects.object_set import TrialSpec, load_objects
from rtgrasp_robot.predictors.predictor import GraspPrediction
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.outcome import Status
from rtgrasp_robot.trials.operator import Operator
from tests.conftest import REPO, subprocess_env, write_objects

pytest.importorskip("franky_sim", reason="franky-sim is in the sim extra")
pytest.importorskip("pylibfranka", reason="pylibfranka is in the sim extra")
pytestmark = pytest.mark.timeout(400)

WIDE_BOX_M = (0.14, 0.14, 0.05)
"""Wider than the open hand (80 mm) both ways: fingers that come down on it land on its top."""


def _wide_box(path):
    x, y, z = WIDE_BOX_M
    doc = {
        "objects": [
            {
                "name": "wide_box",
                "category": "box",
                "instruction": "Lift the wide box.",
                "mass_kg": 0.3,
                "rgba": [0.8, 0.7, 0.3, 1.0],
                "shape": [{"type": "box", "size": [x, y, z], "pos": [0.0, 0.0, z / 2]}],
                "placements": [{"x": 0.02 * k, "y": -0.02 * k, "yaw": 0.3 * k} for k in range(5)],
            }
        ]
    }
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


class _OnTop:
    """Predicts the grasp at the placed object's centre: the hand comes down onto the box's top."""

    name = "on-top"

    def __init__(self, cell) -> None:
        self.cell = cell
        self.trial: TrialSpec | None = None

    def predict(self, observation):
        crop, p = observation.crop, self.trial.placement
        origin = np.array(self.cell.config.table.origin_m)
        top = origin + np.array([p.x, p.y, WIDE_BOX_M[2]])
        u, v = project_to_crop(invert(self.cell.calibration.base_T_camera), crop.intrinsics, top)
        h, w = crop.depth_m.shape
        return GraspPrediction(x=u / w, y=v / h, theta_rad=0.0, text="scripted: the centre of the wide box")


@pytest.mark.slow
def test_a_hand_pressed_on_a_wide_box_fails_its_trial_with_a_reason_and_the_next_trial_starts_from_home(tmp_path):
    from rtgrasp_robot.trials.listing import all_trials
    from rtgrasp_robot.trials.loop import TrialRunner
    from rtgrasp_robot.workcell.build import build_workcell
    from rtgrasp_robot.workcell.schema import load_workcell

    objects = load_objects(_wide_box(tmp_path / "wide.yaml"))
    config = load_workcell({"robot": {"model": "fr3"}, "driver": {"type": "bridge", "world": {"type": "physics"}}}, "<test>")
    cell = build_workcell(config, "<test>", objects.objects)
    predictor = cell.predictor = _OnTop(cell)
    trials = all_trials(objects)[:2]
    session = SessionDir.create(tmp_path, "press", {"workcell": {}})
    cell.world.log_dir = session.path
    home = np.array(config.robot.home_q_rad)
    at_capture = []
    with cell.world, cell.camera, cell.driver:
        capture = cell.camera.capture_crop  # what a trial's capture calls

        def watched_capture(*args):
            at_capture.append((cell.driver.q_rad.copy(), cell.driver.q_measured_rad.copy(), cell.driver.gripper_width_m))
            return capture(*args)

        cell.camera.capture_crop = watched_capture
        runner = TrialRunner(cell, session, Operator(assume_yes=True, say=lambda text: None))
        outcomes = []
        for trial in trials:
            predictor.trial = trial
            outcomes.append(runner.run(trial))
        bridge_log = (session.path / "bridge.log").read_text()

    first, second = outcomes
    records = [json.loads(line) for line in (session.path / "journal.jsonl").read_text().splitlines()]
    assert [r["trial"] for r in records] == [t.trial_id for t in trials], "both trials ran: the press did not stop the session"
    assert first.status == Status.FAILURE and first.reason and first.detail, (first.reason, first.detail)
    assert first.reason == "driver_error" and "the bridge refused 'grasp->lift'" in first.detail, first.detail
    recovery = first.detail.split("; recovery: ", 1)[1]
    steps = ["off its hold at joint", "recovered: the hold moved", "retreated 100 mm up", "went home"]
    assert all(step in recovery for step in steps), recovery
    assert sorted(steps, key=recovery.index) == steps, "unpushed, then up, then home"
    assert "recover: relaxed the hold" in bridge_log
    assert second.status != Status.ABORTED, (second.reason, second.detail)
    q_held, q_measured, width_m = at_capture[1]
    assert np.abs(q_held - home).max() < 1e-3 and np.abs(q_measured - home).max() < 0.01, "the second trial starts from home"
    assert width_m > cell.driver.max_width_m - 0.005, "with open fingers"


@pytest.mark.slow
def test_the_shipped_learned_model_runs_the_red_mug_trials_that_used_to_stop_the_session_to_the_end(tmp_path, household_doc):
    """The learned model closes the fingers on the mug's body and the arm is pushed off its plan;
    the session used to stop at red_mug-3 (issue 31, seen with no-reasoning-a's red_mug-2). The
    shipped rt model presses so in each of the first three trials (2026-12-25); no-reasoning-a,
    retrained on today's code, in none of them."""
    mugs = write_objects(tmp_path / "mugs.yaml", household_doc, ["red_mug"])
    command = [
        sys.executable,
        "-m",
        "rtgrasp_robot",
        "run",
        "--objects",
        str(mugs),
        "--model",
        str(REPO / "models" / "rt-sim-tiny"),
        "--world",
        "physics",
        "--limit",
        "3",
        "--yes",
        "--out",
        str(tmp_path / "logs"),
    ]
    done = subprocess.run(
        command, cwd=tmp_path, env=subprocess_env() | {"MUJOCO_GL": "egl"}, capture_output=True, check=False, text=True, timeout=360
    )
    assert done.returncode == 0, done.stderr[-3000:]
    session = next(p for p in (tmp_path / "logs").iterdir() if p.is_dir())
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    assert [r["trial"] for r in records] == ["red_mug-1", "red_mug-2", "red_mug-3"], done.stderr[-3000:]
    assert all(r["status"] in ("success", "failure") for r in records), [(r["trial"], r["reason"], r["detail"]) for r in records]
    assert any("; recovery: " in r["detail"] for r in records), "a pushed arm was recovered on the way"
