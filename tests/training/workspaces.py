"""The training tests' workspace: a synthetic Cornell tree, its object map, the built dataset and
a tiny LLaVA, in one folder."""

from __future__ import annotations

from pathlib import Path

from rtgrasp_robot.llava.tiny import TinySpec


def training_workspace(root: Path, *, objects: int, spec: TinySpec | None = None) -> Path:
    """Write ``cornell/``, ``map.csv``, ``data/`` (2 samples of each of 2 images per object) and
    ``tiny/`` under ``root``, and return it."""
    from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
    from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
    from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
    from rtgrasp_robot.llava.tiny import build_tiny_vlm

    truth = write_synthetic_cornell(root / "cornell", objects=objects, images_per_object=2)
    write_object_map(root / "map.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    build_dataset(root / "cornell", root / "data", root / "map.csv", BuildSettings(samples_per_image=2, workers=1), progress=False)
    build_tiny_vlm(root / "tiny", spec)
    return root
