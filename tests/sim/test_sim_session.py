"""Whole trials in the MuJoCo workcell: physics decides, and the decision can be a failure."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.geometry.deprojection import project_to_crop
from rtgrasp_robot.geometry.transforms import invert
from rtgrasp_robot.objects.object_set import TrialSpec, load_objects
from rtgrasp_robot.predictors.predictor import GraspPrediction
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.reader import read_trial_log
from rtgrasp_robot.trials.loop import TrialRunner
from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.trials.recovery import go_home
from tests.conftest import HOUSEHOLD


def journal(session: Path) -> list[dict]:
    return [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]


@pytest.mark.slow
def test_the_readme_command_runs_three_physical_trials(tmp_path: Path, capsys) -> None:
    assert main(["run", "--predictor", "geometric", "--objects", str(HOUSEHOLD), "--limit", "3", "--yes", "--out", str(tmp_path)]) == 0
    session = next(p for p in tmp_path.iterdir() if p.is_dir())
    records = journal(session)
    assert [r["trial"] for r in records] == ["blue_cup-1", "blue_cup-2", "blue_cup-3"]
    assert all(r["status"] == "success" for r in records)
    assert all("lifted" in r["detail"] and "after the hold" in r["detail"] for r in records)
    for record in records:
        readout = read_trial_log(session / record["rrd"])
        assert {E.OBJECT, E.LIFT} <= readout.entities
        lifts = readout.values(E.LIFT, "Scalars:scalars")
        assert max(v[0] for v in lifts) > 0.05, "the lift-height evidence shows the lift"
    assert "100.00% (3/3)" in capsys.readouterr().out


class _Beside:
    """Wraps a predictor and moves its grasp 10 cm beside the object, in the base frame."""

    name = "beside"

    def __init__(self, inner, calibration, table_z_m: float) -> None:
        self.inner = inner
        self.camera_T_base = invert(calibration.base_T_camera)
        self.base_T_camera = calibration.base_T_camera
        self.table_z_m = table_z_m

    def predict(self, observation):
        p = self.inner.predict(observation)
        crop = observation.crop
        h, w = crop.depth_m.shape
        u, v = p.x * w, p.y * h
        ray = np.array([(u - crop.intrinsics.cx_px) / crop.intrinsics.fx_px, (v - crop.intrinsics.cy_px) / crop.intrinsics.fy_px, 1.0])
        ray_base = self.base_T_camera[:3, :3] @ ray
        origin = self.base_T_camera[:3, 3]
        on_table = origin + ray_base * (self.table_z_m - origin[2]) / ray_base[2]
        beside = on_table + np.array([0.0, 0.10, 0.0])
        u2, v2 = project_to_crop(self.camera_T_base, crop.intrinsics, beside)
        return GraspPrediction(x=u2 / w, y=v2 / h, theta_rad=p.theta_rad, text=p.text + "\n(moved 10 cm beside the object)")


def test_a_grasp_10_cm_beside_the_object_is_scored_missed(tmp_path: Path, sim_cell) -> None:
    soda_can = next(o for o in load_objects(HOUSEHOLD).objects if o.name == "soda_can")
    sim_cell.predictor = _Beside(sim_cell.predictor, sim_cell.calibration, sim_cell.config.table.origin_m[2])
    try:
        session = SessionDir.create(tmp_path, "beside", {})
        runner = TrialRunner(sim_cell, session, Operator(assume_yes=True, say=lambda text: None))
        with sim_cell.camera, sim_cell.driver:
            go_home(sim_cell)
            outcome = runner.run(TrialSpec(soda_can, 2))
    finally:
        sim_cell.predictor = sim_cell.predictor.inner
    assert (outcome.status, outcome.reason) == ("failure", "missed"), outcome.detail


@pytest.mark.slow
def test_the_same_seed_gives_the_same_outcomes(tmp_path: Path) -> None:
    objects = tmp_path / "few.yaml"
    import yaml

    doc = yaml.safe_load(HOUSEHOLD.read_text())
    objects.write_text(yaml.safe_dump({"objects": [o for o in doc["objects"] if o["name"] in ("apple", "banana")]}))
    runs = []
    for name in ("a", "b"):
        assert main(["run", "--predictor", "geometric", "--objects", str(objects), "--out", str(tmp_path / name), "--limit", "4"]) == 0
        session = next(p for p in (tmp_path / name).iterdir() if p.is_dir())
        runs.append([(r["trial"], r["status"], r["reason"], r["gripper_width_m"], r["prediction"]["x"]) for r in journal(session)])
    assert runs[0] == runs[1]
    assert not any(math.isnan(r[3]) for r in runs[0])
