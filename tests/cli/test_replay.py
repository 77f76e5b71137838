"""``rtgrasp-robot replay``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rtgrasp_robot.cli import replay
from rtgrasp_robot.cli.main import main


def test_summary_prints_object_pose_text_and_outcome(tmp_path: Path, screwdriver_objects, capsys) -> None:
    assert main(["run", "--objects", str(screwdriver_objects), "--limit", "1", "--out", str(tmp_path)]) == 0
    rrd = next(tmp_path.glob("*/screwdriver-1.rrd"))
    capsys.readouterr()
    assert main(["replay", str(rrd), "--summary"]) == 0
    out = capsys.readouterr().out
    assert "screwdriver (screwdriver), placement 1" in out
    assert "pose:" in out and "yaw=" in out
    assert "Grasp: [x=" in out
    assert "outcome:     success (lifted)" in out
    assert main(["replay", str(rrd), "--summary", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["reason"] == "lifted"


def test_without_summary_it_opens_the_viewer_on_the_file_listening_on_this_machine(
    tmp_path: Path, screwdriver_objects, monkeypatch, capsys
) -> None:
    assert main(["run", "--objects", str(screwdriver_objects), "--limit", "1", "--out", str(tmp_path)]) == 0
    rrd = next(tmp_path.glob("*/screwdriver-1.rrd"))
    launched: list[list[str]] = []
    monkeypatch.setattr(replay.subprocess, "call", lambda command: launched.append(command) or 0)
    monkeypatch.setenv("DISPLAY", ":0")
    assert main(["replay", str(rrd)]) == 0
    assert launched and launched[0][-1] == str(rrd) and "rerun" in " ".join(launched[0])
    assert launched[0][-3:-1] == ["--bind", "127.0.0.1"], "the viewer does not listen on every interface"
    assert main(["replay", str(rrd), "--bind", "0.0.0.0"]) == 0
    assert launched[1][-3:-1] == ["--bind", "0.0.0.0"]

    monkeypatch.delenv("DISPLAY")
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    capsys.readouterr()
    assert main(["replay", str(rrd)]) == 2
    err = capsys.readouterr().err
    assert (
        f"rtgrasp-robot replay {rrd} --web" in err and "--png OUT.png" in err and "--summary" in err and len(err.strip().splitlines()) == 1
    )
    assert len(launched) == 2, "no viewer starts without a display"


FLIP_THAT_PANICS = 504  # a byte of the first data chunk's Arrow buffer offsets (rerun 0.41): its reader panics
NEIGHBOURS = 6
"""How far either side of FLIP_THAT_PANICS the panic case looks: the first chunk's layout can move a
few bytes from one recording to the next (its batching follows the writer's timing)."""


def _damaged(rrd: Path, pristine: bytes, damage: str, offset: int = FLIP_THAT_PANICS) -> None:
    data = bytearray(pristine)
    if damage == "empty":
        data = bytearray()
    elif damage == "panic":
        data[offset] ^= 0xFF
    else:
        data = bytearray(b"this is not a recording\n" * 4)
    rrd.write_bytes(bytes(data))


@pytest.mark.parametrize(
    ("damage", "words"),
    [
        ("empty", "holds no trial data (0 bytes)"),
        ("panic", "is corrupt: Rerun's reader crashed on it (SIGABRT"),
        ("text", "is not a readable Rerun file"),
    ],
)
def test_an_empty_or_corrupt_file_is_one_line_that_says_so(tmp_path: Path, capsys, monkeypatch, damage: str, words: str) -> None:
    from tests.record.test_reader import write_log

    monkeypatch.setenv("RERUN_FLUSH_TICK_SECS", "1000000")  # chunks cut only at the log's own flushes
    rrd = tmp_path / "thing-1.rrd"
    write_log(rrd, samples=50)
    pristine = rrd.read_bytes()
    offsets = [FLIP_THAT_PANICS + k * sign for k in range(NEIGHBOURS + 1) for sign in ((1,) if k == 0 else (-1, 1))]
    for offset in offsets if damage == "panic" else [FLIP_THAT_PANICS]:
        _damaged(rrd, pristine, damage, offset)
        assert main(["replay", str(rrd), "--summary"]) == 2
        err = capsys.readouterr().err
        if words in err:
            break
    assert words in err and len(err.strip().splitlines()) == 1, err
