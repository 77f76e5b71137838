"""Grasp predictors: one :class:`GraspPredictor` interface, backends chosen by ``predictor.type``."""

from rtgrasp_robot.predictors.predictor import GraspPrediction, GraspPredictor, Observation, PredictorConfig
from rtgrasp_robot.predictors.geometric import config_geometric as _geometric  # noqa: F401
from rtgrasp_robot.predictors.grconvnet import config_grconvnet as _grconvnet  # noqa: F401
from rtgrasp_robot.predictors.rtgrasp import config_rtgrasp as _rtgrasp  # noqa: F401
from rtgrasp_robot.predictors.rtgrasp_server import config_server as _server  # noqa: F401

__all__ = ["GraspPrediction", "GraspPredictor", "Observation", "PredictorConfig"]
