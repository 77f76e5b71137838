"""How precise must a predictor be? The geometric baseline's grasps with seeded noise added.

Runs the 135-trial simulated session once per noise level, with the ``geometric`` predictor's
grasp centre moved by Gaussian noise (``--centre-px``: standard deviation per axis, in crop
pixels) or its angle turned by Gaussian noise (``--theta-rad``), and prints each session's
success rate. A learned predictor's centre error can then be read against it.

    MUJOCO_GL=egl .venv/bin/python benchmarks/grasp_tolerance.py --centre-px 0 5 10 20 --theta-rad 0.3

The noisy predictor is a backend registered here (``noisy-geometric``), built like any other.
"""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.predictors.geometric.config_geometric import GeometricPredictorConfig
from rtgrasp_robot.predictors.predictor import GraspPrediction, GraspPredictor, Observation, PredictorConfig

REPO = Path(__file__).resolve().parents[1]


@PredictorConfig.register("noisy-geometric")
@dataclass(frozen=True, kw_only=True)
class NoisyGeometricConfig(GeometricPredictorConfig):
    """The geometric baseline with seeded Gaussian noise on its answer."""

    centre_px: float = setting(0.0, help="noise on the grasp centre, per axis [crop px]", ge=0.0)
    theta_rad: float = setting(0.0, help="noise on the grasp angle [rad]", ge=0.0)
    noise_seed: int = setting(0, help="seed of the noise")

    def make(self, context):
        """The geometric predictor, wrapped."""
        return NoisyPredictor(super().make(context), self)


class NoisyPredictor(GraspPredictor):
    """Adds noise to another predictor's grasps."""

    name = "noisy-geometric"

    def __init__(self, inner: GraspPredictor, config: NoisyGeometricConfig) -> None:
        self.inner = inner
        self.config = config
        self.needs_depth = getattr(inner, "needs_depth", False)
        self._rng = np.random.default_rng(config.noise_seed)

    def predict(self, observation: Observation) -> GraspPrediction:
        p = self.inner.predict(observation)
        h, w = observation.crop.color_rgb.shape[:2]
        dx, dy = self._rng.normal(0.0, self.config.centre_px, 2)
        theta = (p.theta_rad + self._rng.normal(0.0, self.config.theta_rad) + math.pi / 2) % math.pi - math.pi / 2
        return GraspPrediction(x=float(np.clip(p.x + dx / w, 0, 1)), y=float(np.clip(p.y + dy / h, 0, 1)), theta_rad=theta, text=p.text)


def session_success(sets: list[str]) -> str:
    """Run one session in-process with the given ``--set`` values; returns its success line."""
    from rtgrasp_robot.cli.main import main

    with tempfile.TemporaryDirectory() as logs:
        argv = ["run", "--objects", str(REPO / "household.yaml"), "--predictor", "noisy-geometric", "--yes", "--out", logs]
        for item in sets:
            argv += ["--set", item]
        code = main(argv)
        if code:
            raise SystemExit(f"the session failed with exit code {code}")
        summary = next(Path(logs).glob("*/summary.txt")).read_text()
    return re.search(r"\d+\.\d+% \(\d+/\d+\)", summary).group(0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--centre-px", type=float, nargs="*", default=[0.0, 5.0, 10.0, 20.0])
    parser.add_argument("--theta-rad", type=float, nargs="*", default=[0.3])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--one", nargs=2, type=float, metavar=("CENTRE_PX", "THETA_RAD"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(
            session_success(
                [f"predictor.centre_px={args.one[0]}", f"predictor.theta_rad={args.one[1]}", f"predictor.noise_seed={args.seed}"]
            )
        )
        return
    levels = [(c, 0.0) for c in args.centre_px] + [(0.0, t) for t in args.theta_rad]
    print(f"{'centre noise [px]':>18} {'angle noise [rad]':>18}  success")
    for centre, theta in levels:
        # one process per session: the sessions then share nothing (MuJoCo, the renderer, the rng)
        out = subprocess.run(
            [sys.executable, __file__, "--one", str(centre), str(theta), "--seed", str(args.seed)],
            capture_output=True,
            text=True,
            check=True,
        )
        print(f"{centre:>18.1f} {theta:>18.2f}  {out.stdout.strip().splitlines()[-1]}")


if __name__ == "__main__":
    main()
