"""``rtgrasp-robot replay``."""

from __future__ import annotations

import json
from pathlib import Path

from rtgrasp_robot.cli import replay
from rtgrasp_robot.cli.main import main


def test_summary_prints_object_pose_text_and_outcome(tmp_path: Path, screwdriver_objects, capsys) -> None:
    assert main(["run", "--objects", str(screwdriver_objects), "--limit", "1", "--logs", str(tmp_path)]) == 0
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


def test_without_summary_it_opens_the_viewer_on_the_file(tmp_path: Path, screwdriver_objects, monkeypatch) -> None:
    assert main(["run", "--objects", str(screwdriver_objects), "--limit", "1", "--logs", str(tmp_path)]) == 0
    rrd = next(tmp_path.glob("*/screwdriver-1.rrd"))
    launched: list[list[str]] = []
    monkeypatch.setattr(replay.subprocess, "call", lambda command: launched.append(command) or 0)
    assert main(["replay", str(rrd)]) == 0
    assert launched and launched[0][-1] == str(rrd) and "rerun" in " ".join(launched[0])
