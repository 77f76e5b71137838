"""``dataset build`` on a synthetic Cornell tree: three variants, valid LLaVA JSON, disjoint folds."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.answer import POSE_LABELS, answer_format, parse_bare_pose, parse_pose
from rtgrasp_robot.cli.main import main
from rtgrasp_robot.dataset.build import BuildSettings, SampleSet, build_dataset, load_fold
from rtgrasp_robot.dataset.cornell import load_cornell
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, propose_objects, read_object_map, write_object_map
from rtgrasp_robot.dataset.splits import FOLDS, SPLITS
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.dataset.templates import VARIANTS, load_templates
from rtgrasp_robot.errors import ConfigError

SAMPLES = 4


@pytest.fixture(scope="module")
def cornell(tmp_path_factory) -> tuple[Path, list]:
    root = tmp_path_factory.mktemp("cornell")
    return root, write_synthetic_cornell(root, objects=10, images_per_object=3, seed=1)


@pytest.fixture(scope="module")
def object_map(cornell, tmp_path_factory) -> Path:
    _root, truth = cornell
    path = tmp_path_factory.mktemp("map") / "objects.csv"
    write_object_map(path, {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    return path


@pytest.fixture(scope="module")
def built(cornell, object_map, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("built") / "data"
    build_dataset(cornell[0], out, object_map, BuildSettings(samples_per_image=SAMPLES, seed=7, workers=2), progress=False)
    return out


def test_the_shipped_templates_cover_74_categories_with_5_each() -> None:
    templates = load_templates()
    assert len(templates.by_category) >= 74
    assert all(len(t) >= 5 for t in templates.by_category.values())
    for key in ("mug", "cup", "screwdriver", "knife", "scissors"):
        assert key in templates.by_category
    assert all("handle" in t for t in templates.by_category["screwdriver"] + templates.by_category["knife"])
    assert all("handle" in t or "rim" in t or "edge" in t for t in templates.by_category["mug"])


def test_all_variants_and_folds_are_written_as_llava_conversations(built: Path) -> None:
    records = [json.loads(line) for line in (built / "samples.jsonl").read_text().splitlines()]
    assert 0 < len(records) <= 30 * SAMPLES
    for variant in VARIANTS:
        fmt = answer_format(variant)
        for split in SPLITS:
            total = 0
            for k in range(FOLDS):
                entries = load_fold(built, split, k, variant)
                total += len(entries)
                for entry in entries:
                    human, gpt = entry["conversations"]
                    assert human["from"] == "human" and human["value"].startswith("<image>\n")
                    whole = gpt["value"] if not fmt.reasoning else gpt["value"].splitlines()[-1]
                    assert gpt["from"] == "gpt" and re.fullmatch(fmt.regex, whole)
                    assert (built / entry["image"]).is_file() and entry["rectangles"]
            assert total == len(records)
    rt, bare, labelled = (load_fold(built, "image-wise", 0, v)[0]["conversations"][1]["value"] for v in VARIANTS)
    assert len(rt.splitlines()) == 2 and "lies in" not in rt and rt.splitlines()[-1].startswith("Grasp: [x=")
    assert re.fullmatch(r"\[\d\.\d{3}, \d\.\d{3}, -?\d\.\d{3}\]", bare), "No Reasoning-A is numbers only"
    assert labelled.startswith(POSE_LABELS) and labelled.splitlines()[-1].startswith("Grasp: [x=")
    assert not (built / "rt-located").exists(), "the project's own variant is written only when asked for"


def test_rt_is_the_category_template_then_the_pose_and_rt_located_adds_the_location(built: Path) -> None:
    templates = load_templates()
    for line in (built / "samples.jsonl").read_text().splitlines()[:20]:
        record = json.loads(line)
        reasoning, pose = record["answers"]["rt"].split("\n")
        assert reasoning in templates.by_category[record["category"]]
        located, located_pose = record["answers"]["rt-located"].split("\n")
        assert located.startswith(reasoning + " The part to grasp lies in ") and located_pose == pose
        assert parse_pose(record["answers"]["no-reasoning-b"]) == parse_bare_pose(record["answers"]["no-reasoning-a"]) == parse_pose(pose)


def test_the_located_variant_is_written_when_asked_for(cornell, object_map, tmp_path: Path) -> None:
    out = tmp_path / "located"
    assert (
        main(
            [
                "dataset",
                "build",
                str(cornell[0]),
                "--out",
                str(out),
                "--object-map",
                str(object_map),
                "--samples-per-image",
                "1",
                "--workers",
                "1",
                "--variants",
                "rt,rt-located",
            ]
        )
        == 0
    )
    entry = load_fold(out, "object-wise", 0, "rt-located")[0]
    assert "lies in" in entry["conversations"][1]["value"]
    with pytest.raises(ConfigError, match="no no-reasoning-a variant.*--variants"):
        load_fold(out, "object-wise", 0, "no-reasoning-a")
    assert (
        main(
            ["dataset", "build", str(cornell[0]), "--out", str(tmp_path / "bad"), "--object-map", str(object_map), "--variants", "rt,nope"]
        )
        == 2
    )


def test_the_answer_pose_is_one_of_the_samples_rectangles(built: Path) -> None:
    for line in (built / "samples.jsonl").read_text().splitlines()[:20]:
        record = json.loads(line)
        pose = parse_pose(record["answers"]["rt"])
        target = record["target"]
        assert target in record["rectangles"]
        assert abs(pose.x * 400 - target[0]) < 0.25 and abs(pose.y * 400 - target[1]) < 0.25
        assert all(0 <= v <= 399 for r in record["rectangles"] for v in np.array(r)[:2])


def test_each_image_has_its_un_augmented_centre_crop_with_its_rectangles_moved(cornell, built: Path) -> None:
    import cv2

    root, truth = cornell
    images = {i.image_id: i for i in load_cornell(root)[0]}
    originals = [json.loads(line) for line in (built / "originals.jsonl").read_text().splitlines()]
    assert len(originals) == json.loads((built / "build.json").read_text())["originals"] == len(truth), (
        "every synthetic grasp lies inside the centre crop"
    )
    for record in originals[:6]:
        source = cv2.imread(str(images[record["source_image"]].rgb_path))
        assert np.array_equal(cv2.imread(str(built / record["image"])), source[40:440, 120:520]), "640x480 -> the centre 400x400, unchanged"
        inside = [
            r
            for r in images[record["source_image"]].positives
            if np.all((r.vertices() - [120, 40] >= 0) & (r.vertices() - [120, 40] <= 399))
        ]
        assert np.allclose(np.array(record["rectangles"])[:, :2], [[r.x - 120, r.y - 40] for r in inside], atol=1e-6)
    for split in SPLITS:
        for k in range(FOLDS):
            augmented = {e["source_image"] for e in load_fold(built, split, k)}
            original = load_fold(built, split, k, "rt", SampleSet.ORIGINAL)
            assert {e["source_image"] for e in original} == augmented and all(e["id"].endswith("_original") for e in original)


def test_object_wise_folds_are_disjoint_by_object(built: Path) -> None:
    objects = [{e["object"] for e in load_fold(built, "object-wise", k)} for k in range(FOLDS)]
    for k in range(FOLDS):
        train = set().union(*(objects[j] for j in range(FOLDS) if j != k))
        assert not (objects[k] & train), f"fold {k} shares objects with its training folds"
    images = [{e["id"].split("_")[0] for e in load_fold(built, "image-wise", k)} for k in range(FOLDS)]
    assert all(not (images[a] & images[b]) for a in range(FOLDS) for b in range(a + 1, FOLDS))


def test_the_build_is_deterministic_for_a_seed(cornell, object_map, built: Path, tmp_path: Path) -> None:
    again = tmp_path / "again"
    summary = build_dataset(cornell[0], again, object_map, BuildSettings(samples_per_image=SAMPLES, seed=7, workers=1), progress=False)
    assert summary["sha256"] == json.loads((built / "build.json").read_text())["sha256"]


def test_refinement_dialogues_add_a_wrong_answer_and_the_named_part_and_change_nothing_else(
    cornell, object_map, built: Path, tmp_path: Path
) -> None:
    from rtgrasp_robot.dataset.refinement import GRASPED_PART

    out = tmp_path / "refine"
    summary = build_dataset(
        cornell[0], out, object_map, BuildSettings(samples_per_image=SAMPLES, seed=7, workers=1, refinement_fraction=1.0), progress=False
    )
    records = [json.loads(line) for line in (out / "samples.jsonl").read_text().splitlines()]
    plain = [json.loads(line) for line in (built / "samples.jsonl").read_text().splitlines()]
    assert [{k: v for k, v in r.items() if k != "refinement"} for r in records] == plain, "the dialogues draw from a generator of their own"
    dialogues = [r for r in records if "refinement" in r]
    assert summary["refinement_samples"] == len(dialogues) > 0
    assert all(r["category"] in GRASPED_PART for r in dialogues)
    entries = {e["id"]: e for k in range(FOLDS) for e in load_fold(out, "image-wise", k, "rt")}
    for record in dialogues:
        first, wrong, refinement, right = (t["value"] for t in entries[record["id"]]["conversations"])
        assert first.endswith(record["instruction"]) and GRASPED_PART[record["category"]] in refinement
        pose = parse_pose(wrong)
        assert (pose.x * 400, pose.y * 400) == pytest.approx(record["refinement"]["target"][:2], abs=0.5), (
            "the wrong answer grasps a negative"
        )
        assert parse_pose(right) == parse_pose(record["answers"]["rt"])
    assert all(len(e["conversations"]) == 2 for e in load_fold(out, "image-wise", 0, "rt", SampleSet.ORIGINAL)), (
        "originals stay single-turn"
    )
    assert (
        main(
            [
                "dataset",
                "build",
                str(cornell[0]),
                "--out",
                str(tmp_path / "z"),
                "--object-map",
                str(object_map),
                "--refinement-fraction",
                "1.5",
            ]
        )
        == 2
    )


def test_correction_dialogues_tell_a_failing_grasp_in_the_apps_words_then_answer_right_and_change_nothing_else(
    cornell, object_map, built: Path, tmp_path: Path
) -> None:
    from rtgrasp_robot.answer.feedback import FailureKind, feedback_text
    from rtgrasp_robot.training.data import GraspSamples

    out = tmp_path / "correct"
    summary = build_dataset(
        cornell[0], out, object_map, BuildSettings(samples_per_image=SAMPLES, seed=7, workers=1, correction_fraction=1.0), progress=False
    )
    records = [json.loads(line) for line in (out / "samples.jsonl").read_text().splitlines()]
    plain = [json.loads(line) for line in (built / "samples.jsonl").read_text().splitlines()]
    assert [{k: v for k, v in r.items() if k != "correction"} for r in records] == plain, "the dialogues draw from a generator of their own"
    dialogues = [r for r in records if "correction" in r]
    assert summary["correction_samples"] == len(dialogues) > 0 and summary["refinement_samples"] == 0
    by_image = {image.image_id: image for image in load_cornell(cornell[0])[0]}
    entries = {e["id"]: e for k in range(FOLDS) for e in load_fold(out, "image-wise", k, "rt")}
    for record in dialogues:
        correction = record["correction"]
        assert correction["failure_kind"] == FailureKind.FAILED, "Cornell rectangles do not say why a negative fails"
        first, wrong, feedback, right = (t["value"] for t in entries[record["id"]]["conversations"])
        assert first.endswith(record["instruction"]) and feedback == correction["instruction"] == feedback_text(FailureKind.FAILED)
        pose = parse_pose(wrong)
        assert (pose.x * 400, pose.y * 400) == pytest.approx(correction["target"][:2], abs=0.5), "the wrong answer grasps a negative"
        assert by_image[record["source_image"]].negatives, "only an image with negatives gives a correction"
        assert parse_pose(right) == parse_pose(record["answers"]["rt"])
    sample = GraspSamples([entries[dialogues[0]["id"]]], out)[0]
    assert [t.text for t in sample["history"]][1:] == [entries[dialogues[0]["id"]]["conversations"][1]["value"]]
    assert sample["instruction"] == feedback_text(FailureKind.FAILED), "training supervises the right answer after the feedback"
    both = build_dataset(
        cornell[0],
        tmp_path / "both",
        object_map,
        BuildSettings(samples_per_image=SAMPLES, seed=7, workers=1, correction_fraction=1.0, refinement_fraction=1.0),
        progress=False,
    )
    assert both["refinement_samples"] > 0 and both["correction_samples"] == summary["correction_samples"] - both["refinement_samples"]
    assert (
        main(
            [
                "dataset",
                "build",
                str(cornell[0]),
                "--out",
                str(tmp_path / "z"),
                "--objects",
                str(object_map),
                "--correction-fraction",
                "1.5",
            ]
        )
        == 2
    )


def test_bad_inputs_are_named(cornell, object_map, tmp_path: Path) -> None:
    lines = object_map.read_text().splitlines()
    partial = tmp_path / "partial.csv"
    partial.write_text("\n".join(lines[:-3]) + "\n")
    with pytest.raises(ConfigError, match="not mapped"):
        build_dataset(cornell[0], tmp_path / "x", partial, BuildSettings(samples_per_image=1, workers=1), progress=False)
    unknown = tmp_path / "unknown.csv"
    unknown.write_text(object_map.read_text().replace(",mug", ",flux_capacitor"))
    with pytest.raises(ConfigError, match="flux_capacitor"):
        build_dataset(cornell[0], tmp_path / "y", unknown, BuildSettings(samples_per_image=1, workers=1), progress=False)
    assert main(["dataset", "build", str(cornell[0]), "--out", str(tmp_path / "z"), "--object-map", str(tmp_path / "none.csv")]) == 2


@pytest.mark.parametrize("side", ["-5", "401", "nan"])
def test_an_object_window_outside_the_crop_is_one_line(cornell, object_map, tmp_path: Path, side: str, capsys) -> None:
    args = ["dataset", "build", str(cornell[0]), "--out", str(tmp_path / "w"), "--object-map", str(object_map), "--object-window", side]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "--object-window" in err and "400" in err and len(err.splitlines()) == 1 and not (tmp_path / "w").exists()


def test_without_boxes_the_window_is_centred_on_the_rectangles_and_enlarges_them(cornell, object_map, built: Path, tmp_path: Path) -> None:
    out = tmp_path / "windowed"
    build_dataset(
        cornell[0], out, object_map, BuildSettings(samples_per_image=SAMPLES, seed=7, workers=1, object_window_px=150), progress=False
    )

    def originals(folder: Path) -> dict[str, np.ndarray]:
        lines = (folder / "originals.jsonl").read_text().splitlines()
        return {r["source_image"]: np.array(r["rectangles"]) for r in map(json.loads, lines)}

    whole, windowed = originals(built), originals(out)
    assert windowed.keys() == whole.keys()
    ratios = [np.median(rects[:, 3]) / np.median(whole[image_id][:, 3]) for image_id, rects in windowed.items()]
    assert max(ratios) <= 400 / 150 * 1.01, "a window is at least 150 px"
    assert min(ratios) >= 1.0 and np.median(ratios) > 1.5, "the object is seen enlarged; a large one's window grows to hold it"
    for rects in windowed.values():
        assert np.all(np.abs(rects[:, :2].mean(axis=0) - 200) < 120), "the window is centred on the object's rectangles"


def unfilled_map(cornell, path: Path) -> Path:
    """The object map with every category unfilled: ``unknown``, and one empty."""
    entries = {t.image_id: ObjectEntry(str(t.object_id), "unknown") for t in cornell[1]}
    first = min(entries)
    entries[first] = ObjectEntry(entries[first].object_id, "")
    write_object_map(path, entries)
    return path


def test_unfilled_categories_build_the_variants_that_need_none_and_say_what_was_skipped(cornell, tmp_path: Path, capsys) -> None:
    objects = unfilled_map(cornell, tmp_path / "objects.csv")
    out = tmp_path / "data"
    assert (
        main(
            [
                "dataset",
                "build",
                str(cornell[0]),
                "--out",
                str(out),
                "--object-map",
                str(objects),
                "--samples-per-image",
                "1",
                "--workers",
                "1",
            ]
        )
        == 0
    )
    said = capsys.readouterr().out
    assert "skipped the rt variant: 30 of 30 images have no category ('unknown' or empty)" in said
    assert "variants no-reasoning-a, no-reasoning-b" in said
    assert not (out / "rt").exists()
    for variant in ("no-reasoning-a", "no-reasoning-b"):
        for split in SPLITS:
            assert sum(len(load_fold(out, split, k, variant)) for k in range(FOLDS)) == 30
    summary = json.loads((out / "build.json").read_text())
    assert summary["variants"] == ["no-reasoning-a", "no-reasoning-b"] and list(summary["skipped_variants"]) == ["rt"]
    record = json.loads((out / "samples.jsonl").read_text().splitlines()[0])
    assert set(record["answers"]) == {"no-reasoning-a", "no-reasoning-b"}
    assert parse_bare_pose(record["answers"]["no-reasoning-a"]) is not None


def test_a_variant_asked_for_that_needs_categories_is_still_refused(cornell, tmp_path: Path, capsys) -> None:
    objects = unfilled_map(cornell, tmp_path / "objects.csv")
    rc = main(
        [
            "dataset",
            "build",
            str(cornell[0]),
            "--out",
            str(tmp_path / "data"),
            "--object-map",
            str(objects),
            "--variants",
            "rt,no-reasoning-a",
            "--workers",
            "1",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err
    assert "--variants rt needs every image's category" in err and "'unknown' or empty" in err
    assert not (tmp_path / "data").exists() or not any((tmp_path / "data").iterdir())


def test_variants_without_reasoning_need_no_templates(cornell, object_map, tmp_path: Path) -> None:
    misspelt = tmp_path / "misspelt.csv"
    misspelt.write_text(object_map.read_text().replace(",mug", ",mugg"))
    summary = build_dataset(
        cornell[0], tmp_path / "data", misspelt, BuildSettings(samples_per_image=1, workers=1, variants=("no-reasoning-b",)), progress=False
    )
    assert summary["variants"] == ["no-reasoning-b"] and summary["skipped_variants"] == {}
    with pytest.raises(ConfigError, match="mugg"):
        build_dataset(cornell[0], tmp_path / "all", misspelt, BuildSettings(samples_per_image=1, workers=1), progress=False)


def test_the_object_proposal_groups_consecutive_similar_images(cornell, tmp_path: Path, capsys) -> None:
    root, truth = cornell
    assert main(["dataset", "objects", str(root), "--out", str(tmp_path / "proposal.csv")]) == 0
    out = capsys.readouterr().out
    assert "PROPOSED" in out and "30 images" in out
    text = (tmp_path / "proposal.csv").read_text()
    assert text.startswith("# PROPOSAL")
    proposal = read_object_map(tmp_path / "proposal.csv")
    by_object: dict[str, set[int]] = {}
    for t in truth:
        by_object.setdefault(proposal[t.image_id].object_id, set()).add(t.object_id)
    assert all(len(true_ids) == 1 for true_ids in by_object.values()), "no proposed object mixes two true objects"
    assert len(by_object) == 10
    assert {e.category for e in proposal.values()} == {"unknown"}
    images, _ = load_cornell(root)
    assert propose_objects(images) == proposal


def test_depth_crops_follow_the_colour_crops(cornell, object_map, tmp_path: Path) -> None:
    import cv2

    out = tmp_path / "with-depth"
    assert (
        main(
            [
                "dataset",
                "build",
                str(cornell[0]),
                "--out",
                str(out),
                "--object-map",
                str(object_map),
                "--samples-per-image",
                "1",
                "--workers",
                "1",
                "--depth",
            ]
        )
        == 0
    )
    for image_path in sorted((out / "images").glob("*.png"))[:5]:
        depth = cv2.imread(str(out / "depth" / image_path.name), cv2.IMREAD_UNCHANGED)
        colour = cv2.imread(str(image_path))
        assert depth.dtype == np.uint16 and depth.shape == (400, 400)
        on_object = depth > 0
        assert on_object.sum() > 20
        background = colour[5, 5].astype(int)
        assert np.abs(colour[on_object].astype(int) - background).sum(axis=1).mean() > 30, "depth points lie on the object"
