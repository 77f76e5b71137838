"""Training throughput (samples/s) and peak memory of the tiny model on CPU, for both strategies.

.venv/bin/python benchmarks/train_throughput.py [--steps 30]
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
from pathlib import Path

from rtgrasp_robot.dataset.build import BuildSettings, build_dataset
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.llava.tiny import build_tiny_vlm
from rtgrasp_robot.training.train import TrainSettings, train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--batch", type=int, default=8)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        truth = write_synthetic_cornell(root / "cornell", objects=10, images_per_object=3)
        write_object_map(root / "map.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
        build_dataset(root / "cornell", root / "data", root / "map.csv", BuildSettings(samples_per_image=8, workers=2), progress=False)
        build_tiny_vlm(root / "tiny")
        for strategy in ("pretrain", "lora"):
            start = time.perf_counter()
            card = train(
                TrainSettings(
                    data=str(root / "data"),
                    base=str(root / "tiny"),
                    out=str(root / strategy),
                    strategy=strategy,
                    max_steps=args.steps,
                    batch_size=args.batch,
                    per_device_batch=args.batch,
                    save_steps=10_000,
                    validate_every=0,
                    validation_samples=2,
                )
            )
            elapsed = time.perf_counter() - start
            peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
            print(
                f"{strategy}: {card['steps']} steps x {args.batch} samples in {elapsed:.1f} s = {card['steps'] * args.batch / elapsed:.1f} samples/s "
                f"(including model load and saving); peak resident memory so far {peak_mib:.0f} MiB"
            )


if __name__ == "__main__":
    main()
