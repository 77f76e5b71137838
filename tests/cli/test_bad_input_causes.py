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
from rtgrasp_robot.dataset.cornell_objects import ObjectEntry, write_object_map
from rtgrasp_robot.dataset.synthetic import write_synthetic_cornell
from rtgrasp_robot.errors import UsageError
from tests.conftest import HOUSEHOLD, one_line_error

BINARY = b"\xff\xfe\x00\x01\x89PNG binary"


@pytest.fixture
def cornell(tmp_path: Path) -> tuple[Path, Path]:
    """A two-image Cornell tree and its object map."""
    truth = write_synthetic_cornell(tmp_path / "cornell", objects=1, images_per_object=2)
    write_object_map(tmp_path / "map.csv", {t.image_id: ObjectEntry(str(t.object_id), t.category) for t in truth})
    return tmp_path / "cornell", tmp_path / "map.csv"


def _build(root: Path, object_map: Path, out: Path, *flags: str) -> list[str]:
    return ["dataset", "build", str(root), "--object-map", str(object_map), "--out", str(out), "--samples-per-image", "1", *flags]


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
        (
            PCD,
            b"VERSION .7\nDATA ascii\n1 2 x 0 5\n",
            ("--workers", "2", "--depth"),
            "line 3: the point cloud holds text where numbers belong",
        ),
        (PCD, b"DATA ascii\n1 2 3\n", ("--depth",), "the point cloud needs at least 5 numbers a line, got 3"),
        (PCD, BINARY, ("--workers", "2", "--depth"), "is not UTF-8 text"),
        (PCD, b"DATA binary\n" + b"\x00" * 20, ("--depth",), "only ASCII point clouds are read"),
        ("01/pcd0101cpos.txt", BINARY, (), "is not UTF-8 text"),
    ],
    ids=[
        "empty-png-2-workers",
        "empty-png-1-worker",
        "garbage-png",
        "missing-pcd",
        "text-pcd",
        "3-column-pcd",
        "binary-pcd",
        "binary-data-pcd",
        "binary-cpos",
    ],
)
def test_a_bad_cornell_file_is_one_line_and_leaves_no_dataset(
    capsys, cornell, tmp_path: Path, file: str, content: bytes | None, flags: tuple[str, ...], words: str
) -> None:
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
    [
        ("z.txt", BINARY, "z.txt: is not UTF-8 text"),
        (PNG, b"", "the Cornell image is empty"),
        (PNG, BINARY, "cannot be decoded"),
        ("01/pcd0100cpos.txt", BINARY, "is not UTF-8 text"),
    ],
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
    err = one_line_error(capsys, "run", *args, "--out", str(tmp_path / "logs"))
    assert "a FIFO with no writer" in err, "refused at once, not a hang"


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
    err = one_line_error(capsys, "run", "--objects", str(HOUSEHOLD), *flags, "--out", str(tmp_path / "logs"))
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
    err = one_line_error(
        capsys,
        "calibrate",
        "board",
        "--out",
        str(tmp_path / "board.png"),
        "--set",
        "handeye.board.squares_x=14",
        "--set",
        "handeye.board.squares_y=14",
        "--set",
        "handeye.board.square_m=0.3",
    )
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
        (["train", "--epochs", "-7"], "argument --epochs: must be a finite number, above 0"),
        (["train", "--lora-r", "0"], "argument --lora-r: must be a whole number, at least 1"),
        (["train", "--lora-alpha", "-4"], "argument --lora-alpha: must be a whole number, at least 1"),
        (["train", "--save-steps", "0"], "argument --save-steps"),
        (["train", "--max-steps", "0"], "argument --max-steps"),
        (["train", "--lr", "inf"], "argument --lr: must be a finite number, above 0, got 'inf'"),
        (["train", "--lr", "nan"], "got 'nan'"),
        (["train", "--seed", "-1"], "argument --seed: must be a whole number, at least 0"),
        (["train", "--report-to", "bogus"], "argument --report-to: invalid choice: 'bogus'"),
        (["train", "--fold", "7"], "argument --fold: must be a whole number, at least 0 and at most 4"),
        (["experiment", "table1", "--eval-limit", "0"], "argument --eval-limit: must be a whole number, at least 1"),
        (["model", "tiny", "--vocab-size", "1"], "--vocab-size must be at least 260"),
        (["model", "tiny", "--text-hidden", "3"], "--text-hidden must be a multiple of 8"),
        (["dataset", "build", "{tmp}", "--zoom", "0.9,inf"], "--zoom needs finite 0 < MIN <= MAX"),
        (["dataset", "build", "{tmp}", "--max-shift-px", "nan"], "argument --max-shift-px: must be a finite number, at least 0, got 'nan'"),
        (["dataset", "build", "{tmp}", "--workers", "0"], "argument --workers: must be a whole number, at least 1"),
        (["dataset", "build", "{tmp}", "--workers", "-1"], "argument --workers"),
        (["dataset", "sim", "--workers", "0"], "argument --workers"),
    ],
)
def test_a_wrong_option_value_is_one_line(capsys, tmp_path: Path, args: list[str], words: str) -> None:
    required = {
        "train": ["--data", str(tmp_path), "--base", str(tmp_path), "--out", str(tmp_path / "run")],
        "experiment": ["--data", str(tmp_path), "--base", str(tmp_path), "--out", str(tmp_path / "t1")],
        "model": ["--out", str(tmp_path / "m")],
        "dataset": ["--out", str(tmp_path / "d"), "--object-map", str(tmp_path / "map.csv")],
    }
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
    below = (
        [] if low is None else [st.floats(max_value=low, exclude_max=kind.ge is not None, allow_nan=False, allow_infinity=False).map(repr)]
    )
    above = [] if kind.le is None else [st.floats(min_value=kind.le, exclude_min=True, allow_nan=False, allow_infinity=False).map(repr)]
    text = st.text(alphabet="abcxyz ,;:[]{}", min_size=1, max_size=8)
    specials = st.sampled_from(["nan", "inf", "-inf", "1e999", "", "0x10"])
    fractional = (
        [st.floats(allow_nan=False, allow_infinity=False).filter(lambda v: v != int(v)).map(repr)] if isinstance(kind, Whole) else []
    )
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


