"""A bad grasp in the physics world ends its trial, not the session: the chain app -> ZeroMQ ->
bridge -> pylibfranka -> franky-sim, with scripted grasps that press the hand on a wide box and on
a mug's body, and with the shipped learned model on the mug."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from rtgrasp_robot.geometry.deprojection import project_to_crop
from rtgrasp_robot.geometry.transforms import invert, wrap_half_pi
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


class _Scripted:
    """Predicts a grasp closing along the table's x axis, centred ``offset_m`` along it from the
    placed object's origin and ``height_m`` above the table: on the wide box the hand comes down on
    its top; on the mug, 40 mm off its axis, one finger comes down on the middle of its body."""

    name = "scripted"

    def __init__(self, cell, height_m: float, offset_m: float = 0.0) -> None:
        self.cell = cell
        self.height_m = height_m
        self.offset_m = offset_m
        self.trial: TrialSpec | None = None

    def predict(self, observation):
        crop, p = observation.crop, self.trial.placement
        camera_T_base = invert(self.cell.calibration.base_T_camera)
        centre = np.array(self.cell.config.table.origin_m) + np.array([p.x + self.offset_m, p.y, self.height_m])
        u, v = project_to_crop(camera_T_base, crop.intrinsics, centre)
        u_x, v_x = project_to_crop(camera_T_base, crop.intrinsics, centre + np.array([0.01, 0.0, 0.0]))
        h, w = crop.depth_m.shape
        theta_rad = wrap_half_pi(math.atan2(-(v_x - v), u_x - u))  # the crop's closing-axis angle (geometry.rectangles)
        return GraspPrediction(x=u / w, y=v / h, theta_rad=theta_rad, text="scripted")


def _run_scripted(tmp_path, objects_path, height_m: float, offset_m: float = 0.0):
    """Run the first two trials of ``objects_path`` in the physics world with :class:`_Scripted`:
    their outcomes, the bridge's log and (held q, measured q, gripper width)
    at each trial's capture."""
    from rtgrasp_robot.trials.listing import all_trials
    from rtgrasp_robot.trials.loop import TrialRunner
    from rtgrasp_robot.workcell.build import build_workcell
    from rtgrasp_robot.workcell.schema import load_workcell

    objects = load_objects(objects_path)
    config = load_workcell({"robot": {"model": "fr3"}, "driver": {"type": "bridge", "world": {"type": "physics"}}}, "<test>")
    cell = build_workcell(config, "<test>", objects.objects)
    predictor = cell.predictor = _Scripted(cell, height_m, offset_m)
    trials = all_trials(objects)[:2]
    session = SessionDir.create(tmp_path, "press", {"workcell": {}})
    cell.world.log_dir = session.path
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
    records = [json.loads(line) for line in (session.path / "journal.jsonl").read_text().splitlines()]
    assert [r["trial"] for r in records] == [t.trial_id for t in trials], "both trials ran: the press did not stop the session"
    return outcomes, bridge_log, at_capture, cell, np.array(config.robot.home_q_rad)


def _assert_recovered(outcome, bridge_log: str) -> None:
    """The trial failed on the refused lift, and the arm was unpushed, raised and sent home, in that order."""
    assert outcome.status == Status.FAILURE and outcome.reason and outcome.detail, (outcome.reason, outcome.detail)
    assert outcome.reason == "driver_error" and "the bridge refused 'grasp->lift'" in outcome.detail, outcome.detail
    recovery = outcome.detail.split("; recovery: ", 1)[1]
    steps = ["off its hold at joint", "recovered: the hold moved", "retreated 100 mm up", "went home"]
    assert all(step in recovery for step in steps), recovery
    assert sorted(steps, key=recovery.index) == steps, "unpushed, then up, then home"
    assert "recover: relaxed the hold" in bridge_log


@pytest.mark.slow
def test_a_hand_pressed_on_a_wide_box_fails_its_trial_with_a_reason_and_the_next_trial_starts_from_home(tmp_path):
    (first, second), bridge_log, at_capture, cell, home = _run_scripted(tmp_path, _wide_box(tmp_path / "wide.yaml"), WIDE_BOX_M[2])
    _assert_recovered(first, bridge_log)
    assert second.status != Status.ABORTED, (second.reason, second.detail)
    q_held, q_measured, width_m = at_capture[1]
    assert np.abs(q_held - home).max() < 1e-3 and np.abs(q_measured - home).max() < 0.01, "the second trial starts from home"
    assert width_m > cell.driver.max_width_m - 0.005, "with open fingers"


@pytest.mark.slow
def test_fingers_closed_across_the_red_mugs_body_push_the_arm_and_both_trials_end_recovered(tmp_path, household_doc):
    """A finger that comes down on the mug's body pushes the arm off its plan: the failure that
    stopped the session at red_mug-3 (issue 31), scripted here so that no model's retraining
    changes it."""
    mugs = write_objects(tmp_path / "mugs.yaml", household_doc, ["red_mug"])
    (mug,) = (o for o in household_doc["objects"] if o["name"] == "red_mug")
    (body,) = (part for part in mug["shape"] if part.get("name") == "body")
    height_m = body["pos"][2] + body["height"] / 2
    outcomes, bridge_log, at_capture, _cell, home = _run_scripted(tmp_path, mugs, height_m, body["radius"])
    for outcome in outcomes:
        _assert_recovered(outcome, bridge_log)
    q_held, _q_measured, _width_m = at_capture[1]
    assert np.abs(q_held - home).max() < 1e-3, "the second trial starts from home"


@pytest.mark.slow
def test_the_shipped_learned_model_runs_the_red_mug_trials_that_used_to_stop_the_session_to_the_end(tmp_path, household_doc):
    """The session used to stop at red_mug-3 (issue 31, seen with no-reasoning-a's red_mug-2, whose
    fingers pushed the arm off its plan on the mug's body). Whatever the shipped model grasps, each
    trial ends as a success or a failure; the push itself is the scripted test's above."""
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
