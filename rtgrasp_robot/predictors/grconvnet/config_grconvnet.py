"""Config of the ``grconvnet`` predictor."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.predictors.predictor import PredictorConfig

_DEVICE = re.compile(r"^(auto|cpu|cuda(:\d+)?)$")

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.predictors.grconvnet.grconvnet_predictor import GrConvNetPredictor


@PredictorConfig.register("grconvnet")
@dataclass(frozen=True, kw_only=True)
class GrConvNetPredictorConfig(PredictorConfig):
    """GR-ConvNet (Kumra et al. 2020) on the RGB-D crop: the shipped sim-trained weights, or a run folder's."""

    weights: str = setting(
        "",
        help="a run folder of `train --arch grconvnet` (or its grconvnet.safetensors); empty: the shipped weights, trained on the workcell-rendered set",
        path=True,
    )
    device: str = setting(
        "auto",
        help="auto (CUDA when there is one), cpu or cuda[:N]",
        pattern=lambda text: bool(_DEVICE.match(text)),
        pattern_help="use auto, cpu, cuda or cuda:N",
    )
    min_quality: float = setting(0.2, help="the filtered quality map must peak at least this high, else no grasp", ge=0.0, le=1.0)

    def make(self, context: BuildContext) -> GrConvNetPredictor:
        """Load the weights: ``weights`` when it is set, else the shipped ones."""
        from rtgrasp_robot.predictors.grconvnet.grconvnet_predictor import GrConvNetPredictor
        from rtgrasp_robot.predictors.grconvnet.shipped import shipped_weights

        path = context.resolve(self.weights) if self.weights else shipped_weights()
        return GrConvNetPredictor(self, weights_path=path)
