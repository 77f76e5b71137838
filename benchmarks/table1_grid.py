"""The paper's whole Table I grid (GR-ConvNet and 2 strategies x 3 variants, on both splits' 5
folds: 70 cells) end to end on the tiny model, with one training step per cell; then the same
command again, which must resume every cell without retraining. The test suite runs one fold of
it with two of the variants (10 cells, tests/training/test_train.py); this is the full grid's check and its time.

    .venv/bin/python benchmarks/table1_grid.py [--folds 0,1,2,3,4] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

from rtgrasp_robot.cli.main import main as cli
from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.llava.tiny import build_tiny_vlm

ROWS = 1 + 2 * 3  # GR-ConvNet, and each strategy x variant
SPLITS = 2
# The tiny budget of every cell: one step, one evaluated sample (the test's settings).
TINY = [
    "--max-steps",
    "1",
    "--batch-size",
    "2",
    "--per-device-batch",
    "2",
    "--eval-limit",
    "1",
    "--grconvnet-input-px",
    "16",
    "--grconvnet-channels",
    "2",
    "--grconvnet-max-steps",
    "1",
    "--grconvnet-batch-size",
    "2",
]


def prepare(root: Path) -> None:
    """The test's synthetic dataset (10 objects x 3 images, 4 samples each, with depth) and tiny model."""
    truth = write_synthetic_cornell(root / "cornell", objects=10, images_per_object=3)
    write_object_map(root / "map.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    build_dataset(
        root / "cornell", root / "data", root / "map.csv", BuildSettings(samples_per_image=4, workers=1, depth=True), progress=False
    )
    build_tiny_vlm(root / "tiny")


def timed(args: list[str]) -> float:
    """Run the command line; returns its time [s], exits if it failed."""
    start = time.perf_counter()
    code = cli(args)
    if code != 0:
        sys.exit(f"experiment table1 exited with {code}")
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folds", default="0,1,2,3,4", help="comma-separated folds (default: all five)")
    parser.add_argument("--keep", type=Path, help="work in this folder (kept) instead of a temporary one")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        prepare(root)
        command = [
            "experiment",
            "table1",
            "--data",
            str(root / "data"),
            "--base",
            str(root / "tiny"),
            "--out",
            str(root / "table1"),
            "--folds",
            args.folds,
            *TINY,
        ]
        first_s = timed(command)
        cells = ROWS * SPLITS * len(args.folds.split(","))
        results = json.loads((root / "table1" / "table1.json").read_text())
        if len(results) != cells:
            sys.exit(f"table1.json holds {len(results)} cells, not {cells}")
        written = {p: p.stat().st_mtime_ns for p in (root / "table1").rglob("eval.json")}
        resume_s = timed(command)
        rewritten = [p for p, t in written.items() if p.stat().st_mtime_ns != t]
        if rewritten:
            sys.exit(f"the resumed run rewrote {len(rewritten)} cells' eval.json, e.g. {rewritten[0]}")
    print(f"table1: {cells} cells in {first_s:.1f} s ({first_s / cells:.2f} s a cell); resumed with none rerun in {resume_s:.1f} s")


if __name__ == "__main__":
    main()
