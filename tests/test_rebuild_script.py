"""models/rebuild-sim-tiny.sh run again over its work folder: finished steps are skipped, a
training step with checkpoints resumes, and a half-written simulated dataset is written over.

The script's commands go to a recorder (``RTGRASP_ROBOT``), which notes each call and does
nothing else, so these tests check the script's own steps in a second, not the hours of training
(BENCHMARKS.md measures those)."""

from __future__ import annotations

import json
import os
import stat
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "models" / "rebuild-sim-tiny.sh"
TRAINING_RUNS = (
    "run-no-reasoning-a-s0",
    "run-no-reasoning-a-s0-stage2",
    "run-rt-conv",
    "run-rt-conv-dialogues",
    "run-rt-conv-named",
    "run-rt-window",
)
BUILDS = ("data", "data-dialogues", "data-window")


def rebuild(tmp_path: Path, work: Path) -> tuple[list[list[str]], str]:
    """Run the script over ``work`` with the recorder; the calls it made, in order, and what it printed."""
    calls = tmp_path / "calls.jsonl"
    recorder = tmp_path / "rtgrasp-robot"
    recorder.write_text(f'#!/usr/bin/env python3\nimport json, sys\nopen({str(calls)!r}, "a").write(json.dumps(sys.argv[1:]) + "\\n")\n')
    recorder.chmod(recorder.stat().st_mode | stat.S_IXUSR)
    env = dict(os.environ, RTGRASP_ROBOT=str(recorder))
    result = subprocess.run(["bash", str(SCRIPT), str(work)], check=False, cwd=REPO, env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return ([json.loads(line) for line in calls.read_text().splitlines()] if calls.exists() else []), result.stdout


def finished_work(work: Path) -> None:
    """Every step's last file, as a finished rebuild leaves them."""
    (work / "sim-cornell").mkdir(parents=True)
    (work / "sim-cornell" / "manifest.json").write_text("{}")
    for build in BUILDS:
        (work / build).mkdir()
        (work / build / "build.json").write_text(json.dumps({"sha256": "f5014544c5f3" + "0" * 52}))
    for base in ("base", "base-conv"):
        (work / base).mkdir()
        (work / base / "model.safetensors").write_bytes(b"")
    for run in TRAINING_RUNS:
        (work / run).mkdir()
        (work / run / "run_card.json").write_text("{}")


def test_a_finished_rebuild_run_again_only_exports(tmp_path: Path) -> None:
    work = tmp_path / "work"
    finished_work(work)
    calls, _ = rebuild(tmp_path, work)
    assert [call[:2] for call in calls] == [["model", "export"], ["model", "export"]]


def test_an_interrupted_training_step_resumes_and_the_steps_after_it_run(tmp_path: Path) -> None:
    work = tmp_path / "work"
    finished_work(work)
    for run in ("run-rt-conv-named", "run-rt-window"):
        (work / run / "run_card.json").unlink()
    (work / "run-rt-conv-named" / "checkpoint-400").mkdir()
    trains = [call for call in rebuild(tmp_path, work)[0] if call[0] == "train"]
    assert [call[call.index("--out") + 1] for call in trains] == [str(work / "run-rt-conv-named"), str(work / "run-rt-window")]
    assert "--resume" in trains[0] and "--resume" not in trains[1]
    assert trains[0][trains[0].index("--base") + 1] == str(work / "run-rt-conv-dialogues" / "model")


@pytest.mark.parametrize(("left", "force"), [(["objects.csv"], True), ([], False)])
def test_a_half_written_simulated_dataset_is_written_over_and_an_absent_one_made(tmp_path: Path, left: list[str], force: bool) -> None:
    work = tmp_path / "work"
    finished_work(work)
    (work / "sim-cornell" / "manifest.json").unlink()
    for name in left:
        (work / "sim-cornell" / name).write_text("")
    if not left:
        (work / "sim-cornell").rmdir()
    (sim,) = [call for call in rebuild(tmp_path, work)[0] if call[:2] == ["dataset", "sim"]]
    assert sim[sim.index("--out") + 1] == str(work / "sim-cornell")
    assert ("--force" in sim) is force


def test_a_skipped_build_still_says_its_hash(tmp_path: Path) -> None:
    work = tmp_path / "work"
    finished_work(work)
    _, out = rebuild(tmp_path, work)
    assert f'rebuild: {work / "data"} is complete; skipped; its sha256 "f5014544c5f3' in out
