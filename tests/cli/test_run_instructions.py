"""``run --instruction-source``: the session records where its instructions came from, and the trial logs hold them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rtgrasp_robot.answer import INSTRUCTIONS
from rtgrasp_robot.cli.main import main
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.reader import read_trial_log


@pytest.mark.parametrize("source", [None, "object"])
def test_the_session_records_its_instruction_source(tmp_path: Path, screwdriver_objects: Path, source: str | None) -> None:
    flags = ["--instruction-source", source] if source else []
    rc = main(
        [
            "run",
            "--predictor",
            "geometric",
            "--objects",
            str(screwdriver_objects),
            "--world",
            "kinematic",
            "--limit",
            "1",
            "--out",
            str(tmp_path),
            *flags,
        ]
    )
    assert rc == 0
    session = next(p for p in tmp_path.iterdir() if p.is_dir())
    assert json.loads((session / "session.json").read_text())["instruction_source"] == (source or "task")
    given = read_trial_log(session / "screwdriver-1.rrd").first(E.INFO, "instruction")
    if source == "object":
        assert given == "Grasp the screwdriver by its handle, never the tip."
    else:
        assert given in INSTRUCTIONS
    assert main(["run", "--resume", str(session), "--instruction-source", "object"]) == 2
