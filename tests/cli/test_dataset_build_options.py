"""``dataset build``'s augmentation ranges from the command line."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell


@pytest.fixture(scope="module")
def cornell(tmp_path_factory):
    root = tmp_path_factory.mktemp("cornell")
    truth = write_synthetic_cornell(root, objects=2, images_per_object=2, seed=3)
    object_map = root / "objects.csv"
    write_object_map(object_map, {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    return root, object_map


def test_no_rotation_zoom_or_shift_gives_the_centre_crop(cornell, tmp_path) -> None:
    root, object_map = cornell
    out = tmp_path / "data"
    rc = main(
        [
            "dataset",
            "build",
            str(root),
            "--out",
            str(out),
            "--object-map",
            str(object_map),
            "--samples-per-image",
            "2",
            "--workers",
            "1",
            "--max-rotation-deg",
            "0",
            "--zoom",
            "1,1",
            "--max-shift-px",
            "0",
        ]
    )
    assert rc == 0
    augment = json.loads((out / "build.json").read_text())["settings"]["augment"]
    assert augment["max_rotation_rad"] == 0.0 and augment["zoom_range"] == [1.0, 1.0] and augment["max_shift_px"] == 0.0
    record = json.loads((out / "samples.jsonl").read_text().splitlines()[0])
    source = next(root.rglob(f"pcd{record['source_image']}r.png"))
    image = cv2.imread(str(source))
    h, w = image.shape[:2]
    centre = image[h // 2 - 200 : h // 2 + 200, w // 2 - 200 : w // 2 + 200]
    sample = cv2.imread(str(out / record["image"]))
    assert np.abs(sample.astype(int) - centre.astype(int)).mean() < 1.0


def test_the_default_ranges_are_cornells(cornell, tmp_path) -> None:
    root, object_map = cornell
    out = tmp_path / "data"
    assert (
        main(
            [
                "dataset",
                "build",
                str(root),
                "--out",
                str(out),
                "--object-map",
                str(object_map),
                "--samples-per-image",
                "1",
                "--workers",
                "1",
            ]
        )
        == 0
    )
    augment = json.loads((out / "build.json").read_text())["settings"]["augment"]
    assert augment["max_rotation_rad"] == pytest.approx(math.pi) and augment["zoom_range"] == [0.8, 1.2]


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--zoom", "1.2"], "MIN,MAX"),
        (["--zoom", "1.2,0.9"], "MIN <= MAX"),
        (["--max-rotation-deg", "200"], "at least 0 and at most 180"),
        (["--max-shift-px", "-1"], "--max-shift-px: must be a finite number, at least 0"),
        (["--zoom", "0.9,inf"], "finite 0 < MIN <= MAX"),
        (["--max-shift-px", "nan"], "got 'nan'"),
        (["--workers", "0"], "--workers: must be a whole number, at least 1"),
        (["--workers", "-1"], "got '-1'"),
        (["--seed", "-1"], "--seed: must be a whole number, at least 0"),
    ],
)
def test_impossible_ranges_exit_2_with_one_line(cornell, tmp_path, capsys, flags, message) -> None:
    root, object_map = cornell
    assert main(["dataset", "build", str(root), "--out", str(tmp_path / "d"), "--object-map", str(object_map), *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
