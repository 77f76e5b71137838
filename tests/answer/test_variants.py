"""The answer variants: each one's format -> parse round trip, its own regex and parser, the variant record."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rtgrasp_robot.answer import (
    ANSWER_FORMATS,
    POSE_LABELS,
    Pose,
    answer_format,
    answer_separator,
    parse_bare_pose,
    read_variant_file,
    write_variant_file,
)
from rtgrasp_robot.errors import AnswerParseError, ConfigError

unit = st.floats(0.0, 1.0)
angle = st.floats(-math.pi / 2, math.pi / 2, exclude_max=True)
REASONING = "The object is a mug. Grasp it by the handle."


def constrained_part(variant: str, answer: str) -> str:
    """What the variant's regex covers: the pose line after reasoning, or the whole answer."""
    return answer.splitlines()[-1] if answer_format(variant).reasoning else answer


@pytest.mark.parametrize("variant", list(ANSWER_FORMATS))
@given(x=unit, y=unit, theta=angle)
def test_every_variant_round_trips_and_matches_its_own_regex(variant: str, x: float, y: float, theta: float) -> None:
    fmt = answer_format(variant)
    text = fmt.format(Pose(x, y, theta), REASONING if fmt.reasoning else "")
    pose = fmt.parse(text)
    assert abs(pose.x - x) <= 5e-4 + 1e-12 and abs(pose.y - y) <= 5e-4 + 1e-12
    assert abs(math.sin(pose.theta_rad - theta)) <= 1.5e-3
    assert re.fullmatch(fmt.regex, constrained_part(variant, text))
    assert fmt.parse(text) == pose


def test_each_variant_writes_what_the_paper_says() -> None:
    pose = Pose(0.512, 0.433, -0.785)
    assert answer_format("no-reasoning-a").format(pose) == "[0.512, 0.433, -0.785]"
    assert answer_format("no-reasoning-b").format(pose) == f"{POSE_LABELS}\nGrasp: [x=0.512, y=0.433, theta=-0.785]"
    assert answer_format("rt").format(pose, REASONING) == f"{REASONING}\nGrasp: [x=0.512, y=0.433, theta=-0.785]"
    for variant in ("no-reasoning-a", "no-reasoning-b"):
        with pytest.raises(ValueError, match="no reasoning"):
            answer_format(variant).format(pose, REASONING)
    with pytest.raises(ValueError, match="rt, rt-located, no-reasoning-a, no-reasoning-b"):
        answer_format("rt-free")


def test_each_variant_has_its_own_regex_and_parser() -> None:
    bare, labelled, prompted = (answer_format(v) for v in ("no-reasoning-a", "rt", "no-reasoning-b"))
    assert len({bare.regex, labelled.regex, prompted.regex}) == 3
    assert not re.fullmatch(bare.regex, "Grasp: [x=0.500, y=0.250, theta=0.300]")
    assert not re.fullmatch(labelled.regex, "[0.500, 0.250, 0.300]")
    assert not re.fullmatch(prompted.regex, "Grasp: [x=0.500, y=0.250, theta=0.300]"), "B's regex holds its labels"
    assert not re.fullmatch(bare.regex, "[1.001, 0.250, 0.300]") and not re.fullmatch(bare.regex, "[0.500, 0.250, 1.571]")
    with pytest.raises(AnswerParseError, match=re.escape("no '[x, y, theta]'")):
        bare.parse("Grasp: [x=0.5, y=0.25, theta=0.3]")
    with pytest.raises(AnswerParseError, match="no 'Grasp"):
        labelled.parse("[0.5, 0.25, 0.3]")


@pytest.mark.parametrize(
    "text",
    ["[0.5, 0.25, 0.3]", "(0.5,0.25,0.3)", "The pose: [0.5; 0.25; 0.3 rad]", "[0.1, 0.1, 0.1] then [0.5, 0.25, 0.3]", "{.5, 2.5e-1, 0.3}"],
)
def test_reasonable_bare_variations_parse(text: str) -> None:
    assert parse_bare_pose(text) == Pose(0.5, 0.25, 0.3)


@pytest.mark.parametrize(
    ("text", "words"), [("[1.5, 0.2, 0.1]", "x=1.5 lies outside"), ("[0.5, 0.2]", "no '[x, y, theta]'"), ("0.5, 0.2, 0.1", "no '[x")]
)
def test_malformed_bare_poses_raise_the_typed_error(text: str, words: str) -> None:
    with pytest.raises(AnswerParseError, match=re.escape(words)):
        parse_bare_pose(text)


def test_the_separator_joins_a_prompt_that_ends_in_a_word() -> None:
    assert answer_separator("USER: <image>\nHi ASSISTANT:") == " "
    assert answer_separator("<|im_start|>assistant\n") == ""


def test_the_variant_record_round_trips_and_is_checked(tmp_path: Path) -> None:
    assert read_variant_file(tmp_path) is None
    write_variant_file(tmp_path, "no-reasoning-b")
    assert read_variant_file(tmp_path) == "no-reasoning-b"
    with pytest.raises(ValueError):
        write_variant_file(tmp_path, "nope")
    path = write_variant_file(tmp_path, "rt")
    path.write_text(json.dumps({"format": "rtgrasp-answer-variant/1", "variant": "nope"}))
    with pytest.raises(ConfigError, match="unknown answer variant 'nope'"):
        read_variant_file(tmp_path)
    path.write_text("{")
    with pytest.raises(ConfigError, match="not valid JSON"):
        read_variant_file(tmp_path)
