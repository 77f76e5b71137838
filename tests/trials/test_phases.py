"""A trial's phases do each thing once: the pick is planned once an attempt, and the static parts
of the log (the camera, the crop's pinhole, the arms' meshes and static pose) go into each trial's
file once, however many attempts it takes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.llava.tiny import build_tiny_vlm
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.arm import load_arm
from rtgrasp_robot.record.reader import read_trial_log
from rtgrasp_robot.record.trial_log import TrialLog
from rtgrasp_robot.robot.model import load_robot
from rtgrasp_robot.trials import phases
from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.trials.session import NewSession, SessionEnd, run_session
from tests.conftest import write_objects

LINKS = [f"panda_link{k}" for k in range(8)] + ["panda_hand", "panda_leftfinger", "panda_rightfinger"]
STATIC_ENTITIES = (E.WORLD, E.CAMERA, E.CROP, f"{E.ARM_EXECUTED}/mount", f"{E.ARM_PLANNED}/mount")


@pytest.fixture
def plans(monkeypatch) -> list[str]:
    """The target of every ``plan_pick`` call the phases make, in order."""
    made: list[str] = []
    real = phases.plan_pick

    def counted(robot, target, *args, **kwargs):
        made.append(repr(target.base_T_grasp.round(6).tolist()))
        return real(robot, target, *args, **kwargs)

    monkeypatch.setattr(phases, "plan_pick", counted)
    return made


def _run(objects: Path, logs: Path, workcell: dict, attempts: int = 1, limit: int = 2):
    operator = lambda trials: Operator(assume_yes=True, say=lambda text: None)  # noqa: E731
    result = run_session(NewSession(objects, workcell, logs_dir=logs, limit=limit, attempts=attempts), operator, say=lambda text: None)
    assert result.end is SessionEnd.DONE
    records = [json.loads(line) for line in (result.path / "journal.jsonl").read_text().splitlines()]
    return result.path, records


def test_each_trial_plans_its_pick_once(tmp_path: Path, household_doc: dict, plans: list[str]) -> None:
    objects = write_objects(tmp_path / "cups.yaml", household_doc, ["blue_cup", "soda_can"])
    _, records = _run(objects, tmp_path / "logs", {"predictor": {"type": "geometric"}}, limit=4)
    planned = [r for r in records if "plan" in r["durations_s"]]
    assert len(planned) == 4, "every trial of these objects reaches planning"
    assert len(plans) == len(planned), f"{len(plans)} plans for {len(planned)} trials"
    assert len(set(plans)) == len(plans), "each plan is for its own trial's grasp"


@pytest.mark.slow  # a tiny LLaVA's two answers: minutes on a busy CPU
def test_a_trial_of_two_attempts_logs_its_static_parts_once_and_plans_once_an_attempt(
    tmp_path: Path, household_doc: dict, plans: list[str]
) -> None:
    model = build_tiny_vlm(tmp_path / "model")  # random weights: its grasps miss, so trials take both attempts
    objects = write_objects(tmp_path / "cup.yaml", household_doc, ["blue_cup"])
    workcell = {"predictor": {"type": "rtgrasp", "model": str(model), "max_reasoning_tokens": 8}}
    session, records = _run(objects, tmp_path / "logs", workcell, attempts=2, limit=1)
    assert len(records[0]["attempts"]) == 2, "the random model's first grasp misses, so the trial takes its second attempt"
    assert len(plans) == sum(1 for r in records for a in r["attempts"] if a.get("plan")), "one plan an attempt that planned"
    panda = load_robot("panda")
    joints = load_arm(panda).joints
    reference = TrialLog(tmp_path / "once.rrd", "arm-1", "reference")
    reference.robot(panda, np.zeros(7), 0.08)  # the arm's static parts, logged once
    reference.close()
    once = read_trial_log(tmp_path / "once.rrd")
    for record in records:
        log = read_trial_log(session / record["rrd"])
        assert log.summary()["events"].count("captured") == len(record["attempts"])
        for entity in STATIC_ENTITIES:
            assert log.count(entity) == 1, f"{record['trial']}: {entity} logged {log.count(entity)} times"
        meshes = [e for e in once.entities if e.endswith("/visual_0")]
        assert len(meshes) == 2 * len(LINKS), "both arms' links"
        for entity in meshes:
            assert log.count(entity) == once.count(entity), f"{entity}: a mesh as often as one robot() logs it"
        for arm in (E.ARM_EXECUTED, E.ARM_PLANNED):
            assert log.count(f"{arm}/tf_static") == len(joints), f"{arm}: the static pose once, one row a joint"
