"""The answer format: format -> parse round trips, tolerated variations, typed errors."""

from __future__ import annotations

import math
import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rtgrasp_robot.answer import INSTRUCTIONS, POSE_REGEX, Pose, format_answer, format_pose, parse_pose
from rtgrasp_robot.errors import AnswerParseError

unit = st.floats(0.0, 1.0)
angle = st.floats(-math.pi / 2, math.pi / 2, exclude_max=True)


@given(unit, unit, angle, st.text(alphabet=st.characters(blacklist_characters="[]{}()=:", blacklist_categories=("Cs",)), max_size=80))
def test_format_then_parse_is_the_identity_within_the_printed_precision(x: float, y: float, theta: float, reasoning: str) -> None:
    text = format_answer(reasoning.replace("Grasp", "grip"), Pose(x, y, theta))
    pose = parse_pose(text)
    assert abs(pose.x - x) <= 5e-4 + 1e-12 and abs(pose.y - y) <= 5e-4 + 1e-12
    assert abs(math.sin(pose.theta_rad - theta)) <= 1.5e-3
    assert re.fullmatch(POSE_REGEX, text.splitlines()[-1])


@given(unit, unit, st.floats(-20.0, 20.0))
def test_any_angle_folds_into_range_on_the_same_line(x: float, y: float, theta: float) -> None:
    pose = parse_pose(f"Grasp: [x={x}, y={y}, theta={theta}]")
    assert -math.pi / 2 <= pose.theta_rad < math.pi / 2
    assert abs(math.sin(pose.theta_rad - theta)) < 1e-9


@pytest.mark.parametrize(
    "text",
    [
        "Grasp: [x=0.5, y=0.25, theta=0.3]",
        "grasp:[x = 0.5 , y = 0.25 , theta = 0.3]",
        "The mug... Grasp pose: (x: 0.5, y: 0.25, θ: 0.3)",
        "Grasp {x=0.5; y=0.25; theta=0.3 rad}",
        "Grasp: [x=0.1, y=0.1, theta=0.1]\nGrasp: [x=0.5, y=0.25, theta=0.3]",
        "GRASP: X=.5, Y=2.5e-1, THETA=0.3",
    ],
)
def test_reasonable_variations_parse(text: str) -> None:
    assert parse_pose(text) == Pose(0.5, 0.25, 0.3)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("The object is a cup.", "no 'Grasp"),
        ("Grasp: [x=0.5, y=0.25]", "no 'Grasp"),
        ("Grasp: [x=1.5, y=0.25, theta=0.1]", "x=1.5 lies outside"),
        ("Grasp: [x=0.5, y=-0.1, theta=0.1]", "y=-0.1 lies outside"),
        ("Grasp: [x=nan, y=0.2, theta=0.1]", "no 'Grasp"),
    ],
)
def test_malformed_answers_raise_the_typed_error(text: str, words: str) -> None:
    with pytest.raises(AnswerParseError, match=re.escape(words)):
        parse_pose(text)


def test_the_canonical_pose_text_and_the_constraint_regex_agree() -> None:
    assert format_pose(Pose(0.5, 0.25, -math.pi / 2)) == "Grasp: [x=0.500, y=0.250, theta=-1.570]"
    assert re.fullmatch(POSE_REGEX, "Grasp: [x=1.000, y=0.000, theta=1.570]")
    assert not re.fullmatch(POSE_REGEX, "Grasp: [x=1.001, y=0.000, theta=0.0]")
    assert not re.fullmatch(POSE_REGEX, "Grasp: [x=0.500, y=0.500, theta=1.571]")
    with pytest.raises(ValueError):
        format_pose(Pose(1.2, 0.5, 0.0))
    assert len(INSTRUCTIONS) >= 10
