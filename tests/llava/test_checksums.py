"""A model folder's checksums, and the loader refusing incomplete or damaged weights."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from rtgrasp_robot.errors import ModelLoadError
from rtgrasp_robot.llava.checksums import CHECKSUMS_FILE, verify_checksums, write_checksums
from rtgrasp_robot.llava.loading import load_vlm
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory) -> Path:
    folder = build_tiny_vlm(tmp_path_factory.mktemp("ck") / "m", TinySpec(image_size_px=80, patch_size_px=10))
    write_checksums(folder)
    return folder


def _copy(model_dir: Path, tmp_path: Path) -> Path:
    return Path(shutil.copytree(model_dir, tmp_path / "copy"))


def test_checksums_list_every_file_and_pass_when_intact(model_dir) -> None:
    listed = (model_dir / CHECKSUMS_FILE).read_text().split("\n")
    names = {line.split("  ", 1)[1] for line in listed if line}
    assert "model.safetensors" in names and "config.json" in names and CHECKSUMS_FILE not in names
    assert verify_checksums(model_dir) == len(names)
    assert load_vlm(model_dir).model is not None


def test_a_folder_without_checksums_is_not_checked(tmp_path, model_dir) -> None:
    copy = _copy(model_dir, tmp_path)
    (copy / CHECKSUMS_FILE).unlink()
    assert verify_checksums(copy) == 0


@pytest.mark.parametrize("damage", ["missing", "flipped"])
def test_a_missing_or_damaged_weights_file_is_named(tmp_path, model_dir, damage) -> None:
    copy = _copy(model_dir, tmp_path)
    weights = copy / "model.safetensors"
    if damage == "missing":
        weights.unlink()
    else:
        data = bytearray(weights.read_bytes())
        data[len(data) // 2] ^= 0xFF
        weights.write_bytes(bytes(data))
    with pytest.raises(ModelLoadError, match="model.safetensors") as err:
        load_vlm(copy)
    assert ("missing" if damage == "missing" else "differs") in str(err.value)


def test_weights_that_lack_a_parameter_are_refused_without_checksums(tmp_path, model_dir) -> None:
    from safetensors.torch import load_file, save_file

    copy = _copy(model_dir, tmp_path)
    (copy / CHECKSUMS_FILE).unlink()
    weights = copy / "model.safetensors"
    tensors = load_file(str(weights))
    dropped = min(tensors)
    del tensors[dropped]
    save_file(tensors, str(weights), metadata={"format": "pt"})
    with pytest.raises(ModelLoadError, match="start them at random"):
        load_vlm(copy)


def test_truncated_weights_without_checksums_are_refused(tmp_path, model_dir) -> None:
    copy = _copy(model_dir, tmp_path)
    (copy / CHECKSUMS_FILE).unlink()
    weights = copy / "model.safetensors"
    weights.write_bytes(weights.read_bytes()[:5000])
    with pytest.raises(ModelLoadError, match="damaged"):
        load_vlm(copy)


def test_a_malformed_checksums_line_is_named(tmp_path, model_dir) -> None:
    copy = _copy(model_dir, tmp_path)
    (copy / CHECKSUMS_FILE).write_text("not a checksum line\n")
    with pytest.raises(ModelLoadError, match="line 1"):
        verify_checksums(copy)
