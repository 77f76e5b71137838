"""A model folder with a settings file of the wrong shape, or a damaged projector, is refused by
name with a ModelLoadError (issue 28), never a TypeError or SafetensorError from transformers."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from rtgrasp_robot.errors import ModelLoadError
from rtgrasp_robot.llava.loading import PROJECTOR_FILE, load_vlm
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    return build_tiny_vlm(tmp_path_factory.mktemp("tiny") / "model", TinySpec(vision_layers=1, text_layers=1))


@pytest.fixture
def copy(tiny: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(tiny, tmp_path / "model"))


@pytest.mark.parametrize(
    ("content", "words"),
    [
        ("[1, 2, 3]", "processor_config.json is not a settings file (it is a JSON list, not a mapping)"),
        ('"text"', "(it is a JSON str, not a mapping)"),
        ('{"image_processor": 5}', "its 'image_processor' is int, not a mapping"),
        ("\xff garbage", "is not readable JSON"),
        ('{"image_processor": {"crop_size": "x"}}', "ValueError"),
    ],
)
def test_a_processor_config_of_the_wrong_shape_is_a_model_load_error(copy: Path, content: str, words: str) -> None:
    (copy / "processor_config.json").write_text(content)
    with pytest.raises(ModelLoadError, match=words.replace("(", r"\(").replace(")", r"\)")) as caught:
        load_vlm(copy, device="cpu")
    assert caught.value.key == "predictor.model"


@pytest.mark.parametrize(
    "content", [b"", b"\xff" * 64, b"\x10\x00\x00\x00\x00\x00\x00\x00{not json}xxxxxx"], ids=["empty", "garbage", "bad-header"]
)
def test_a_damaged_projector_file_is_a_model_load_error(tiny: Path, tmp_path: Path, content: bytes) -> None:
    run = tmp_path / "run"
    run.mkdir()
    (run / PROJECTOR_FILE).write_bytes(content)
    with pytest.raises(ModelLoadError, match="the projector's weights file is damaged") as caught:
        load_vlm(tiny, run, device="cpu")
    assert caught.value.key == "predictor.adapter"