# --------------------------------------------------------------------------- content behind intact JSON


@pytest.mark.parametrize(
    ("fold", "words"),
    [
        ([["0100_000", "images/0100_000.png"]], "sample 0: is a JSON list, not a sample"),
        ([{"id": "0100_000"}], "sample 0: 'image' is None, not text"),
        ([{"id": "0100_000", "image": "images/0100_000.png", "conversations": "hi"}], "'conversations' is not a list"),
        (
            [{"id": "a", "image": "b", "conversations": [{"from": "human", "value": "x"}], "rectangles": [[1, 2, "3", 4, 5]]}],
            "'rectangles' is not a list",
        ),
    ],
)
def test_eval_on_a_fold_of_the_wrong_shape_is_one_line(capsys, tmp_path: Path, fold: list, words: str) -> None:
    import json

    path = tmp_path / "data" / "rt" / "image-wise" / "fold0.json"
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(fold))
    err = one_line_error(
        capsys,
        "eval",
        "--data",
        str(tmp_path / "data"),
        "--split",
        "image-wise",
        "--fold",
        "0",
        "--sets",
        "augmented",
        "--model-server",
        "http://127.0.0.1:9",
        "--out",
        str(tmp_path / "pred"),
    )
    assert words in err


REEVALUATION_HEADER = "session,predictor,object,lifted,lifted_matched,failed,failed_matched,no_grasp\n"


@pytest.mark.parametrize(
    ("rows", "words"),
    [
        ("s,geometric,cup,2,1\ns,geometric,all objects,2,1,0,0,0\n", "line 2 does not hold the 8 columns of its header"),
        ("s,geometric,all objects,2,1,0,0,0,9\n", "line 2 does not hold the 8 columns"),
        ("s,geometric,all objects,2,one,0,0,0\n", "holds a count that is missing or not a whole number"),
        ("s,geometric,all objects,2,9,0,0,0\n", "all objects: 9 matches of 2 trials is not a count"),
        ("s,geometric,all objects,2,1,1,5,0\n", "5 matches of 1 trials"),
        ("s,geometric,all objects,2,-1,0,0,0\n", "-1 matches of 2 trials"),
    ],
)
def test_report_on_a_wrong_reevaluation_table_is_one_line(capsys, trial_sessions, tmp_path: Path, rows: str, words: str) -> None:
    (tmp_path / "reevaluation.csv").write_text(REEVALUATION_HEADER + rows)
    err = one_line_error(capsys, "report", str(trial_sessions[0]), "--reevaluation", str(tmp_path))
    assert words in err


def _session_with(tmp_path: Path, source: Path, change) -> Path:
    """A copy of a session whose first labelled finished record is changed by ``change``, checksum intact."""
    import json
    import shutil

    from rtgrasp_robot.record.journal import encode_line

    session = Path(shutil.copytree(source, tmp_path / source.name))
    journal = next(p for p in session.iterdir() if p.suffix == ".jsonl")
    lines = journal.read_bytes().splitlines()
    for i, raw in enumerate(lines):
        record = json.loads(raw)
        if isinstance(record.get("prediction"), dict) and record.get("status") in ("success", "failure"):
            record.pop("crc32", None)
            change(record)
            lines[i] = encode_line(record).rstrip(b"\n")
            break
    else:
        raise AssertionError("the session has no finished trial with a prediction")
    journal.write_bytes(b"\n".join(lines) + b"\n")
    return session


def _set(path: str, value):
    def change(record: dict) -> None:
        *parents, last = path.split(".")
        node = record
        for part in parents:
            node = node[part]
        if value is KeyError:
            node.pop(last)
        else:
            node[last] = value

    return change


JOURNAL_CASES = [
    ("prediction.x", "a quarter", "prediction.x is str 'a quarter', not a number in [0, 1]"),
    ("prediction.x", KeyError, "prediction.x is missing, not a number in [0, 1]"),
    ("prediction.y", 7.5, "prediction.y is float '7.5', not a number in [0, 1]"),
    ("prediction.theta_rad", True, "prediction.theta_rad is bool"),
    ("gripper_width_m", "wide", "gripper_width_m is str 'wide', not a width"),
    ("prediction", [0.5, 0.5, 0.0], "prediction is list"),
]


@pytest.mark.parametrize(("key", "value", "words"), JOURNAL_CASES, ids=[c[0] + "-" + str(c[1]) for c in JOURNAL_CASES])
@pytest.mark.parametrize("verb", ["reevaluate", "from-trials"])
def test_a_journal_line_of_the_right_json_but_wrong_content_is_one_line(
    capsys, trial_sessions, tmp_path: Path, verb: str, key: str, value, words: str
) -> None:
    session = _session_with(tmp_path, trial_sessions[0], _set(key, value))
    args = (
        ["reevaluate", str(session), "--predictor", "geometric", "--out", str(tmp_path / "out")]
        if verb == "reevaluate"
        else ["dataset", "from-trials", str(session), "--out", str(tmp_path / "out")]
    )
    err = one_line_error(capsys, *args)
    assert words in err and "trial " in err
    assert not (tmp_path / "out").exists()
