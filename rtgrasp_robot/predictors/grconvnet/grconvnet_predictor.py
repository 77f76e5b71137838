"""GR-ConvNet as a :class:`GraspPredictor`: the RGB-D crop in, the quality map's peak out."""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rtgrasp_robot.answer import Pose, format_answer
from rtgrasp_robot.errors import NoGraspError, PredictionError
from rtgrasp_robot.predictors.grconvnet.config_grconvnet import GrConvNetPredictorConfig
from rtgrasp_robot.predictors.grconvnet.maps import Peak, decode_peak, network_input
from rtgrasp_robot.predictors.predictor import GraspPrediction, GraspPredictor, Observation

if TYPE_CHECKING:
    from rtgrasp_robot.predictors.grconvnet.model import GrConvNet


class BadCropError(PredictionError):
    """The crop is not what the network takes."""

    code = "bad_input"


class GrConvNetPredictor(GraspPredictor):
    """Predicts the grasp at the peak of GR-ConvNet's quality map.

    Args:
        config: Settings.
        weights_path: A run folder or weights file to load.
        network: An already built network instead (training validates with it).
    """

    name = "grconvnet"
    reads_depth_image = True  # eval gives it the dataset's depth crops

    def __init__(self, config: GrConvNetPredictorConfig, *, weights_path: Path | None = None, network: GrConvNet | None = None) -> None:
        from rtgrasp_robot.predictors.grconvnet.model import choose_device, load_weights

        self.config = config
        if network is None:
            if weights_path is None:
                raise ValueError("give weights_path or network")
            network = load_weights(weights_path, choose_device(config.device))
        self.network = network

    def predict(self, observation: Observation) -> GraspPrediction:
        """Predict a grasp from the colour and depth crop.

        Raises:
            BadCropError: The crop is not square, or its depth is not aligned to its colour.
            NoGraspError: The quality map nowhere reaches ``min_quality``.
        """
        import torch

        crop = observation.crop
        h, w = crop.depth_m.shape
        if h != w or crop.color_rgb.shape != (h, w, 3) or crop.color_rgb.dtype != np.uint8:
            raise BadCropError(
                f"GR-ConvNet takes a square RGB uint8 crop with depth of the same size, got colour {crop.color_rgb.shape} "
                f"{crop.color_rgb.dtype} and depth {crop.depth_m.shape}: set camera.crop to a square, e.g. the paper's 400x400"
            )
        start = time.perf_counter()
        size = self.network.architecture.input_px
        image = torch.from_numpy(network_input(crop.color_rgb, crop.depth_m, size))[None]
        parameter = next(self.network.parameters())
        with torch.no_grad():
            maps = self.network(image.to(parameter.device, parameter.dtype))[0].float().cpu().numpy()
        network_s = time.perf_counter() - start
        peak = decode_peak(maps, w)
        if peak.quality < self.config.min_quality:
            raise NoGraspError(f"the quality map peaks at {peak.quality:.2f}, below predictor.min_quality {self.config.min_quality:.2f}")
        pose = Pose(peak.u_px / w, peak.v_px / h, peak.theta_rad)
        text = format_answer(_reasoning(peak), pose)
        timings = {"network": network_s, "decode": time.perf_counter() - start - network_s}
        return GraspPrediction(x=pose.x, y=pose.y, theta_rad=pose.theta_rad, text=text, timings_s=timings, width_px=peak.width_px)


def _reasoning(peak: Peak) -> str:
    """What the network predicted besides the pose: its quality and opening width.

    The width stays in crop pixels: ``eval`` runs on datasets whose crops have no calibrated
    camera, so a width in metres would be made up there.
    """
    return f"GR-ConvNet: the quality map peaks at {peak.quality:.2f}; predicted opening width {peak.width_px:.0f} px of the crop."
