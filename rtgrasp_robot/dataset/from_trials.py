"""``rtgrasp-robot dataset from-trials``: a session's trials as a Cornell-layout tree.

Output folder::

    01/pcd0100r.png ...       640x480 colour images: the trial's logged 400x400 crop in the centre,
                              its edge pixels repeated outward (as ``dataset build`` fills
                              what a rotation brings in), so the un-augmented centre crop is the crop
                              the predictor saw
    01/pcd0100cpos.txt ...    the executed grasp's rectangle when the object was lifted (else empty)
    01/pcd0100cneg.txt ...    the executed grasp's rectangle when it failed on the object
    01/pcd0100.txt ...        the logged depth as a point cloud (PCD ASCII, mm, camera frame;
                              no points outside the crop)
    objects.csv               the object map: image_id,object_id,category
    manifest.json             the sessions, every image's trial, outcome, label and rectangle, the
                              finished trials that gave none (by reason), and the merged tree

Rectangles and what counts as a failed grasp: :mod:`rtgrasp_robot.dataset.logged_trials`. The
object id is the object's name; the category is the object file's (as the journal recorded it)
where it has reasoning templates, else the object's name where that is a template key (a
``fruit`` named ``apple``), else ``unknown`` (``dataset build`` then builds the variants that need
none). An image with only a negative rectangle is skipped by ``dataset build`` as Cornell's are.

``--merge TREE`` puts an existing Cornell-layout tree (Cornell, or ``dataset sim``'s) beside the
trials: its files are linked (symlinks) under their own ids, the trials' images take the ids after
its last one, and its object ids are prefixed with the tree's folder name (``sim:mug_003``), so
they never meet a trial's object name.
"""

from __future__ import annotations

import enum
import json
import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2

from rtgrasp_robot.dataset.cornell import (
    FIRST_IMAGE_ID,
    IMAGE_HEIGHT_PX,
    IMAGE_WIDTH_PX,
    LAST_IMAGE_ID,
    load_cornell,
    prepare_tree_output,
    write_point_cloud,
)
from rtgrasp_robot.dataset.cornell_objects import UNKNOWN, ObjectEntry, read_object_map, write_object_map
from rtgrasp_robot.dataset.logged_trials import GraspLabel, LoggedTrial, executed_rect, finished_records, grasp_label, load_trial
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.geometry.rectangles import GraspRect
from rtgrasp_robot.record.journal import SessionDir

MANIFEST_FORMAT = "rtgrasp-trials-cornell/1"
MANIFEST = "manifest.json"
OBJECT_MAP = "objects.csv"
IDS_PER_FOLDER = 100


class CategorySource(str, enum.Enum):
    """Where an image's category came from."""

    OBJECT_FILE = "object file"
    """The object file's category, as the journal recorded it."""
    NAME = "object name"
    """The object's name, a template key where the object file's category is not."""
    UNKNOWN = "unknown"
    """Neither has reasoning templates."""


@dataclass
class TrialsReport:
    """What ``dataset from-trials`` wrote.

    Attributes:
        positives: Images of lifted grasps.
        negatives: Images of grasps that failed on the object.
        unlabelled: Finished trials that gave no rectangle, by reason.
        categories: Images per category source.
        unknown_categories: Object-file categories without templates, with their objects.
        merged: Images linked from the merged tree.
        first_trial_id: The first trials' image id.
    """

    positives: int = 0
    negatives: int = 0
    unlabelled: Counter[str] = field(default_factory=Counter)
    categories: Counter[CategorySource] = field(default_factory=Counter)
    unknown_categories: dict[str, set[str]] = field(default_factory=dict)
    merged: int = 0
    first_trial_id: int = FIRST_IMAGE_ID

    def lines(self, out: Path) -> list[str]:
        """The summary for the terminal."""
        images = self.positives + self.negatives
        lines = [
            (
                f"wrote {images} trial images ({self.positives} lifted: positive, {self.negatives} failed on the object: negative) "
                f"to {out}, from id {self.first_trial_id:04d}"
            )
        ]
        if self.unlabelled:
            lines.append(
                f"no rectangle for {sum(self.unlabelled.values())} finished trials (no grasp was executed, or its failure says "
                f"nothing about it): {', '.join(f'{r} {n}' for r, n in self.unlabelled.most_common())}"
            )
        lines.append(
            "categories: "
            + ", ".join(
                f"{n} from the {s.value}" if s is not CategorySource.UNKNOWN else f"{n} {s.value}" for s, n in self.categories.items()
            )
        )
        for category, names in sorted(self.unknown_categories.items()):
            lines.append(
                f"  '{category}' ({', '.join(sorted(names))}) has no reasoning templates: those images are '{UNKNOWN}'; edit {OBJECT_MAP} to set them"
            )
        if self.negatives:
            lines.append(f"  `dataset build` skips the {self.negatives} images with only a negative rectangle, as it skips Cornell's")
        if self.merged:
            lines.append(f"merged {self.merged} images (linked) under their own ids")
        return lines


