"""The scripted operator (``run --operator-script``): its file, its answers, its refusals."""

from __future__ import annotations

from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.trials.listing import all_trials
from rtgrasp_robot.trials.operator import ACCEPT, SKIP
from rtgrasp_robot.trials.operator_script import ScriptedOperator, load_operator_script
from tests.conftest import HOUSEHOLD

TRIALS = all_trials(load_objects(HOUSEHOLD))
BY_ID = {t.trial_id: t for t in TRIALS}


def script(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "operator.yaml"
    path.write_text(text)
    return path


def test_a_trial_entry_wins_over_its_objects_and_the_answers_come_in_order(tmp_path: Path) -> None:
    path = script(
        tmp_path,
        """
confirm: false
trials:
  - object: red_mug
    refinements: [grasp the handle instead]
  - trial: red_mug-2
    instruction: Pick up the mug.
    refinements: [grasp the handle instead, rotate the grasp by 90 degrees]
    then: skip
""",
    )
    said: list[str] = []
    operator = ScriptedOperator(load_operator_script(path, TRIALS), say=said.append)
    first, second, other = BY_ID["red_mug-1"], BY_ID["red_mug-2"], BY_ID["blue_cup-1"]
    assert operator.instruction(first) == first.instruction
    assert [operator.review(first, "answer") for _ in range(3)] == ["grasp the handle instead", ACCEPT, ACCEPT]
    assert operator.instruction(second) == "Pick up the mug."
    answers = [operator.review(second, "answer") for _ in range(3)]
    assert answers == ["grasp the handle instead", "rotate the grasp by 90 degrees", SKIP]
    assert operator.instruction(other) == other.instruction and operator.review(other, "answer") == ACCEPT
    assert operator.confirm("Is the workspace clear?") is False
    assert "refinement (--operator-script): grasp the handle instead" in said
    operator.instruction(first)
    assert operator.review(first, "answer") == "grasp the handle instead", "a trial run again starts its refinements over"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("trials:\n  - trial: red_mug-9\n", r"operator.yaml: trials\[0\].trial: no trial 'red_mug-9'"),
        ("trials:\n  - object: teapot\n", r"trials\[0\].object: no object 'teapot' in the object file; it has: .*red_mug"),
        ("trials:\n  - trial: red_mug-1\n    object: red_mug\n", r"trials\[0\]: give exactly one of 'trial'"),
        ("trials:\n  - object: red_mug\n    then: later\n", r"trials\[0\].then"),
        ("trials:\n  - object: red_mug\n    refinements: ['  ']\n", r"trials\[0\].refinements\[0\]: .* a non-empty text"),
        ("trials:\n  - object: red_mug\n  - object: red_mug\n", r"object 'red_mug' has two entries"),
        ("confirm: true\nanswers: []\n", r"answers: unknown key; valid keys here are: confirm, trials"),
        ("trials: [\n", r"is not valid YAML"),
    ],
)
def test_a_bad_script_is_refused_naming_the_key(tmp_path: Path, text: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_operator_script(script(tmp_path, text), TRIALS)


def test_run_refuses_a_bad_script_with_one_line_before_any_session(tmp_path: Path, capsys) -> None:
    path = script(tmp_path, "trials:\n  - trial: teapot-1\n")
    logs = tmp_path / "logs"
    assert main(["run", "--predictor", "geometric", "--objects", str(HOUSEHOLD), "--operator-script", str(path), "--out", str(logs)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "trials[0].trial: no trial 'teapot-1'" in err[0]
    assert not logs.exists() or not any(logs.iterdir())
    assert (
        main(["run", "--predictor", "geometric", "--objects", str(HOUSEHOLD), "--operator-script", str(path), "--yes", "--out", str(logs)])
        == 2
    )
    assert "leave out --yes and --interactive" in capsys.readouterr().err
