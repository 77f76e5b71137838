"""The shipped GR-ConvNet weights are intact, load by default, and grasp in the simulated workcell.

The closed-loop figure in BENCHMARKS.md is measured on all 135 household trials; the session test
runs a fixed subset (every ninth object of household.yaml, in all five placements: 15 trials,
chosen by that rule before any figure was known) and asserts the success count those weights
had on those trials, less a margin, so a regression anywhere on the GR-ConvNet path (loading,
input maps, peak decoding, deprojection, planning) fails CI.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.errors import ModelLoadError
from rtgrasp_robot.llava.checksums import CHECKSUMS_FILE, verify_checksums
from rtgrasp_robot.predictors.grconvnet.model import WEIGHTS_FILE, parameter_count
from rtgrasp_robot.predictors.grconvnet.shipped import check_shipped, shipped_weights
from rtgrasp_robot.workcell.build_context import build_context
from rtgrasp_robot.workcell.schema import load_workcell
from tests.conftest import write_objects

SHIPPED_PARAMETERS = 478_964
SUBSET_STEP = 9
"""Every ninth object of household.yaml."""
MEASURED_SUCCESSES = 14
"""Successes of the shipped weights on the subset's 15 trials under the honest judge (issue 25),
measured on 2026-12-23 (BENCHMARKS.md; 15 before the judge refused impossible grasps)."""
MARGIN = 2
"""Trials the test allows below the measured count: the network and the world are deterministic,
so the margin covers only float differences between machines."""


def test_the_shipped_weights_are_intact_and_their_run_card_matches() -> None:
    folder = shipped_weights()
    assert verify_checksums(folder) >= 4, "every file of the shipped weights is listed and intact"
    card = json.loads((folder / "run_card.json").read_text())
    assert card["arch"] == "grconvnet" and card["parameters"] == SHIPPED_PARAMETERS


def test_the_predictor_loads_the_shipped_weights_unless_weights_are_given() -> None:
    config = load_workcell({"predictor": {"type": "grconvnet"}}, "<test>")
    predictor = config.predictor.make(build_context(config, None, None))  # type: ignore[arg-type]  # no robot or world: GR-ConvNet needs neither
    assert parameter_count(predictor.network) == SHIPPED_PARAMETERS
    assert predictor.network.architecture.input_px == 96


def test_a_damaged_or_incomplete_copy_is_refused_by_name(tmp_path: Path) -> None:
    copy = Path(shutil.copytree(shipped_weights(), tmp_path / "copy"))
    weights = copy / WEIGHTS_FILE
    data = bytearray(weights.read_bytes())
    data[100] ^= 0x01
    weights.write_bytes(bytes(data))
    with pytest.raises(ModelLoadError, match=f"{weights}: predictor.weights: this file's SHA-256 differs"):
        check_shipped(copy)
    weights.unlink()
    with pytest.raises(ModelLoadError, match=f"{weights}: predictor.weights: this file of the model is missing"):
        check_shipped(copy)
    (copy / CHECKSUMS_FILE).unlink()
    with pytest.raises(ModelLoadError, match=f"{copy / CHECKSUMS_FILE}: predictor.weights: the shipped weights' checksums file is missing"):
        check_shipped(copy)


@pytest.mark.slow  # a session with the shipped model
def test_the_shipped_weights_grasp_unseen_household_objects(tmp_path: Path, household_doc: dict) -> None:
    names = [o["name"] for o in household_doc["objects"]][::SUBSET_STEP]
    objects = write_objects(tmp_path / "subset.yaml", household_doc, names)
    assert main(["run", "--objects", str(objects), "--predictor", "grconvnet", "--yes", "--out", str(tmp_path / "logs")]) == 0
    session = next((tmp_path / "logs").iterdir())
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    assert len(records) == 5 * len(names)
    successes = sum(r["status"] == "success" for r in records)
    assert successes >= MEASURED_SUCCESSES - MARGIN, f"{successes}/{len(records)} grasps, measured {MEASURED_SUCCESSES}"
