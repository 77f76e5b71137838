"""``train --arch grconvnet`` on the synthetic Cornell set: the run folder, eval and a session with its weights."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.predictors.grconvnet.model import WEIGHTS_FILE, load_weights
from tests.conftest import write_objects

TINY = ["--input-px", "32", "--channels", "4"]


def build(root: Path, depth: bool) -> Path:
    truth = write_synthetic_cornell(root / "cornell", objects=6, images_per_object=2, seed=3)
    write_object_map(root / "objects.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    build_dataset(
        root / "cornell",
        root / "data",
        root / "objects.csv",
        BuildSettings(samples_per_image=3, seed=1, depth=depth, workers=1),
        progress=False,
    )
    return root / "data"


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return build(tmp_path_factory.mktemp("rgbd"), depth=True)


@pytest.fixture(scope="module")
def run(data: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 4-step run of a tiny GR-ConvNet, validated every 2 steps."""
    out = tmp_path_factory.mktemp("runs") / "grconvnet-iw-0"
    assert (
        main(
            [
                "train",
                "--arch",
                "grconvnet",
                "--data",
                str(data),
                "--fold",
                "0",
                "--out",
                str(out),
                *TINY,
                "--max-steps",
                "4",
                "--batch-size",
                "4",
                "--validate-every",
                "2",
                "--validation-samples",
                "4",
            ]
        )
        == 0
    )
    return out


def test_training_writes_weights_curve_and_run_card(run: Path, data: Path) -> None:
    assert {p.name for p in run.iterdir()} == {WEIGHTS_FILE, "validation.csv", "validation.png", "run_card.json"}
    card = json.loads((run / "run_card.json").read_text())
    assert card["arch"] == "grconvnet" and card["steps"] == 4 and len(card["losses"]) == 4
    assert card["architecture"] == {"input_px": 32, "channels": 4, "residual_blocks": 5}
    assert card["dataset_sha256"] == json.loads((data / "build.json").read_text())["sha256"]
    assert card["validation_samples"] == len(card["validation_images"]) == 1  # a tenth of the training folds' images, one sample each
    assert card["train_samples"] > 10
    assert [row["step"] for row in csv.DictReader((run / "validation.csv").open())] == ["2", "4"]
    assert card["final_validation_accuracy"] == card["validation"][-1]["accuracy"]
    assert load_weights(run).architecture.input_px == 32


@pytest.mark.slow
def test_the_loss_falls_when_it_trains_longer(data: Path, tmp_path: Path) -> None:
    assert (
        main(
            [
                "train",
                "--arch",
                "grconvnet",
                "--data",
                str(data),
                "--out",
                str(tmp_path / "run"),
                *TINY,
                "--max-steps",
                "40",
                "--validate-every",
                "0",
                "--validation-samples",
                "2",
                "--lr",
                "3e-3",
            ]
        )
        == 0
    )
    losses = json.loads((tmp_path / "run" / "run_card.json").read_text())["losses"]
    assert sum(losses[-5:]) / 5 < 0.5 * sum(losses[:5]) / 5


