"""Each bad input and overwrite of issue 19 ends in exit code 2 and one line, with no traceback,
and nothing already written is replaced without ``--force``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from tests.conftest import HOUSEHOLD, one_line_error

BINARY = b"\xff\xfe\x00\x01\x89PNG binary"
REVIEWED = "# reviewed by hand\nimage_id,object_id,category\n0100,0,mug\n"


@pytest.fixture
def paths(tmp_path: Path) -> dict[str, Path]:
    (tmp_path / "binary.yaml").write_bytes(BINARY)
    (tmp_path / "a_file").write_text("keep me\n")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "weights.bin").write_text("an earlier model\n")
    (tmp_path / "map.csv").write_text(REVIEWED)
    (tmp_path / "twice.csv").write_text(REVIEWED + "100,1,cup\n")
    write_synthetic_cornell(tmp_path / "cornell", objects=1, images_per_object=1)
    return {
        "binary": tmp_path / "binary.yaml",
        "a_file": tmp_path / "a_file",
        "full": tmp_path / "full",
        "map": tmp_path / "map.csv",
        "twice": tmp_path / "twice.csv",
        "cornell": tmp_path / "cornell",
        "tmp": tmp_path,
    }


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["run", "--predictor", "geometric", "--objects", "{binary}"], "is not UTF-8 text (byte 0xff at offset 0)"),
        (["run", "--predictor", "geometric", "--objects", str(HOUSEHOLD), "--config", "{binary}"], "is not UTF-8 text"),
        (
            [
                "run",
                "--predictor",
                "geometric",
                "--objects",
                str(HOUSEHOLD),
                "--camera",
                "files",
                "--set",
                "camera.folder={tmp}/none",
                "--out",
                "{tmp}/logs",
            ],
            "camera.folder: the folder",
        ),
        (
            [
                "run",
                "--predictor",
                "geometric",
                "--objects",
                str(HOUSEHOLD),
                "--camera",
                "files",
                "--set",
                "camera.folder={full}",
                "--out",
                "{tmp}/logs",
            ],
            "holds no recorded frame",
        ),
        (["dataset", "build", "{cornell}", "--object-map", "{binary}", "--out", "{tmp}/data"], "is not UTF-8 text"),
        (["model", "tiny", "--out", "{a_file}"], "is a file, not a folder"),
        (["model", "tiny", "--out", "{full}"], "is not empty; pass --force"),
        (["model", "tiny", "--out", "{a_file}/model"], "is a file, not a folder"),
        (["dataset", "objects", "{tmp}", "--out", "{map}"], "exists; pass --force to replace it"),
        (["dataset", "objects", "{tmp}", "--out", "{full}"], "is a folder; give the path of a file"),
        (["dataset", "objects", "{tmp}", "--out", "{tmp}/no/such/map.csv"], "does not exist; create it first"),
        (["dataset", "build", "{tmp}", "--object-map", "{map}", "--out", "{a_file}"], "is a file, not a folder"),
        (
            ["dataset", "build", "{cornell}", "--object-map", "{twice}", "--out", "{tmp}/data"],
            "image 0100 is mapped twice, on lines 3 and 4",
        ),
        (
            ["dataset", "templates", "--llm", "http://127.0.0.1:9", "--categories", "mug", "--out", "{tmp}/no/review.yaml"],
            "does not exist; create it first",
        ),
        (["dataset", "templates", "--llm", "http://127.0.0.1:9", "--categories", "mug", "--out", "{full}"], "is a folder"),
        (
            ["dataset", "templates", "--llm", "ftp://x", "--categories", "mug", "--out", "{tmp}/review.yaml"],
            "--llm: use an http:// or https:// URL",
        ),
        (
            [
                "eval",
                "--data",
                "{tmp}",
                "--split",
                "image-wise",
                "--fold",
                "0",
                "--model-server",
                "http://127.0.0.1:9",
                "--out",
                "{a_file}",
            ],
            "is a file, not a folder",
        ),
        (
            ["eval", "--data", "{tmp}", "--split", "image-wise", "--fold", "0", "--model-server", "http://127.0.0.1:9", "--limit", "0"],
            "argument --limit: must be a whole number, at least 1, got '0'",
        ),
        (["train", "--data", "{tmp}", "--base", "{tmp}", "--out", "{a_file}"], "is a file, not a folder"),
        (
            ["train", "--data", "{tmp}", "--base", "{tmp}", "--out", "{tmp}/run", "--lr", "-1"],
            "argument --lr: must be a finite number, above 0, got '-1'",
        ),
        (
            ["train", "--data", "{tmp}", "--base", "{tmp}", "--out", "{tmp}/run", "--batch-size", "0"],
            "argument --batch-size: must be a whole number, at least 1",
        ),
        (["experiment", "table1", "--data", "{tmp}", "--base", "{tmp}", "--out", "{a_file}"], "is a file, not a folder"),
    ],
)
def test_a_reported_case_is_one_line_with_exit_2_and_overwrites_nothing(capsys, paths, args: list[str], words: str) -> None:
    before = {p: p.read_bytes() for p in paths["tmp"].rglob("*") if p.is_file()}
    err = one_line_error(capsys, *[a.format(**{k: str(v) for k, v in paths.items()}) for a in args])
    assert words in err
    assert {p: p.read_bytes() for p in paths["tmp"].rglob("*") if p.is_file()} == before, "nothing was written over"


def test_eval_keeps_an_earlier_predictions_file_and_a_truncated_fold_is_named(capsys, tmp_path: Path) -> None:
    fold = tmp_path / "data" / "rt" / "image-wise" / "fold0.json"
    fold.parent.mkdir(parents=True)
    fold.write_text(json.dumps([{"id": "0100_000", "image": "images/0100_000.png"}])[:25])
    earlier = tmp_path / "pred" / "rtgrasp-server-image-wise-fold0-augmented-as-configured.jsonl"
    earlier.parent.mkdir()
    earlier.write_text('{"id": "0100_000", "success": true}\n')
    command = [
        "eval",
        "--data",
        str(tmp_path / "data"),
        "--split",
        "image-wise",
        "--fold",
        "0",
        "--model-server",
        "http://127.0.0.1:9",
        "--sets",
        "augmented",
    ]
    err = one_line_error(capsys, *command, "--out", str(tmp_path / "pred"))
    assert f"'{earlier}' exists; pass --force" in err
    err = one_line_error(capsys, *command, "--out", str(tmp_path / "pred"), "--force")
    assert f"{fold}: is not a readable fold" in err
    assert earlier.read_text().startswith('{"id"'), "a failed evaluation empties no earlier file"


def _samples_doc() -> dict:
    from rtgrasp_robot.calibration.collect import SAMPLES_FORMAT
    from rtgrasp_robot.config.loader import to_plain
    from rtgrasp_robot.geometry.board import BoardConfig

    sample = {
        "sample": 0,
        "image": "sample_00.png",
        "q_rad": [0.0] * 7,
        "base_T_tcp": np.eye(4).tolist(),
        "corner_ids": list(range(8)),
        "corners_px": [[1.0, 2.0, 3.0]] * 8,
    }  # corners of the wrong shape
    intrinsics = {"width_px": 1280, "height_px": 720, "fx_px": 600.0, "fy_px": 600.0, "cx_px": 640.0, "cy_px": 360.0}
    return {
        "format": SAMPLES_FORMAT,
        "mount": "eye-to-hand",
        "board": to_plain(BoardConfig()),
        "intrinsics": intrinsics,
        "distortion": [0.0] * 5,
        "samples": [sample],
    }


@pytest.mark.parametrize(
    ("content", "words"),
    [
        ("format: [unclosed\n", "is malformed (not valid YAML at line 2"),
        (None, "is malformed (OpenCV"),
        ("", "does not exist: point --samples"),
    ],
    ids=["yaml", "opencv", "missing"],
)
def test_calibrate_solve_with_malformed_samples_is_one_line(capsys, tmp_path: Path, monkeypatch, content, words: str) -> None:
    from rtgrasp_robot.calibration.collect import SAMPLES_FILE

    monkeypatch.chdir(tmp_path)  # the result would go to calibration/ here
    samples = tmp_path / "samples"
    samples.mkdir()
    if content is None:
        (samples / SAMPLES_FILE).write_text(yaml.safe_dump(_samples_doc()))
    elif content:
        (samples / SAMPLES_FILE).write_text(content)
    err = one_line_error(capsys, "calibrate", "solve", "--samples", str(samples), "--name", "broken")
    assert words in err
