"""A predictor's label names its model folder, so two models of one backend are told apart."""

from __future__ import annotations

import json
from pathlib import Path

from rtgrasp_robot.predictors.geometric.config_geometric import GeometricPredictorConfig
from rtgrasp_robot.predictors.label import folder_label, method_label, run_card_line
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp_server.config_server import ServerPredictorConfig


def test_the_label_names_the_backend_and_the_model_folder() -> None:
    assert method_label(GeometricPredictorConfig()) == "geometric"
    assert method_label(RtGraspPredictorConfig(model="models/rt-sim-tiny")) == "rtgrasp rt-sim-tiny"
    assert method_label(RtGraspPredictorConfig(model="models/no-reasoning-a-sim-tiny")) == "rtgrasp no-reasoning-a-sim-tiny"
    assert method_label(RtGraspPredictorConfig(model="/runs/full-400/model")) == "rtgrasp full-400"  # a run's model/ goes by the run
    assert method_label(RtGraspPredictorConfig(model="/m/llava-7b", adapter="/runs/lora-1")) == "rtgrasp llava-7b + lora-1"
    assert method_label(ServerPredictorConfig(model_name="rt-7b")) == "rtgrasp-server rt-7b"
    assert folder_label("rtgrasp llava-7b + lora-1") == "rtgrasp-llava-7b-lora-1"


def test_the_run_card_line_reads_the_card_next_to_the_model_or_its_run(tmp_path: Path) -> None:
    run = tmp_path / "run-7"
    (run / "model").mkdir(parents=True)
    (run / "run_card.json").write_text(
        json.dumps({"settings": {"variant": "no-reasoning-a", "strategy": "full"}, "steps": 12, "final_validation_accuracy": 0.5})
    )
    line = run_card_line(RtGraspPredictorConfig(model=str(run / "model")))
    assert (
        line
        == f"model run-7: {run / 'model'}; run card {run / 'run_card.json'} (variant no-reasoning-a, strategy full, 12 steps, validation accuracy 50.0%)"
    )
    assert run_card_line(RtGraspPredictorConfig(model=str(tmp_path / "bare"))) == f"model bare: {tmp_path / 'bare'}; no run card"
    assert run_card_line(GeometricPredictorConfig()) is None
