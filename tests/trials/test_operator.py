"""Operator prompts: confirmation, placing, typed answers."""

from __future__ import annotations

from rtgrasp_robot.objects.object_set import TrialSpec, load_objects
from rtgrasp_robot.trials.operator import Operator
from tests.conftest import HOUSEHOLD


def test_the_operator_is_asked_until_they_answer() -> None:
    answers = iter(["maybe", "Y"])
    said: list[str] = []
    operator = Operator(assume_yes=False, ask=lambda prompt: next(answers), say=said.append)
    assert operator.confirm("Lifted?") is True
    assert said == ["please answer y or n"]
    assert Operator(assume_yes=False, ask=lambda p: "", say=said.append).confirm("Lifted?") is False


def test_yes_answers_everything_and_placing_names_the_pose() -> None:
    said: list[str] = []
    operator = Operator(assume_yes=True, ask=lambda p: (_ for _ in ()).throw(AssertionError("asked")), say=said.append)
    assert operator.confirm("Clear?")
    obj = load_objects(HOUSEHOLD).objects[0]
    operator.place(TrialSpec(obj, 2))
    assert f"Place '{obj.name}' at placement 2" in said[-1]


def test_a_typed_answer_goes_through_the_operator_even_with_yes():
    prompts: list[str] = []
    operator = Operator(assume_yes=True, ask=lambda prompt: prompts.append(prompt) or "  2.5 \n", say=lambda text: None)
    assert operator.ask("distance in mm: ") == "2.5"
    assert prompts == ["distance in mm: "]
