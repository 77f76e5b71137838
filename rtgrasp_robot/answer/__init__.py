"""The RT-Grasp answer format, shared by the dataset builder, the trainer and the predictor."""

from rtgrasp_robot.answer.format import (
    INSTRUCTIONS,
    POSE_MARKER,
    POSE_REGEX,
    Pose,
    format_answer,
    format_pose,
    instruction,
    parse_pose,
    split_answer,
)

__all__ = [
    "INSTRUCTIONS",
    "POSE_MARKER",
    "POSE_REGEX",
    "Pose",
    "format_answer",
    "format_pose",
    "instruction",
    "parse_pose",
    "split_answer",
]
