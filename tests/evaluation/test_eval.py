"""``rtgrasp-robot eval`` with a tiny model over a synthetic dataset."""

from __future__ import annotations

import json
from pathlib import Path

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.evaluation.evaluate import FoldResult, table
from rtgrasp_robot.models.tiny import build_tiny_vlm
from tests.dataset.test_build import built, cornell, object_map  # noqa: F401  (fixtures)


def test_eval_scores_a_fold_and_writes_predictions(built: Path, tmp_path: Path, capsys) -> None:  # noqa: F811
    model = build_tiny_vlm(tmp_path / "tiny")
    rc = main(["eval", "--data", str(built), "--split", "object-wise", "--fold", "0", "--model", str(model),
               "--set", "predictor.max_reasoning_tokens=4", "--limit", "3", "--out", str(tmp_path / "pred")])
    assert rc == 0
    out = capsys.readouterr().out
    assert "Object-Wise (OW)" in out and "object-wise fold 0" in out
    rows = [json.loads(line) for line in (tmp_path / "pred" / "rtgrasp-object-wise-fold0.jsonl").read_text().splitlines()]
    assert len(rows) == 3 and all(isinstance(r["correct"], bool) and "Grasp: [x=" in r["text"] for r in rows)


def test_eval_refuses_a_depth_predictor(built: Path, capsys) -> None:  # noqa: F811
    assert main(["eval", "--data", str(built), "--split", "image-wise", "--fold", "1", "--predictor", "geometric"]) == 2
    assert "needs depth" in capsys.readouterr().err


def test_the_table_has_mean_and_std_over_folds(tmp_path: Path) -> None:
    results = [FoldResult("image-wise", k, c, 10, tmp_path) for k, c in enumerate([5, 6, 7, 8, 9])]
    text = table("rtgrasp", results)
    assert "Image-Wise (IW)" in text and "70.00 ± 15.81" in text
