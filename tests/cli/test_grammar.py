"""One grammar for every verb: every option has help, help renders as written, ``--out`` names the
output folder (old spellings are aliases with a note), outputs never land inside an input, and one
default predictor serves ``run``, ``eval`` and ``reevaluate``."""

from __future__ import annotations

import argparse
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import build_parser, main
from rtgrasp_robot.config.shipped_models import DEFAULT_MODEL_ID
from rtgrasp_robot.llava.tiny import build_tiny_vlm
from rtgrasp_robot.workcell.schema import DEFAULT_PREDICTOR, WorkcellConfig
from tests.conftest import one_line_error
from tests.dataset.test_build import built, cornell, object_map  # noqa: F401  (fixtures)


def parsers(
    parser: argparse.ArgumentParser, path: tuple[str, ...] = ("rtgrasp-robot",)
) -> Iterator[tuple[str, argparse.ArgumentParser, argparse.Action | None]]:
    """Every parser of the tree, with the subparsers' action that holds it (for its help line)."""
    yield " ".join(path), parser, None
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help for choice in action._choices_actions}
            for name, sub in action.choices.items():
                for found in parsers(sub, (*path, name)):
                    yield found if found[2] is not None or found[1] is not sub else (found[0], sub, helps.get(name))


def test_every_option_positional_and_verb_has_help() -> None:
    missing = []
    for where, parser, verb_help in parsers(build_parser()):
        if where != "rtgrasp-robot" and not verb_help:
            missing.append(f"{where} (the verb itself)")
        for action in parser._actions:
            if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
                continue
            if not action.help or action.help == argparse.SUPPRESS:
                missing.append(f"{where} {'/'.join(action.option_strings) or action.dest}")
    assert not missing, "options without help text: " + ", ".join(missing)


def test_help_renders_as_written_without_a_literal_double_percent() -> None:
    for where, parser, _ in parsers(build_parser()):
        text = parser.format_help()  # raises where a %-placeholder is wrong
        assert "%%" not in text, f"{where} --help shows a literal %%"
        assert "%(" not in text, where


def test_report_help_says_95_percent(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["report", "--help"])
    assert "95% Wilson" in capsys.readouterr().out


def test_run_out_names_the_folder_and_logs_is_its_old_name_with_a_note(capsys) -> None:
    parser = build_parser()
    assert parser.parse_args(["run", "--out", "o"]).out == Path("o")
    assert capsys.readouterr().err == ""
    assert parser.parse_args(["run", "--logs", "l"]).out == Path("l")
    note = capsys.readouterr().err
    assert note == "note: --logs is now --out (same meaning); --logs goes in the next release\n"
    assert parser.parse_args(["run"]).out == Path("logs")


def test_the_object_map_of_dataset_build_is_named_apart_from_the_object_file(capsys) -> None:
    parser = build_parser()
    assert parser.parse_args(["dataset", "build", "c", "--out", "d", "--object-map", "m.csv"]).object_map == Path("m.csv")
    assert capsys.readouterr().err == ""
    assert parser.parse_args(["dataset", "build", "c", "--out", "d", "--objects", "m.csv"]).object_map == Path("m.csv")
    assert "note: --objects is now --object-map" in capsys.readouterr().err
    assert "--object-map" in one_line_error(capsys, "dataset", "build", "c", "--out", "d")


def test_one_default_predictor_for_run_eval_and_reevaluate(capsys) -> None:
    assert WorkcellConfig().predictor.type == DEFAULT_PREDICTOR  # run: the workcell's default
    for verb in (["eval"], ["reevaluate"]):
        with pytest.raises(SystemExit):
            main([*verb, "--help"])
        assert f"default: {DEFAULT_PREDICTOR}" in " ".join(capsys.readouterr().out.split())


def test_reevaluate_without_a_predictor_runs_the_default_one_into_the_current_folder(
    trial_sessions, tmp_path: Path, capsys, monkeypatch
) -> None:
    scissors, _ = trial_sessions
    monkeypatch.chdir(tmp_path)
    assert main(["reevaluate", str(scissors)]) == 0
    assert f"{DEFAULT_PREDICTOR} {DEFAULT_MODEL_ID} on the logged crops" in capsys.readouterr().out, "the label names the default model"
    assert (tmp_path / "reevaluations" / scissors.name / f"{DEFAULT_PREDICTOR}-{DEFAULT_MODEL_ID}" / "reevaluation.csv").is_file()
    assert not (scissors / "reevaluations").exists()


def test_two_models_evaluated_on_one_dataset_write_apart_and_never_into_it(built: Path, tmp_path: Path, capsys, monkeypatch) -> None:  # noqa: F811 - the fixture imported above
    first = build_tiny_vlm(tmp_path / "models" / "tiny-a")
    second = tmp_path / "models" / "tiny-b"
    shutil.copytree(first, second)
    monkeypatch.chdir(tmp_path)
    before = sorted(p.relative_to(built) for p in built.rglob("*"))
    for model in (first, second):
        assert (
            main(
                [
                    "eval",
                    "--data",
                    str(built),
                    "--split",
                    "object-wise",
                    "--fold",
                    "0",
                    "--model",
                    str(model),
                    "--limit",
                    "1",
                    "--sets",
                    "original",
                    "--decodings",
                    "constrained",
                    "--set",
                    "predictor.max_reasoning_tokens=2",
                ]
            )
            == 0
        ), capsys.readouterr().err
    for name in ("tiny-a", "tiny-b"):
        written = tmp_path / "evaluations" / f"rtgrasp-{name}" / built.name / "rtgrasp-object-wise-fold0-original-constrained.jsonl"
        assert written.is_file(), sorted(tmp_path.rglob("*.jsonl"))
    assert sorted(p.relative_to(built) for p in built.rglob("*")) == before
