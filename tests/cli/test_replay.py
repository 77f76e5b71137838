"""``rtgrasp-robot replay``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from rtgrasp_robot.cli import replay
from rtgrasp_robot.cli.main import main
from tests.conftest import HANG_GUARD_S


def test_summary_prints_object_pose_text_and_outcome(tmp_path: Path, screwdriver_objects, capsys) -> None:
    assert main(["run", "--predictor", "geometric", "--objects", str(screwdriver_objects), "--limit", "1", "--out", str(tmp_path)]) == 0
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
    assert main(["run", "--predictor", "geometric", "--objects", str(screwdriver_objects), "--limit", "1", "--out", str(tmp_path)]) == 0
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
SEARCH_PX = 96
"""How far either side of FLIP_THAT_PANICS the search for a byte that panics the reader looks: the first
chunk's layout moves from one recording to the next (its batching follows the writer's timing, and a
process's later files reuse its first file's layout ids)."""


def panicking_flip(pristine: bytes, folder: Path) -> int:
    """The offset nearest FLIP_THAT_PANICS whose flipped byte makes Rerun's reader die by a signal."""
    probe = folder / "probe.rrd"
    for k in range(SEARCH_PX + 1):
        for offset in (FLIP_THAT_PANICS,) if k == 0 else (FLIP_THAT_PANICS - k, FLIP_THAT_PANICS + k):
            data = bytearray(pristine)
            data[offset] ^= 0xFF
            probe.write_bytes(bytes(data))
            child = subprocess.run(
                [sys.executable, "-m", "rtgrasp_robot.record.reader", str(probe)], check=False, capture_output=True, timeout=HANG_GUARD_S
            )
            if child.returncode < 0:
                probe.unlink()
                return offset
    raise AssertionError(
        f"no byte within {SEARCH_PX} of {FLIP_THAT_PANICS} panics Rerun's reader any more; find the first data chunk's offsets again"
    )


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
    _damaged(rrd, pristine, damage, panicking_flip(pristine, tmp_path) if damage == "panic" else FLIP_THAT_PANICS)
    assert main(["replay", str(rrd), "--summary"]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1, err
