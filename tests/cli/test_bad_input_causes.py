"""Issue 28: each cause of a traceback, hang, overwrite or silent acceptance ends in exit code 2 and
one line, with nothing written over, outside the named folder or left half-written."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from rtgrasp_robot.cli.main import build_parser, main
from rtgrasp_robot.cli.numbers import Real, Whole
from rtgrasp_robot.dataset.objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.errors import UsageError
from tests.conftest import HOUSEHOLD

BINARY = b"\xff\xfe\x00\x01\x89PNG binary"


def one_line_error(capsys, *args: str) -> str:
    rc = main(list(args))
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    return err


@pytest.fixture
def cornell(tmp_path: Path) -> tuple[Path, Path]:
    """A two-image Cornell tree and its object map."""
    truth = write_synthetic_cornell(tmp_path / "cornell", objects=1, images_per_object=2)
    write_object_map(tmp_path / "map.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    return tmp_path / "cornell", tmp_path / "map.csv"


def _build(root: Path, object_map: Path, out: Path, *flags: str) -> list[str]:
    return ["dataset", "build", str(root), "--objects", str(object_map), "--out", str(out), "--samples-per-image", "1", *flags]


# --------------------------------------------------------------------------- a user's files


PNG = "01/pcd0101r.png"
PCD = "01/pcd0101.txt"


@pytest.mark.parametrize(
    ("file", "content", "flags", "words"),
    [
        (PNG, b"", ("--workers", "2"), "pcd0101r.png: the Cornell image is empty (0 bytes)"),
        (PNG, b"", ("--workers", "1"), "the Cornell image is empty"),
        (PNG, BINARY, ("--workers", "2"), "the Cornell image cannot be decoded"),
        (PCD, None, ("--workers", "2", "--depth"), "--depth needs pcd0101.txt next to the image"),
        (PCD, b"VERSION .7\nDATA ascii\n1 2 x 0 5\n", ("--workers", "2", "--depth"), "line 3: the point cloud holds text where numbers belong"),
        (PCD, b"DATA ascii\n1 2 3\n", ("--depth",), "the point cloud needs at least 5 numbers a line, got 3"),
        (PCD, BINARY, ("--workers", "2", "--depth"), "is not UTF-8 text"),
        (PCD, b"DATA binary\n" + b"\x00" * 20, ("--depth",), "only ASCII point clouds are read"),
        ("01/pcd0101cpos.txt", BINARY, (), "is not UTF-8 text"),
    ],
    ids=["empty-png-2-workers", "empty-png-1-worker", "garbage-png", "missing-pcd", "text-pcd", "3-column-pcd", "binary-pcd",
         "binary-data-pcd", "binary-cpos"],
)
def test_a_bad_cornell_file_is_one_line_and_leaves_no_dataset(capsys, cornell, tmp_path: Path, file: str, content: bytes | None,
                                                              flags: tuple[str, ...], words: str) -> None:
    root, object_map = cornell
    if content is None:
        (root / file).unlink()
    else:
        (root / file).write_bytes(content)
    err = one_line_error(capsys, *_build(root, object_map, tmp_path / "data", *flags))
    assert words in err
    assert not (tmp_path / "data").exists() and not list(tmp_path.glob(".data*")), "no half-built dataset is left"


@pytest.mark.parametrize(
    ("file", "content", "words"),
    [("z.txt", BINARY, "z.txt: is not UTF-8 text"), (PNG, b"", "the Cornell image is empty"), (PNG, BINARY, "cannot be decoded"),
     ("01/pcd0100cpos.txt", BINARY, "is not UTF-8 text")],
    ids=["binary-z", "empty-png", "garbage-png", "binary-cpos"],
)
def test_dataset_objects_on_a_bad_file_is_one_line(capsys, cornell, tmp_path: Path, file: str, content: bytes, words: str) -> None:
    root, _ = cornell
    (root / file).write_bytes(content)
    err = one_line_error(capsys, "dataset", "objects", str(root), "--out", str(tmp_path / "proposed.csv"))
    assert words in err
    assert not (tmp_path / "proposed.csv").exists()


@pytest.mark.parametrize("option", ["--config", "--objects"])
def test_a_fifo_without_a_writer_is_refused_at_once(capsys, tmp_path: Path, option: str) -> None:
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    args = {"--config": ["--objects", str(HOUSEHOLD), "--config", str(fifo)], "--objects": ["--objects", str(fifo)]}[option]
    err = one_line_error(capsys, "run", *args, "--logs", str(tmp_path / "logs"))
    assert "is a FIFO (named pipe)" in err


# --------------------------------------------------------------------------- workcell values


@pytest.mark.parametrize(
    ("sets", "words"),
    [
        (["camera.type=[sim]"], "camera.type: expected the name of a camera (text), got list"),
        (["driver={type: {a: 1}}"], "driver.type: expected the name of a driver"),
        (["motion.speed_scale=" + "9" * 400], "motion.speed_scale: a 400-digit number is too large"),
        (["grasp.depth_window_px=" + "9" * 400], "grasp.depth_window_px: a 400-digit number is out of range"),
        (["predictor.type=rtgrasp", "predictor.device=bogus"], "predictor.device: 'bogus' is not valid: use auto, cpu, cuda or cuda:N"),
    ],
)
def test_a_workcell_value_of_the_wrong_kind_is_one_line(capsys, tmp_path: Path, sets: list[str], words: str) -> None:
    flags = [f for s in sets for f in ("--set", s)]
    err = one_line_error(capsys, "run", "--objects", str(HOUSEHOLD), *flags, "--logs", str(tmp_path / "logs"))
    assert words in err
    assert not (tmp_path / "logs").exists()


# --------------------------------------------------------------------------- outputs


def test_calibrate_board_replaces_an_existing_file_only_with_force(capsys, tmp_path: Path) -> None:
    board = tmp_path / "board.pdf"
    board.write_bytes(b"a reviewed print\n")
    err = one_line_error(capsys, "calibrate", "board", "--out", str(board))
    assert "exists; pass --force to replace it" in err and board.read_bytes() == b"a reviewed print\n"
    assert main(["calibrate", "board", "--out", str(board), "--force"]) == 0
    assert board.read_bytes().startswith(b"%PDF") and [p.name for p in tmp_path.iterdir()] == ["board.pdf"], "no temporary file is left"


def test_calibrate_board_refuses_a_board_no_printer_takes(capsys, tmp_path: Path) -> None:
    err = one_line_error(capsys, "calibrate", "board", "--out", str(tmp_path / "board.png"), "--set", "handeye.board.squares_x=14",
                         "--set", "handeye.board.squares_y=14", "--set", "handeye.board.square_m=0.3")
    assert "larger than A0" in err and not list(tmp_path.iterdir())


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "a_file"
    path.write_text("keep me\n")
    return path


@pytest.mark.parametrize(
    "args",
    [
        ["calibrate", "board", "--out", "{a_file}/board.pdf"],
        ["dataset", "sim", "--out", "{a_file}/sim"],
        ["dataset", "sim", "--out", "{a_file}"],
        ["dataset", "from-trials", "{tmp}", "--out", "{a_file}/tree"],
        ["dataset", "from-trials", "{tmp}", "--out", "{a_file}"],
    ],
)
def test_an_output_below_a_file_or_a_file_as_a_folder_is_one_line(capsys, tmp_path: Path, a_file: Path, args: list[str]) -> None:
    err = one_line_error(capsys, *[a.format(a_file=a_file, tmp=tmp_path) for a in args])
    assert "is a file" in err and a_file.read_text() == "keep me\n"


def test_calibrate_board_on_a_folder_is_one_line(capsys, tmp_path: Path) -> None:
    (tmp_path / "board.pdf").mkdir()
    assert "is a folder; give the path of a file" in one_line_error(capsys, "calibrate", "board", "--out", str(tmp_path / "board.pdf"))


@pytest.mark.parametrize("link", ["household.yaml", "calibration"])
def test_init_writes_nothing_through_a_link_that_leads_outside(capsys, tmp_path: Path, link: str) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "household.yaml").write_text("precious\n")
    lab = tmp_path / "lab"
    lab.mkdir()
    (lab / link).symlink_to(outside / "household.yaml" if link == "household.yaml" else outside)
    err = one_line_error(capsys, "init", str(lab), "--force")
    assert "leads outside" in err
    assert sorted(p.name for p in outside.iterdir()) == ["household.yaml"] and (outside / "household.yaml").read_text() == "precious\n"


# --------------------------------------------------------------------------- options


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["train", "--epochs", "-7"], "argument --epochs: must be a finite number > 0"),
        (["train", "--lora-r", "0"], "argument --lora-r: must be a whole number >= 1"),
        (["train", "--lora-alpha", "-4"], "argument --lora-alpha: must be a whole number >= 1"),
        (["train", "--save-steps", "0"], "argument --save-steps"),
        (["train", "--max-steps", "0"], "argument --max-steps"),
        (["train", "--lr", "inf"], "argument --lr: must be a finite number > 0, got 'inf'"),
        (["train", "--lr", "nan"], "got 'nan'"),
        (["train", "--seed", "-1"], "argument --seed: must be a whole number >= 0"),
        (["train", "--report-to", "bogus"], "argument --report-to: invalid choice: 'bogus'"),
        (["train", "--fold", "7"], "argument --fold: must be a whole number >= 0 and <= 4"),
        (["experiment", "table1", "--eval-limit", "0"], "argument --eval-limit: must be a whole number >= 1"),
        (["model", "tiny", "--vocab-size", "1"], "--vocab-size must be at least 260"),
        (["model", "tiny", "--text-hidden", "3"], "--text-hidden must be a multiple of 8"),
        (["dataset", "build", "{tmp}", "--zoom", "0.9,inf"], "--zoom needs finite 0 < MIN <= MAX"),
        (["dataset", "build", "{tmp}", "--max-shift-px", "nan"], "argument --max-shift-px: must be a finite number >= 0, got 'nan'"),
        (["dataset", "build", "{tmp}", "--workers", "0"], "argument --workers: must be a whole number >= 1"),
        (["dataset", "build", "{tmp}", "--workers", "-1"], "argument --workers"),
        (["dataset", "sim", "--workers", "0"], "argument --workers"),
    ],
)
def test_a_wrong_option_value_is_one_line(capsys, tmp_path: Path, args: list[str], words: str) -> None:
    required = {"train": ["--data", str(tmp_path), "--base", str(tmp_path), "--out", str(tmp_path / "run")],
                "experiment": ["--data", str(tmp_path), "--base", str(tmp_path), "--out", str(tmp_path / "t1")],
                "model": ["--out", str(tmp_path / "m")], "dataset": ["--out", str(tmp_path / "d"), "--objects", str(tmp_path / "map.csv")]}
    extra = required[args[0]] if args[:2] != ["dataset", "sim"] else ["--out", str(tmp_path / "d")]
    err = one_line_error(capsys, *[a.format(tmp=tmp_path) for a in args], *extra)
    assert words in err
    assert sorted(p.name for p in tmp_path.iterdir()) == [], "nothing was written"


def test_train_resume_with_nothing_to_resume_is_one_line(tmp_path: Path) -> None:
    from rtgrasp_robot.errors import ConfigError
    from rtgrasp_robot.training.checkpoints import resume_checkpoint

    with pytest.raises(ConfigError, match="holds no checkpoint, so there is nothing to resume"):
        resume_checkpoint(tmp_path)
    (tmp_path / "checkpoint-2").mkdir()
    (tmp_path / "checkpoint-2" / "model.safetensors").write_bytes(b"half")
    with pytest.raises(ConfigError, match=r"only incomplete checkpoints \(checkpoint-2\)"):
        resume_checkpoint(tmp_path)


# --------------------------------------------------------------------------- every numeric option


def _numeric_options() -> list[tuple[tuple[str, ...], argparse.Action]]:
    """Every option of every verb that takes a number, with the verb's words."""
    found = []

    def walk(parser: argparse.ArgumentParser, words: tuple[str, ...]) -> None:
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, words + (name,))
            elif action.type in (int, float) or isinstance(action.type, (Whole, Real)):
                found.append((words, action))

    walk(build_parser(), ())
    return found


