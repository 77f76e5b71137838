"""``dataset sim`` writes a Cornell tree that ``dataset build`` reads unchanged, with an exact object-wise split."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
from rtgrasp_robot.dataset.cornell import load_cornell, read_depth
from rtgrasp_robot.dataset.cornell_objects import read_object_map
from rtgrasp_robot.dataset.sim_cornell import MANIFEST_FORMAT, SimSettings, check_output, plan_objects, write_sim_dataset
from rtgrasp_robot.dataset.sim_inputs import workcell_inputs
from rtgrasp_robot.errors import ConfigError

FAMILIES = ("mug", "bowl", "screwdriver")


@pytest.fixture(scope="module")
def inputs():
    return workcell_inputs()


@pytest.fixture(scope="module")
def tree(inputs, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "tree"
    settings = SimSettings(families=FAMILIES, objects_per_family=1, images_per_object=2, seed=5)
    write_sim_dataset(out, settings, inputs[0], progress=False, sources=inputs[1])
    return out


@pytest.fixture(scope="module")
def depth_tree(inputs, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sim") / "depth"
    write_sim_dataset(
        out, SimSettings(families=("can",), objects_per_family=1, images_per_object=1, seed=2, depth=True), inputs[0], progress=False
    )
    return out


def test_cornell_reads_every_image_with_its_object_and_category(tree: Path) -> None:
    images, report = load_cornell(tree)
    mapping = read_object_map(tree / "objects.csv")
    assert [i.image_id for i in images] == [f"{k:04d}" for k in range(100, 106)]
    assert report.skipped_images == {} and report.skipped_nan == 0
    assert all(i.positives and i.pcd_path is None for i in images), "no point clouds without --depth"
    assert {mapping[i.image_id].category for i in images} == {"mug", "bowl", "screwdriver"}
    assert len({mapping[i.image_id].object_id for i in images}) == 3
    assert mapping["0100"] == mapping["0101"] and mapping["0101"] != mapping["0102"]


def test_the_manifest_holds_every_object_and_image(tree: Path) -> None:
    manifest = json.loads((tree / "manifest.json").read_text())
    assert manifest["format"] == MANIFEST_FORMAT and manifest["images"] == 6
    assert set(manifest["sources"]) == {"calibration", "held_out"} and len(manifest["objects_sha256"]) == 64
    for entry in manifest["objects"]:
        assert entry["spec"]["shape"] and entry["nearest_held_out"]["distance_m"] > manifest["held_out_tolerance_m"]
        for image in entry["images"]:
            assert abs(image["placement"]["x"]) <= 0.12 and abs(image["placement"]["y"]) <= 0.12
            assert image["positives"] >= 1 and image["extent_px"] > 20
            assert set(image["realism"]) >= {"depth_noise_m", "edge_holes", "light_variation", "texture_variation", "seed"}
    assert len({json.dumps(i["realism"]) for e in manifest["objects"] for i in e["images"]}) == 6, "every image looks different"


def test_the_point_cloud_is_the_measured_depth_in_mm(depth_tree: Path) -> None:
    depth = read_depth(depth_tree / "01" / "pcd0100.txt")
    valid = np.isfinite(depth)
    assert valid.mean() > 0.95, "only edge holes are missing"
    assert 700 < np.nanmedian(depth) < 1100, "the table is about 0.9 m away"


def test_dataset_build_reads_it_unchanged_and_keeps_each_object_in_one_fold(tree: Path, tmp_path: Path) -> None:
    summary = build_dataset(
        tree, tmp_path / "data", tree / "objects.csv", BuildSettings(samples_per_image=2, seed=1, workers=1), progress=False
    )
    assert summary["images"] == 6 and summary["samples"] == 12
    mapping = read_object_map(tree / "objects.csv")
    folds: dict[str, set[int]] = {}
    for image, fold in summary["folds"]["object-wise"].items():
        folds.setdefault(mapping[image].object_id, set()).add(fold)
    assert all(len(f) == 1 for f in folds.values()) and len(folds) == 3


def test_dataset_build_depth_reads_the_point_clouds(depth_tree: Path, tmp_path: Path) -> None:
    out = tmp_path / "data"
    build_dataset(
        depth_tree, out, depth_tree / "objects.csv", BuildSettings(samples_per_image=2, seed=1, depth=True, workers=1), progress=False
    )
    depth = [cv2.imread(str(path), cv2.IMREAD_UNCHANGED) for path in sorted((out / "depth").iterdir())]
    assert len(depth) == 3, "two augmented samples and the image's original centre crop"
    assert all(d.dtype == np.uint16 and 700 < np.median(d[d > 0]) < 1100 for d in depth)


def test_each_negative_says_why_it_fails_and_correction_dialogues_tell_it_in_the_apps_words(tree: Path, tmp_path: Path) -> None:
    from rtgrasp_robot.answer.feedback import FailureKind, feedback_text

    images, _ = load_cornell(tree)
    for image in images:
        written = image.rgb_path.with_name(f"pcd{image.image_id}cneg_kinds.txt").read_text().split()
        assert image.negative_kinds is not None and written == [k.value for k in image.negative_kinds]
        assert len(image.negative_kinds) == len(image.negatives)
    seen = {k for image in images for k in image.negative_kinds}
    assert FailureKind.WRONG_PART in seen and len(seen) > 1 and FailureKind.FAILED not in seen, seen
    out = tmp_path / "data"
    summary = build_dataset(
        tree, out, tree / "objects.csv", BuildSettings(samples_per_image=2, seed=1, workers=1, correction_fraction=1.0), progress=False
    )
    by_id = {image.image_id: image for image in images}
    dialogues = [json.loads(line) for line in (out / "samples.jsonl").read_text().splitlines()]
    dialogues = [r for r in dialogues if "correction" in r]
    assert summary["correction_samples"] == len(dialogues) > 0
    for record in dialogues:
        kind = FailureKind(record["correction"]["failure_kind"])
        assert record["correction"]["instruction"] == feedback_text(kind) and kind in by_id[record["source_image"]].negative_kinds
    assert {r["correction"]["failure_kind"] for r in dialogues} != {FailureKind.FAILED.value}


def test_a_kinds_file_that_does_not_match_its_rectangles_is_named(tree: Path, tmp_path: Path) -> None:
    import shutil

    copy = Path(shutil.copytree(tree, tmp_path / "tree"))
    (copy / "01" / "pcd0100cneg_kinds.txt").write_text("too_wide\n" * 999)
    with pytest.raises(ConfigError, match="kinds for the"):
        load_cornell(copy)
    (copy / "01" / "pcd0100cneg_kinds.txt").write_text("exploded\n" * len(load_cornell(tree)[0][0].negatives))
    with pytest.raises(ConfigError, match="exploded"):
        load_cornell(copy)


def test_an_output_is_never_overwritten_without_force(tree: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="not empty"):
        check_output(tree, force=False)
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="no `dataset sim` output"):
        check_output(other, force=True)
    assert (other / "notes.txt").read_text() == "mine"
    with pytest.raises(ConfigError, match="is a file"):
        check_output(other / "notes.txt", force=True)


def test_force_replaces_only_what_dataset_sim_wrote(inputs, tmp_path: Path) -> None:
    out = tmp_path / "tree"
    settings = SimSettings(families=("ball",), objects_per_family=1, images_per_object=2, seed=0)
    write_sim_dataset(out, settings, inputs[0], progress=False)
    (out / "README.txt").write_text("kept")
    write_sim_dataset(
        out, SimSettings(families=("ball",), objects_per_family=1, images_per_object=1, seed=1), inputs[0], force=True, progress=False
    )
    assert sorted(p.name for p in (out / "01").iterdir()) == [
        "pcd0100box.txt",
        "pcd0100cneg.txt",
        "pcd0100cneg_kinds.txt",
        "pcd0100cpos.txt",
        "pcd0100r.png",
    ]
    assert (out / "README.txt").read_text() == "kept"


def test_too_many_images_for_cornell_ids_are_refused() -> None:
    with pytest.raises(ConfigError, match="four-digit ids"):
        plan_objects(SimSettings(families=("mug", "cup"), objects_per_family=1000, images_per_object=6))


@pytest.mark.slow
def test_the_output_does_not_depend_on_the_workers(inputs, tmp_path: Path) -> None:
    trees = []
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        write_sim_dataset(
            out,
            SimSettings(families=("can", "spoon"), objects_per_family=1, images_per_object=2, seed=3, workers=workers),
            inputs[0],
            progress=False,
        )
        trees.append(out)
    files = sorted(p.relative_to(trees[0]) for p in trees[0].rglob("*") if p.is_file() and p.name != "manifest.json")
    assert len(files) == 21, "4 images of 5 files each (colour, positives, negatives, their kinds, the object's box), and objects.csv"
    for path in files:
        assert (trees[0] / path).read_bytes() == (trees[1] / path).read_bytes(), path
    manifests = [json.loads((t / "manifest.json").read_text()) for t in trees]
    for manifest in manifests:
        manifest["settings"].pop("workers")
    assert manifests[0] == manifests[1]


def test_each_image_has_its_object_box_around_its_grasps(tree: Path) -> None:
    images = load_cornell(tree)[0]
    assert images and all(image.object_box_px is not None for image in images)
    for image in images:
        u_min, v_min, u_max, v_max = image.object_box_px
        centres = np.array([[r.x, r.y] for r in image.positives])
        assert np.all((centres >= [u_min - 3, v_min - 3]) & (centres <= [u_max + 3, v_max + 3])), image.image_id


def test_dataset_build_object_window_centres_each_original_on_the_object_box_enlarged(tree: Path, tmp_path: Path) -> None:
    from rtgrasp_robot.geometry.windows import window_around

    whole = build_dataset(
        tree, tmp_path / "whole", tree / "objects.csv", BuildSettings(samples_per_image=2, seed=1, workers=1), progress=False
    )
    windowed = build_dataset(
        tree,
        tmp_path / "win",
        tree / "objects.csv",
        BuildSettings(samples_per_image=2, seed=1, workers=1, object_window_px=200),
        progress=False,
    )
    assert windowed["settings"]["object_window_px"] == 200 and whole["settings"]["object_window_px"] == 0
    boxes = {image.image_id: image.object_box_px for image in load_cornell(tree)[0]}

    def originals(folder: str) -> dict[str, list]:
        lines = (tmp_path / folder / "originals.jsonl").read_text().splitlines()
        return {r["source_image"]: r["rectangles"] for r in map(json.loads, lines)}

    before, after = originals("whole"), originals("win")
    for image_id, rects in after.items():
        u_min, v_min, u_max, v_max = boxes[image_id]
        # the original is the centre 400x400 of the 640x480 image: 120 px in, 40 px down
        centre = ((u_min + u_max) / 2 - 120, (v_min + v_max) / 2 - 40)
        window = window_around(centre, max(u_max - u_min, v_max - v_min), (400, 400), 200)
        expected = (np.array(before[image_id])[:, :2] - [window.u0_px, window.v0_px]) * (400 / window.side_px)
        for centre_px in np.array(rects)[:, :2]:
            assert np.min(np.linalg.norm(expected - centre_px, axis=1)) < 0.5, (
                "each rectangle is one of the whole crop's, moved by the window"
            )
    scale = np.median([np.median(np.array(r)[:, 3]) for r in after.values()]) / np.median(
        [np.median(np.array(r)[:, 3]) for r in before.values()]
    )
    assert scale > 1.5, "the object is seen enlarged"
