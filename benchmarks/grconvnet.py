"""GR-ConvNet's cost: one prediction through the predictor (crop to grasp) and one training step.

Run: ``OMP_NUM_THREADS=1 python benchmarks/grconvnet.py [--input-px 224 --channels 32 --batch 8]``
(random weights; the cost does not depend on them).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rtgrasp_robot.evaluation.evaluate import NOMINAL_INTRINSICS
from rtgrasp_robot.predictors.grconvnet.config_grconvnet import GrConvNetPredictorConfig
from rtgrasp_robot.predictors.grconvnet.grconvnet_predictor import GrConvNetPredictor
from rtgrasp_robot.predictors.grconvnet.model import Architecture, GrConvNet, parameter_count
from rtgrasp_robot.predictors.predictor import Observation
from rtgrasp_robot.rgbd import CropView
from rtgrasp_robot.training.grconvnet import map_loss


def main() -> None:
    import torch

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--input-px", type=int, default=224)
    parser.add_argument("--channels", type=int, default=32)
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=10)
    args = parser.parse_args()
    torch.manual_seed(0)
    network = GrConvNet(Architecture(input_px=args.input_px, channels=args.channels))
    with torch.no_grad():
        network.heads.bias[0] += 2.0  # random weights: lift the quality map so that every crop gives a grasp
    rng = np.random.default_rng(0)
    crop = CropView(
        rng.integers(0, 255, (400, 400, 3), dtype=np.uint8), rng.uniform(0.7, 0.8, (400, 400)).astype(np.float32), NOMINAL_INTRINSICS, 0, 0
    )
    predictor = GrConvNetPredictor(GrConvNetPredictorConfig(weights="<in memory>", min_quality=0.0), network=network.eval())
    predictor.predict(Observation(crop, ""))  # warm-up
    predict_s = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        predictor.predict(Observation(crop, ""))
        predict_s.append(time.perf_counter() - start)
    network.train()
    optimizer = torch.optim.Adam(network.parameters(), lr=1e-3)
    image = torch.randn(args.batch, 4, args.input_px, args.input_px)
    target = torch.rand(args.batch, 4, args.input_px, args.input_px)
    step_s = []
    for _ in range(max(2, args.repeats // 3) + 1):
        start = time.perf_counter()
        loss = map_loss(network(image), target)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        step_s.append(time.perf_counter() - start)
    step = statistics.median(step_s[1:])
    print(
        f"GR-ConvNet {args.input_px} px, {args.channels} channels: {parameter_count(network):,} parameters; torch threads {torch.get_num_threads()}"
    )
    print(f"predict (400x400 crop to grasp): median {1000 * statistics.median(predict_s):.0f} ms over {args.repeats}")
    print(f"training step (batch {args.batch}): median {step:.2f} s, {args.batch / step:.1f} samples/s")


if __name__ == "__main__":
    main()
