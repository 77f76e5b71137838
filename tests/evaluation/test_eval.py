"""``rtgrasp-robot eval`` with a tiny model over a synthetic dataset."""

from __future__ import annotations

import json
from pathlib import Path

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.dataset.build import SampleSet
from rtgrasp_robot.evaluation.evaluate import FoldResult, table
from rtgrasp_robot.llava.tiny import build_tiny_vlm
from tests.dataset.test_build import built, cornell, object_map  # noqa: F401  (fixtures)


def test_eval_scores_original_and_augmented_crops_with_both_decodings(built: Path, tmp_path: Path, capsys) -> None:  # noqa: F811 - the fixture imported above
    model = build_tiny_vlm(tmp_path / "tiny")
    rc = main(
        [
            "eval",
            "--data",
            str(built),
            "--split",
            "object-wise",
            "--fold",
            "0",
            "--model",
            str(model),
            "--set",
            "predictor.max_reasoning_tokens=4",
            "--set",
            "predictor.max_pose_tokens=8",
            "--limit",
            "3",
            "--out",
            str(tmp_path / "pred"),
        ]
    )
    assert rc == 0
    out = capsys.readouterr().out
    assert "Object-Wise (OW)" in out and "unparseable" in out and "Table I matches (augmented, unconstrained)" in out
    for sample_set in ("original", "augmented"):
        constrained = rows(tmp_path / "pred" / f"rtgrasp-object-wise-fold0-{sample_set}-constrained.jsonl")
        free = rows(tmp_path / "pred" / f"rtgrasp-object-wise-fold0-{sample_set}-unconstrained.jsonl")
        assert len(constrained) == len(free) == 3 and all(isinstance(r["correct"], bool) and "Grasp: [x=" in r["text"] for r in constrained)
        assert all(r["id"].endswith("_original") == (sample_set == "original") for r in constrained)
        failed = [r for r in free if r.get("error") == "unparseable"]
        assert failed and all(not r["correct"] for r in failed), "a random model's free answers mostly do not parse, and count as wrong"
        line = next(x for x in out.splitlines() if x.startswith(f"rtgrasp ({sample_set}, unconstrained)"))
        assert line.endswith(f"{100 * len(failed) / 3:.1f}%")
    assert main(["eval", "--data", str(built), "--split", "object-wise", "--fold", "0", "--model", str(model), "--sets", "originals"]) == 2
    assert "--sets: choose from augmented, original" in capsys.readouterr().err


def rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_the_decodings_share_one_loaded_model(built: Path, tmp_path: Path) -> None:  # noqa: F811 - the fixture imported above
    from rtgrasp_robot.answer import write_variant_file
    from rtgrasp_robot.evaluation.evaluate import decodings
    from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor

    model = write_variant_file(build_tiny_vlm(tmp_path / "tiny"), "no-reasoning-a").parent
    both = decodings(RtGraspPredictor(RtGraspPredictorConfig(model=str(model)), model_dir=model))
    assert [(n, p.config.constrained, p.variant) for n, p in both.items()] == [
        ("constrained", True, "no-reasoning-a"),
        ("unconstrained", False, "no-reasoning-a"),
    ]
    assert both["constrained"].vlm is both["unconstrained"].vlm


def test_eval_refuses_a_depth_predictor(built: Path, capsys) -> None:  # noqa: F811 - the fixture imported above
    assert main(["eval", "--data", str(built), "--split", "image-wise", "--fold", "1", "--predictor", "geometric"]) == 2
    assert "needs depth" in capsys.readouterr().err


def test_the_table_has_mean_and_std_over_folds_per_set_and_decoding(tmp_path: Path) -> None:
    results = [FoldResult("image-wise", k, c, 10, tmp_path, SampleSet.ORIGINAL, "unconstrained", 1) for k, c in enumerate([5, 6, 7, 8, 9])]
    results += [FoldResult("image-wise", k, 9, 10, tmp_path, SampleSet.AUGMENTED, "constrained") for k in range(5)]
    text = table("rtgrasp", results)
    original = next(line for line in text.splitlines() if line.startswith("rtgrasp (original, unconstrained)"))
    augmented = next(line for line in text.splitlines() if line.startswith("rtgrasp (augmented, constrained)"))
    assert "Image-Wise (IW)" in text and "70.00 ± 15.81" in original and original.endswith("10.0%")
    assert "90.00 ±  0.00" in augmented and augmented.endswith("0.0%")
