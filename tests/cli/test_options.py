"""The options verbs share through argparse parents (``cli/options.py``)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import build_parser
from rtgrasp_robot.cli.options import model_options, predictor_overrides
from rtgrasp_robot.errors import UsageError


def _models(*argv: str) -> argparse.Namespace:
    return argparse.ArgumentParser(parents=[model_options()]).parse_args(list(argv))


@pytest.mark.parametrize(
    ("argv", "default", "predictor"),
    [
        ((), None, None),
        ((), "rtgrasp", "rtgrasp"),
        (("--model", "models/m"), None, "rtgrasp"),
        (("--model-server", "http://127.0.0.1:1"), "rtgrasp", "rtgrasp-server"),
        (("--predictor", "geometric"), "rtgrasp", "geometric"),
    ],
)
def test_the_model_options_choose_the_predictor(argv, default, predictor) -> None:
    assert predictor_overrides(_models(*argv), default)[0] == predictor


def test_the_model_options_become_predictor_overrides() -> None:
    name, flags = predictor_overrides(_models("--model", "models/m", "--adapter", "a"))
    assert name == "rtgrasp"
    assert flags == [f"predictor.model={Path('models/m').resolve()}", f"predictor.adapter={Path('a').resolve()}"]
    assert predictor_overrides(_models("--model-server", "http://h:1", "--model-name", "rt"))[1] == [
        "predictor.url=http://h:1",
        "predictor.model_name=rt",
    ]
    with pytest.raises(UsageError, match="not both"):
        predictor_overrides(_models("--model", "m", "--model-server", "http://h:1"))


@pytest.mark.parametrize(
    "verb",
    [["run"], ["calibrate"], ["calibrate", "check"], ["calibrate", "crop"], ["calibrate", "board", "--out", "b.pdf"]],
)
def test_every_verb_that_builds_a_workcell_takes_the_same_workcell_options(verb: list[str]) -> None:
    args = build_parser().parse_args(
        [*verb, "--config", "w.yaml", "--driver", "mock", "--camera", "sim", "--set", "a=1", "--set", "b=2", "--sim-truth", "--yes"]
    )
    assert (args.config, args.driver, args.camera, args.set, args.sim_truth, args.yes) == (
        Path("w.yaml"),
        "mock",
        "sim",
        ["a=1", "b=2"],
        True,
        True,
    )


@pytest.mark.parametrize(
    "verb",
    [
        ["calibrate"],
        ["calibrate", "solve", "--samples", "s", "--name", "n"],
        ["dataset", "objects", "c", "--out", "m.csv"],
        ["dataset", "sim", "--out", "o"],
        ["dataset", "from-trials", "s", "--out", "o"],
        ["dataset", "templates", "--llm", "http://127.0.0.1:9", "--categories", "mug", "--out", "r.yaml"],
        ["model", "tiny", "--out", "o"],
        ["model", "export", "r", "--out", "o"],
        ["report", "s"],
        ["init", "d"],
        ["eval", "--data", "d", "--split", "image-wise", "--fold", "0"],
        ["reevaluate", "s", "--predictor", "geometric"],
    ],
)
def test_every_verb_that_replaces_outputs_takes_force_and_defaults_to_keeping_them(verb: list[str]) -> None:
    parser = build_parser()
    assert parser.parse_args(verb).force is False
    assert parser.parse_args([*verb, "--force"]).force is True
