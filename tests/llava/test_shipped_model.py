"""The shipped, CPU-trained models grasp in the simulated workcell (models/README.md).

The closed-loop figures in BENCHMARKS.md are measured on all 135 held-out trials; this test runs
a fixed subset (every third object of household.yaml, in all five placements: 45 trials, chosen
by that rule before any figure was known) and asserts each model's success count measured on that
subset, less a margin, so a regression in any stage of the model path (loading, prompt, decoding,
parsing, deprojection, planning) fails CI.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.errors import ModelLoadError
from rtgrasp_robot.llava.checksums import verify_checksums
from rtgrasp_robot.llava.loading import load_vlm
from tests.conftest import REPO, write_objects

MODELS = REPO / "models"
SUBSET_STEP = 3
"""Every third object of household.yaml."""
MEASURED_SUCCESSES = {"no-reasoning-a-sim-tiny": 38, "rt-sim-tiny": 44}
"""Successes of each shipped model on the subset's 45 trials under the honest judge (issue 25), at the
first attempt, with the grasp slid along its closing axis to centre the fingers
(``grasp.centring_max_shift_m``): rt-sim-tiny (the conv-stem model of issue 26, its fourth stage, which
sees the object's window) 44 of the 45, measured on 2026-12-24; no-reasoning-a 38, measured on
2026-12-25 for the model `models/rebuild-sim-tiny.sh` retrained on today's code (the one before it: 36;
BENCHMARKS.md)."""
MARGIN = 5
"""Trials the test allows below the measured count: decoding is greedy and the world
deterministic, so the margin covers only float differences between machines."""
MIN_REFINED_MOVE_PX = 1.0
"""How far "grasp the handle instead" must move the shipped rt model's grasp on the mug [px of the 400 px image
the model sees: the crop, or for a model trained on object windows the object's window of it, enlarged]. The
grasp must move (the answer reads the whole conversation); how far, and whether onto the handle, is measured
(`benchmarks/refinement.py`): the window stage's model moved it 3.6 px in one of the two trials, the stages
before it 5 px or more."""


@pytest.mark.parametrize(("name", "variant"), [("rt-sim-tiny", "rt"), ("no-reasoning-a-sim-tiny", "no-reasoning-a")])
def test_a_shipped_model_is_intact_and_records_its_variant(name: str, variant: str) -> None:
    model = MODELS / name
    assert verify_checksums(model) >= 5, "every file of the shipped model is listed and intact"
    card = json.loads((model / "run_card.json").read_text())
    assert card["settings"]["variant"] == variant and card["settings"]["strategy"] == "full"
    assert json.loads((model / "answer_variant.json").read_text())["variant"] == variant


def test_a_damaged_copy_of_the_shipped_model_is_refused_by_name(tmp_path: Path) -> None:
    import shutil

    copy = Path(shutil.copytree(MODELS / "rt-sim-tiny", tmp_path / "copy"))
    weights = copy / "model.safetensors"
    data = bytearray(weights.read_bytes())
    data[-1] ^= 0x01
    weights.write_bytes(bytes(data))
    with pytest.raises(ModelLoadError, match="model.safetensors"):
        load_vlm(copy)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(MEASURED_SUCCESSES))
def test_a_shipped_model_grasps_unseen_household_objects(tmp_path: Path, household_doc: dict, name: str) -> None:
    names = [o["name"] for o in household_doc["objects"]][::SUBSET_STEP]
    objects = write_objects(tmp_path / "subset.yaml", household_doc, names)
    assert main(["run", "--objects", str(objects), "--model", str(MODELS / name), "--yes", "--out", str(tmp_path / "logs")]) == 0
    session = next((tmp_path / "logs").iterdir())
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    assert len(records) == 5 * len(names)
    successes = sum(r["status"] == "success" for r in records)
    measured = MEASURED_SUCCESSES[name]
    assert successes >= measured - MARGIN, f"{successes}/{len(records)} grasps, measured {measured}"


@pytest.mark.slow  # a session with the shipped model
def test_a_refinement_moves_the_shipped_models_grasp_and_every_turn_is_logged(tmp_path: Path, household_doc: dict) -> None:
    """Two scripted trials of the mug (a test object): the first answer, then "grasp the handle instead".

    The model answers the refinement with the whole conversation, so its grasp moves; whether it
    moves onto the handle is measured, not asserted (BENCHMARKS.md: it does not, reliably).
    """
    from rtgrasp_robot.answer import answer_format
    from rtgrasp_robot.record import entities as E
    from rtgrasp_robot.record.reader import read_trial_log

    objects = write_objects(tmp_path / "mug.yaml", household_doc, ["red_mug"])
    script = tmp_path / "operator.yaml"
    script.write_text("trials:\n  - object: red_mug\n    refinements: [grasp the handle instead]\n")
    assert (
        main(
            [
                "run",
                "--objects",
                str(objects),
                "--model",
                str(MODELS / "rt-sim-tiny"),
                "--limit",
                "2",
                "--operator-script",
                str(script),
                "--out",
                str(tmp_path / "logs"),
            ]
        )
        == 0
    )
    session = next((tmp_path / "logs").iterdir())
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    fmt = answer_format("rt")
    for record in records:
        turns = record["turns"]
        assert [t["role"] for t in turns] == ["user", "assistant", "user", "assistant"]
        assert turns[2]["text"] == "grasp the handle instead" and record["prediction"]["text"] == turns[3]["text"]
        first, refined = fmt.parse(turns[1]["text"]), fmt.parse(turns[3]["text"])
        moved_px = 400 * math.hypot(refined.x - first.x, refined.y - first.y)
        assert moved_px >= MIN_REFINED_MOVE_PX, f"{record['trial']}: the refinement moved the grasp {moved_px:.1f} px"
        logged = [row[0] for row in read_trial_log(session / record["rrd"]).values(E.CONVERSATION, "TextLog:text")]
        assert logged == [f"[{i}] {t['role']}: {t['text']}" for i, t in enumerate(turns)], "every turn is in the trial's log"