def test_eval_scores_it_and_reports_its_width(run: Path, data: Path, tmp_path: Path, capsys) -> None:
    assert (
        main(
            [
                "eval",
                "--data",
                str(data),
                "--split",
                "image-wise",
                "--fold",
                "0",
                "--predictor",
                "grconvnet",
                "--set",
                f"predictor.weights={run}",
                "--set",
                "predictor.min_quality=0",
                "--sets",
                "augmented",
                "--limit",
                "3",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    assert "grconvnet" in capsys.readouterr().out
    rows = [json.loads(line) for line in (tmp_path / "grconvnet-image-wise-fold0-augmented-as-configured.jsonl").read_text().splitlines()]
    assert len(rows) == 3 and all(row["width_px"] >= 0 and "GR-ConvNet" in row["text"] for row in rows)


def test_a_session_runs_with_its_weights(run: Path, tmp_path: Path, household_doc: dict) -> None:
    objects = write_objects(tmp_path / "screwdriver.yaml", household_doc, ["screwdriver"])
    assert (
        main(
            [
                "run",
                "--objects",
                str(objects),
                "--world",
                "kinematic",
                "--predictor",
                "grconvnet",
                "--set",
                f"predictor.weights={run}",
                "--set",
                "predictor.min_quality=0",
                "--limit",
                "2",
                "--yes",
                "--out",
                str(tmp_path / "logs"),
            ]
        )
        == 0
    )
    (session,) = (tmp_path / "logs").iterdir()
    assert json.loads((session / "session.json").read_text())["predictor"] == "grconvnet"
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    assert len(records) == 2 and all("GR-ConvNet" in r["prediction"]["text"] for r in records)
    assert all((session / r["rrd"]).is_file() for r in records)


def test_refusals_exit_2_with_one_line(run: Path, data: Path, tmp_path: Path, capsys) -> None:
    rgb_only = build(tmp_path / "rgb", depth=False)
    cases = [
        (["--data", str(data), "--out", str(run)], "already holds a trained run"),
        (["--data", str(rgb_only), "--out", str(tmp_path / "a")], "build the dataset with `dataset build --depth`"),
        (["--data", str(data), "--out", str(tmp_path / "b"), "--strategy", "pretrain"], "--strategy does not apply to --arch grconvnet"),
        (["--data", str(data), "--out", str(tmp_path / "c"), "--input-px", "30"], "multiple of 4"),
        (["--data", str(data), "--out", str(tmp_path / "c"), "--batch-size", "0"], "--batch-size: must be a whole number, at least 1"),
        (
            ["--data", str(data), "--out", str(tmp_path / "c"), "--validate-every", "-1"],
            "--validate-every: must be a whole number, at least 0",
        ),
    ]
    for args, words in cases:
        assert main(["train", "--arch", "grconvnet", *TINY[2:], *args, "--max-steps", "1"]) == 2, args
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err, err
    assert main(["train", "--data", str(data), "--out", str(tmp_path / "d"), "--channels", "8"]) == 2
    assert "--channels does not apply to --arch llava" in capsys.readouterr().err
    assert main(["train", "--data", str(data), "--out", str(tmp_path / "d")]) == 2
    assert "train needs --base MODEL_DIR" in capsys.readouterr().err


@pytest.mark.slow
def test_it_learns_the_synthetic_grasps(tmp_path: Path, capsys) -> None:
    """300 steps of a small GR-ConvNet (about 35 s on one CPU thread) find grasps on the held-out
    fold that a network that had not learned misses (measured, seeds 0-2: 79-83%; untrained: 0%)."""
    truth = write_synthetic_cornell(tmp_path / "cornell", objects=10, images_per_object=3, seed=1)
    write_object_map(tmp_path / "objects.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    data = tmp_path / "data"
    build_dataset(
        tmp_path / "cornell",
        data,
        tmp_path / "objects.csv",
        BuildSettings(samples_per_image=4, seed=0, depth=True, workers=1),
        progress=False,
    )
    out = tmp_path / "run"
    assert (
        main(
            [
                "train",
                "--arch",
                "grconvnet",
                "--data",
                str(data),
                "--fold",
                "0",
                "--out",
                str(out),
                "--input-px",
                "64",
                "--channels",
                "8",
                "--max-steps",
                "300",
                "--validate-every",
                "0",
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "eval",
                "--data",
                str(data),
                "--split",
                "image-wise",
                "--fold",
                "0",
                "--predictor",
                "grconvnet",
                "--set",
                f"predictor.weights={out}",
                "--sets",
                "augmented",
                "--out",
                str(tmp_path / "predictions"),
            ]
        )
        == 0
    )
    rows = [
        json.loads(line)
        for line in (tmp_path / "predictions" / "grconvnet-image-wise-fold0-augmented-as-configured.jsonl").read_text().splitlines()
    ]
    assert sum(r["correct"] for r in rows) >= 0.5 * len(rows), capsys.readouterr().out