def trial_category(trial: LoggedTrial, template_keys: set[str]) -> tuple[str, CategorySource]:
    """The category an image of the trial gets, and where it came from (see the module's docstring)."""
    recorded = trial.record.category or ""
    if recorded in template_keys:
        return recorded, CategorySource.OBJECT_FILE
    if trial.object_name in template_keys:
        return trial.object_name, CategorySource.NAME
    return UNKNOWN, CategorySource.UNKNOWN


def check_output(out: Path, force: bool) -> None:
    """Refuse an output that is a file, or a non-empty folder (``--force``: one this verb wrote,
    which is then emptied of what it wrote).

    Raises:
        ConfigError: What is wrong with it and what to do.
    """
    prepare_tree_output(out, force, manifest_format=MANIFEST_FORMAT, verb="dataset from-trials")


def _image_path(out: Path, image_id: int, suffix: str) -> Path:
    return out / f"{image_id // IDS_PER_FOLDER:02d}" / f"pcd{image_id:04d}{suffix}"


def _write_rects(path: Path, rects: list[GraspRect]) -> None:
    path.write_text("".join(f"{x:.3f} {y:.3f}\n" for rect in rects for x, y in rect.vertices()))


def write_trial_image(out: Path, image_id: int, trial: LoggedTrial, rect: GraspRect) -> None:
    """Write one trial's crop, centred in a Cornell-sized image, with its rectangle and point cloud."""
    crop = trial.crop
    h, w = crop.depth_m.shape
    left, top = (IMAGE_WIDTH_PX - w) // 2, (IMAGE_HEIGHT_PX - h) // 2
    if left < 0 or top < 0:
        raise ConfigError(
            str(trial.session), trial.trial_id, f"the logged crop is {w}x{h}, larger than Cornell's {IMAGE_WIDTH_PX}x{IMAGE_HEIGHT_PX}"
        )
    right, bottom = IMAGE_WIDTH_PX - w - left, IMAGE_HEIGHT_PX - h - top
    bgr = cv2.copyMakeBorder(crop.color_rgb[:, :, ::-1], top, bottom, left, right, cv2.BORDER_REPLICATE)
    depth_m = cv2.copyMakeBorder(crop.depth_m, top, bottom, left, right, cv2.BORDER_CONSTANT, value=0.0)
    k = crop.intrinsics
    intrinsics = type(k)(
        width_px=IMAGE_WIDTH_PX, height_px=IMAGE_HEIGHT_PX, fx_px=k.fx_px, fy_px=k.fy_px, cx_px=k.cx_px + left, cy_px=k.cy_px + top
    )
    moved = GraspRect(rect.x + left, rect.y + top, rect.theta_rad, rect.w, rect.h)
    path = _image_path(out, image_id, "r.png")
    path.parent.mkdir(exist_ok=True)
    cv2.imwrite(str(path), bgr)
    positive = trial.label is GraspLabel.POSITIVE
    _write_rects(_image_path(out, image_id, "cpos.txt"), [moved] if positive else [])
    _write_rects(_image_path(out, image_id, "cneg.txt"), [] if positive else [moved])
    write_point_cloud(_image_path(out, image_id, ".txt"), depth_m, intrinsics)


def merge_tree(tree: Path, object_map: Path | None, out: Path) -> tuple[dict[str, ObjectEntry], int]:
    """Link a Cornell-layout tree's images into ``out`` under their ids.

    Args:
        tree: The tree (folders ``01`` ...).
        object_map: Its object map (default: ``tree/objects.csv``).
        out: The output folder.

    Returns:
        Its images' object map entries (object ids prefixed with the tree's name) and its last id.

    Raises:
        ConfigError: The tree holds no Cornell image, or its object map is missing or leaves images out.
    """
    images, _ = load_cornell(tree)
    map_path = object_map or tree / OBJECT_MAP
    if not map_path.is_file():
        raise ConfigError(
            str(map_path), "--merge-objects", "the merged tree's object map does not exist; pass its map with --merge-objects"
        )
    mapping = read_object_map(map_path)
    missing = [i.image_id for i in images if i.image_id not in mapping]
    if missing:
        raise ConfigError(str(map_path), "", f"{len(missing)} images of {tree} are not mapped, e.g. {', '.join(missing[:5])}")
    prefix = tree.resolve().name
    for image in images:
        folder = out / image.rgb_path.parent.name
        folder.mkdir(exist_ok=True)
        for source in image.rgb_path.parent.glob(f"pcd{image.image_id}*"):
            os.symlink(source.resolve(), folder / source.name)
    entries = {i.image_id: ObjectEntry(f"{prefix}:{mapping[i.image_id].object_id}", mapping[i.image_id].category) for i in images}
    return entries, max(int(i.image_id) for i in images)


