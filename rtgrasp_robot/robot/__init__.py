"""The arm: kinematic model (Pinocchio, example-robot-data) and published joint limits."""

from rtgrasp_robot.robot.limits import FR3_LIMITS, PANDA_LIMITS, JointLimits, limits_for
from rtgrasp_robot.robot.model import RobotModel

__all__ = ["FR3_LIMITS", "PANDA_LIMITS", "JointLimits", "RobotModel", "limits_for"]