NUMERIC = _numeric_options()


def test_every_numeric_option_declares_its_range() -> None:
    assert len(NUMERIC) > 30
    plain = [f"{' '.join(w)} {a.option_strings}" for w, a in NUMERIC if a.type in (int, float)]
    assert not plain, f"options that take any number: {plain}"


def _wrong_values(kind: Whole | Real) -> st.SearchStrategy[str]:
    low = kind.ge if kind.ge is not None else getattr(kind, "gt", None)
    below = [] if low is None else [st.floats(max_value=low, exclude_max=kind.ge is not None, allow_nan=False, allow_infinity=False).map(repr)]
    above = [] if kind.le is None else [st.floats(min_value=kind.le, exclude_min=True, allow_nan=False, allow_infinity=False).map(repr)]
    text = st.text(alphabet="abcxyz ,;:[]{}", min_size=1, max_size=8)
    specials = st.sampled_from(["nan", "inf", "-inf", "1e999", "", "0x10"])
    fractional = [st.floats(allow_nan=False, allow_infinity=False).filter(lambda v: v != int(v)).map(repr)] if isinstance(kind, Whole) else []
    return st.one_of(text, specials, *below, *above, *fractional)


@given(data=st.data())
def test_any_wrong_value_of_any_numeric_option_is_refused_naming_it(data) -> None:
    words, action = data.draw(st.sampled_from(NUMERIC))
    value = data.draw(_wrong_values(action.type))
    option = action.option_strings[0] if action.option_strings else None
    args = [*words, f"{option}={value}"] if option else [*words, value]
    with pytest.raises(UsageError) as caught:
        build_parser().parse_args(args)
    assert (option or action.dest) in str(caught.value) and "\n" not in str(caught.value)
