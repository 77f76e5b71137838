"""Grasp predictors: one :class:`GraspPredictor` interface, backends chosen by ``predictor.type``
(registered in :mod:`rtgrasp_robot.workcell.backends`)."""

from rtgrasp_robot.predictors.predictor import GraspPrediction, GraspPredictor, Observation, PredictorConfig

__all__ = ["GraspPrediction", "GraspPredictor", "Observation", "PredictorConfig"]
