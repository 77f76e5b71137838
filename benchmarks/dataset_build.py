"""Dataset build throughput (samples/s, and the projected time for the full ~76k) and the
rectangle metric's throughput (pairs/s), on a synthetic Cornell tree.

    .venv/bin/python benchmarks/dataset_build.py [--images 40] [--samples-per-image 20] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.evaluation.metric import rotated_iou

FULL_IMAGES = 885
FULL_SAMPLES_PER_IMAGE = 86


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=40)
    parser.add_argument("--samples-per-image", type=int, default=20)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--pairs", type=int, default=200_000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "cornell"
        truth = write_synthetic_cornell(root, objects=max(1, args.images // 4), images_per_object=4)
        object_map = Path(tmp) / "objects.csv"
        write_object_map(object_map, {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
        start = time.perf_counter()
        summary = build_dataset(
            root,
            Path(tmp) / "out",
            object_map,
            BuildSettings(samples_per_image=args.samples_per_image, workers=args.workers),
            progress=False,
        )
        elapsed = time.perf_counter() - start
    rate = summary["samples"] / elapsed
    full = FULL_IMAGES * FULL_SAMPLES_PER_IMAGE
    print(
        f"dataset build: {summary['samples']} samples from {summary['images']} images in {elapsed:.1f} s "
        f"with {args.workers} workers: {rate:.0f} samples/s"
    )
    print(f"projected for the full dataset ({FULL_IMAGES} images x {FULL_SAMPLES_PER_IMAGE} = {full} samples): {full / rate / 60:.1f} min")

    rng = np.random.default_rng(0)
    n = args.pairs
    a = np.column_stack(
        [rng.uniform(150, 250, n), rng.uniform(150, 250, n), rng.uniform(-1.6, 1.6, n), rng.uniform(10, 90, n), rng.uniform(5, 40, n)]
    )
    b = np.column_stack(
        [rng.uniform(150, 250, n), rng.uniform(150, 250, n), rng.uniform(-1.6, 1.6, n), rng.uniform(10, 90, n), rng.uniform(5, 40, n)]
    )
    start = time.perf_counter()
    rotated_iou(a, b)
    elapsed = time.perf_counter() - start
    print(f"rectangle IoU (shapely 2, vectorised): {n} pairs in {elapsed:.2f} s = {n / elapsed:,.0f} pairs/s")


if __name__ == "__main__":
    main()
