"""``rtgrasp-robot dataset from-trials``: sessions become a Cornell-layout tree that builds and trains."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.dataset.cornell import load_cornell, read_depth
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, read_object_map, write_object_map
from rtgrasp_robot.dataset.logged_trials import load_trial
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.record.journal import SessionDir

TINY_GRCONVNET = ["--input-px", "32", "--channels", "4"]


@pytest.fixture(scope="module")
def synthetic_tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small synthetic Cornell tree with its object map, to merge."""
    root = tmp_path_factory.mktemp("synthetic") / "synth"
    truth = write_synthetic_cornell(root, objects=5, images_per_object=2, seed=3)
    write_object_map(root / "objects.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    return root


def test_sessions_become_a_tree_that_dataset_build_and_train_take(trial_sessions, synthetic_tree: Path, tmp_path: Path, capsys) -> None:
    scissors, mug = trial_sessions
    out = tmp_path / "trials"
    assert main(["dataset", "from-trials", str(scissors), str(mug), "--out", str(out), "--merge", str(synthetic_tree)]) == 0
    text = capsys.readouterr().out
    assert "wrote 3 trial images (2 lifted: positive, 1 failed on the object: negative)" in text
    assert "no rectangle for 1 finished trials" in text and "no_grasp 1" in text and "merged 10 images" in text

    # the trials follow the merged tree's last id; its files are linked under their own ids
    mapping = read_object_map(out / "objects.csv")
    trial_ids = [i for i, e in mapping.items() if e.object_id == "scissors"]
    assert trial_ids == ["0200", "0201", "0202"] and {mapping[i].category for i in trial_ids} == {"scissors"}
    assert all(e.object_id.startswith("synth:") for i, e in mapping.items() if i not in trial_ids)
    assert (out / "01" / "pcd0100r.png").is_symlink()
    manifest = json.loads((out / "manifest.json").read_text())
    assert [(m["trial"], m["label"]) for m in manifest["images"]] == [
        ("scissors-1", "negative"),
        ("scissors-2", "positive"),
        ("scissors-3", "positive"),
    ]
    assert (out / "02" / "pcd0200cpos.txt").read_text() == "" and (out / "02" / "pcd0200cneg.txt").read_text().count("\n") == 4

    # the image's centre crop is the logged crop, and its point cloud the logged depth
    session = SessionDir.open(scissors)
    logged = load_trial(session, session.journal.records()[1])
    image = cv2.imread(str(out / "02" / "pcd0201r.png"))
    assert image.shape == (480, 640, 3)
    assert np.array_equal(image[40:440, 120:520, ::-1], logged.crop.color_rgb)
    depth_mm = read_depth(out / "02" / "pcd0201.txt")
    assert np.allclose(depth_mm[40:440, 120:520], np.round(logged.crop.depth_m * 1000.0), atol=0.51, equal_nan=True)
    assert np.isnan(depth_mm[:40]).all()
    images, _ = load_cornell(out)
    assert {i.image_id for i in images} >= {"0201", "0202"}  # the lifted ones; the slipped one has no positive

    data = tmp_path / "data"
    assert (
        main(
            [
                "dataset",
                "build",
                str(out),
                "--object-map",
                str(out / "objects.csv"),
                "--out",
                str(data),
                "--depth",
                "--samples-per-image",
                "2",
                "--workers",
                "1",
            ]
        )
        == 0
    )
    samples = [json.loads(line) for line in (data / "samples.jsonl").read_text().splitlines()]
    assert {s["object"] for s in samples} >= {"scissors"} and (data / "depth").is_dir()
    run = tmp_path / "run"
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
                str(run),
                *TINY_GRCONVNET,
                "--max-steps",
                "2",
                "--batch-size",
                "2",
                "--validate-every",
                "0",
                "--validation-samples",
                "1",
            ]
        )
        == 0
    )
    assert json.loads((run / "run_card.json").read_text())["steps"] == 2


def test_an_output_is_replaced_only_with_force(trial_sessions, tmp_path: Path, capsys) -> None:
    out = tmp_path / "trials"
    assert main(["dataset", "from-trials", str(trial_sessions[0]), "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["dataset", "from-trials", str(trial_sessions[0]), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pass --force" in err
    assert main(["dataset", "from-trials", str(trial_sessions[0]), "--out", str(out), "--force"]) == 0
    assert sorted(read_object_map(out / "objects.csv")) == ["0100", "0101", "0102"]


@pytest.mark.parametrize(
    ("which", "words"),
    [
        ("not-a-session", "is not a session folder (no session.json)"),
        ("only-no-grasp", "no finished trial executed a grasp that gives a rectangle (no_grasp 1)"),
        ("taken", "holds no `dataset from-trials` output"),
    ],
)
def test_bad_input_exits_2_with_one_line(trial_sessions, tmp_path: Path, capsys, which: str, words: str) -> None:
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "notes.txt").write_text("mine")
    session = {"not-a-session": tmp_path, "only-no-grasp": trial_sessions[1], "taken": trial_sessions[0]}[which]
    out = tmp_path / ("taken" if which == "taken" else "out")
    assert main(["dataset", "from-trials", str(session), "--out", str(out), *(["--force"] if which == "taken" else [])]) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and words in captured.err and "Traceback" not in captured.err
    assert (tmp_path / "taken" / "notes.txt").read_text() == "mine" and not (tmp_path / "out").exists()
