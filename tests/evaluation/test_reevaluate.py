"""``rtgrasp-robot reevaluate`` on short sessions: the same predictor matches itself, a model runs, report reads it."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.llava.tiny import build_tiny_vlm


def rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_the_predictor_that_ran_a_session_matches_its_own_grasps(trial_sessions, tmp_path: Path, capsys) -> None:
    scissors, _ = trial_sessions
    out = tmp_path / "geometric"
    assert main(["reevaluate", str(scissors), "--predictor", "geometric", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    line = next(x for x in text.splitlines() if x.startswith("scissors"))
    assert line.split()[1:] == ["100.0%", "(2/2)", "100.0%", "(1/1)", "0"]
    table = list(csv.DictReader((out / "reevaluation.csv").open()))
    assert [(r["object"], r["lifted"], r["lifted_matched"], r["failed"], r["failed_matched"]) for r in table] == [
        ("scissors", "2", "2", "1", "1"),
        ("all objects", "2", "2", "1", "1"),
    ]
    assert table[0]["session"] == str(scissors.resolve()) and table[0]["predictor"] == "geometric"
    predicted = rows(out / "predictions.jsonl")
    assert [(r["trial"], r["label"], r["matched"]) for r in predicted] == [
        ("scissors-1", "negative", True),
        ("scissors-2", "positive", True),
        ("scissors-3", "positive", True),
    ]

    assert main(["report", str(scissors), "--reevaluation", str(out), "--out", str(tmp_path / "report")]) == 0
    text = capsys.readouterr().out
    assert next(x for x in text.splitlines() if x.startswith("scissors")).split()[1:] == ["2/3", "2/2"]
    assert "geometric offline" in text and "100.00% (2/2)" in text and "not among the compared sessions" not in text
    header, first = list(csv.reader((tmp_path / "report" / "report.csv").open()))[:2]
    assert header[-2:] == ["geometric offline matches lifted", "geometric offline lifted"] and first[-2:] == ["2", "2"]


def test_a_model_runs_on_the_logged_crops(trial_sessions, tmp_path: Path, capsys, monkeypatch) -> None:
    scissors, _ = trial_sessions
    model = build_tiny_vlm(tmp_path / "tiny")
    monkeypatch.chdir(tmp_path)  # the outputs go under the current folder, never into the session (an input)
    assert (
        main(
            [
                "reevaluate",
                str(scissors),
                "--model",
                str(model),
                "--set",
                "predictor.max_reasoning_tokens=4",
                "--set",
                "predictor.max_pose_tokens=8",
            ]
        )
        == 0
    )
    assert "rtgrasp tiny max_reasoning_tokens=4 max_pose_tokens=8 on the logged crops" in capsys.readouterr().out
    assert not (scissors / "reevaluations").exists()
    predicted = rows(
        tmp_path / "reevaluations" / scissors.name / "rtgrasp-tiny-max_reasoning_tokens-4-max_pose_tokens-8" / "predictions.jsonl"
    )
    assert len(predicted) == 3 and all(isinstance(r["matched"], bool) and "Grasp: [x=" in r["text"] for r in predicted)
    assert (
        main(
            [
                "reevaluate",
                str(scissors),
                "--model",
                str(model),
                "--set",
                "predictor.max_reasoning_tokens=4",
                "--set",
                "predictor.max_pose_tokens=8",
            ]
        )
        == 2
    )
    assert "exists; pass --force" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["{tmp}", "--predictor", "geometric"], "is not a session folder (no session.json)"),
        (["{mug}", "--predictor", "geometric"], "finished no trial whose executed grasp can be judged"),
        (["{scissors}", "--predictor", "nope"], "unknown predictor 'nope'; choose one of"),
        (["{scissors}", "--predictor", "geometric", "--model", "{tmp}"], "argument --model: not allowed with argument --predictor"),
        (["{scissors}", "--predictor", "geometric", "--adapter", "{tmp}"], "--adapter is a LoRA adapter of --model"),
        (["{scissors}", "--predictor", "geometric", "--set", "motion.speed_scale=0.5"], "overrides predictor settings only"),
    ],
)
def test_bad_input_exits_2_with_one_line(trial_sessions, tmp_path: Path, capsys, args: list[str], words: str) -> None:
    names = {"tmp": str(tmp_path), "scissors": str(trial_sessions[0]), "mug": str(trial_sessions[1])}
    assert main(["reevaluate", *(a.format(**names) for a in args), "--out", str(tmp_path / "out")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1 and words in captured.err and "Traceback" not in captured.err
    assert not (tmp_path / "out").exists()
