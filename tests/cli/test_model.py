"""``model tiny``: sizes and initialisation from the command line, and its usage errors."""

from __future__ import annotations

import json

import pytest

from rtgrasp_robot.cli.main import main


def test_model_tiny_builds_the_sizes_it_is_given(tmp_path) -> None:
    out = tmp_path / "m"
    rc = main(
        [
            "model",
            "tiny",
            "--out",
            str(out),
            "--image-size",
            "60",
            "--patch-size",
            "10",
            "--text-hidden",
            "32",
            "--text-layers",
            "1",
            "--vision-hidden",
            "16",
            "--fan-in-init",
            "--sincos-positions",
            "--templates-corpus",
        ]
    )
    assert rc == 0
    config = json.loads((out / "config.json").read_text())
    assert config["vision_config"]["image_size"] == 60 and config["vision_config"]["patch_size"] == 10
    assert config["text_config"]["hidden_size"] == 32 and config["text_config"]["num_hidden_layers"] == 1


def test_the_templates_corpus_makes_reasoning_shorter(tmp_path) -> None:
    from transformers import AutoTokenizer

    from rtgrasp_robot.dataset.templates import load_templates

    text = load_templates().by_category["mug"][0]
    lengths = []
    for flag in ([], ["--templates-corpus"]):
        out = tmp_path / f"m{len(flag)}"
        assert main(["model", "tiny", "--out", str(out), "--image-size", "40", "--patch-size", "10", "--vocab-size", "800", *flag]) == 0
        lengths.append(len(AutoTokenizer.from_pretrained(out)(text)["input_ids"]))
    assert lengths[1] < lengths[0]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--image-size", "100", "--patch-size", "30"], "not a multiple"),
        (["--text-layers", "0"], "--text-layers: must be a whole number, at least 1"),
        (["--vocab-size", "1"], "--vocab-size must be at least 260"),
        (["--text-hidden", "3"], "--text-hidden must be a multiple of 8"),
        (["--vision-hidden", "3"], "--vision-hidden must be a multiple of 2"),
        (["--seed", "-1"], "--seed: must be a whole number, at least 0"),
        (["--vision-hidden", "30", "--sincos-positions"], "divisible by 4"),
    ],
)
def test_impossible_sizes_exit_2_with_one_line(tmp_path, capsys, args, message) -> None:
    assert main(["model", "tiny", "--out", str(tmp_path / "m"), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert not (tmp_path / "m").exists()