def write_trials_dataset(
    sessions: list[SessionDir],
    out: Path,
    template_keys: set[str],
    *,
    merge: Path | None = None,
    merge_objects: Path | None = None,
    force: bool = False,
) -> TrialsReport:
    """Write the sessions' labelled trials (and a merged tree) as a Cornell-layout tree.

    Args:
        sessions: Open session folders.
        out: The output folder (absent, empty, or with ``force`` a previous output).
        template_keys: The categories that have reasoning templates.
        merge: A Cornell-layout tree to put beside the trials.
        merge_objects: Its object map (default: ``merge/objects.csv``).
        force: Replace a previous ``dataset from-trials`` output.

    Returns:
        What was written (also in ``manifest.json``).

    Raises:
        ConfigError: The output is taken, a trial's log disagrees with its journal, or the ids run out.
        SessionError: A session finished no trial.
        TrialLogError: A trial's log is missing or unreadable.
    """
    check_output(out, force)
    finished = [(session, record) for session in sessions for record in finished_records(session)]
    if all(grasp_label(record) is GraspLabel.NONE for _, record in finished):
        reasons = Counter(record.reason for _, record in finished)
        raise ConfigError(
            ", ".join(str(s.path) for s in sessions),
            "",
            f"no finished trial executed a grasp that gives a rectangle "
            f"({', '.join(f'{r} {n}' for r, n in reasons.most_common())}); convert sessions with lifted or failed grasps",
        )
    out.mkdir(parents=True, exist_ok=True)
    report = TrialsReport()
    entries: dict[str, ObjectEntry] = {}
    if merge is not None:
        entries, last = merge_tree(merge, merge_objects, out)
        report.merged = len(entries)
        report.first_trial_id = (last // IDS_PER_FOLDER + 1) * IDS_PER_FOLDER
    images: list[dict[str, Any]] = []
    image_id = report.first_trial_id
    for session, record in finished:
        if grasp_label(record) is GraspLabel.NONE:
            report.unlabelled[record.reason] += 1
            continue
        trial = load_trial(session, record)
        if image_id > LAST_IMAGE_ID:
            raise ConfigError(
                str(out), "", f"more images than Cornell's four-digit ids hold (at most {LAST_IMAGE_ID}); convert fewer sessions"
            )
        try:
            rect = executed_rect(trial)
        except ValueError as err:
            raise ConfigError(str(session.path), record.trial, str(err)) from None
        write_trial_image(out, image_id, trial, rect)
        category, source = trial_category(trial, template_keys)
        report.categories[source] += 1
        if source is CategorySource.UNKNOWN:
            report.unknown_categories.setdefault(str(record.category), set()).add(trial.object_name)
        report.positives += trial.label is GraspLabel.POSITIVE
        report.negatives += trial.label is GraspLabel.NEGATIVE
        entries[f"{image_id:04d}"] = ObjectEntry(trial.object_name, category)
        images.append(
            {
                "image_id": f"{image_id:04d}",
                "session": str(session.path),
                "trial": trial.trial_id,
                "status": record.status,
                "reason": record.reason,
                "label": trial.label.value,
                "category_source": source.value,
                "rectangle": rect.as_list(),
            }
        )
        image_id += 1
    write_object_map(
        out / OBJECT_MAP,
        entries,
        "# written by `rtgrasp-robot dataset from-trials`: each trial's object and its category (see manifest.json)\n",
    )
    manifest = {
        "format": MANIFEST_FORMAT,
        "sessions": [
            {"path": str(s.path.resolve()), "predictor": s.meta.get("predictor"), "objects_sha256": s.meta.get("objects_sha256")}
            for s in sessions
        ],
        "merged": None if merge is None else {"path": str(merge.resolve()), "images": report.merged, "linked": True},
        "unlabelled": dict(report.unlabelled),
        "images": images,
    }
    (out / MANIFEST).write_text(json.dumps(manifest, indent=1))
    return report
