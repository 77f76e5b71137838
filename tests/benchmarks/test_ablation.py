"""The reasoning ablation's bookkeeping (benchmarks/ablation.py): what it reads, pools and draws, and
that a resumed ablation redoes nothing already there."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks import ablation
from benchmarks.ablation import Run, Score, closed_loop, main, rectangle_metric, runs, table
from rtgrasp_robot.record.journal import Journal
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import TrialRecord


def _journal(folder: Path, statuses: list[str], on_part: int = 0) -> None:
    """A session whose first ``on_part`` trials name a part and hold it, and whose next one names it
    but holds another."""
    session = folder / "20261224-000000-household"
    session.mkdir(parents=True)
    journal = Journal(session / "journal.jsonl")
    for i, status in enumerate(statuses):
        named = {"target_part": "handle", "held_parts": ("handle",) if i < on_part else ("body",)} if i <= on_part else {}
        reason = {"success": Reason.LIFTED, "failure": Reason.SLIPPED}.get(status, Reason.INTERRUPTED)
        journal.append(TrialRecord(f"t-{i}", Status(status), reason, **named))


def _curves(folder: Path, losses: list[float], points: list[tuple[int, float]]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    rows = [{"step": i + 1, "loss": v} for i, v in enumerate(losses)] + [{"step": len(losses), "train_runtime": 1.0}]
    (folder / "train_log.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (folder / "validation.csv").write_text("step,accuracy\n" + "".join(f"{s},{a}\n" for s, a in points))


def test_counts_come_from_the_predictions_and_the_session(tmp_path) -> None:
    predictions = tmp_path / "p.jsonl"
    predictions.write_text("".join(json.dumps({"id": str(i), "correct": i % 3 == 0}) + "\n" for i in range(9)))
    assert rectangle_metric(predictions) == (3, 9)
    _journal(tmp_path / "s", ["success", "success", "failure", "success", "aborted"], on_part=2)
    assert closed_loop(tmp_path / "s") == ((3, 5), (2, 3)), "the third trial names the handle and fails"
    _journal(tmp_path / "two", ["success"])
    (tmp_path / "two" / "20261225-000000-household").mkdir()
    (tmp_path / "two" / "20261225-000000-household" / "journal.jsonl").write_text("")
    with pytest.raises(SystemExit, match="expected one session, found 2"):
        closed_loop(tmp_path / "two")


def test_the_table_pools_each_variant_over_its_seeds_with_wilson_intervals(tmp_path) -> None:
    rt0, rt1, nra0 = (Run(v, s, tmp_path / f"{v}{s}") for v, s in (("rt", 0), ("rt", 1), ("no-reasoning-a", 0)))
    text = table(
        [
            Score(rt0, (10, 20), (100, 135), (5, 20)),
            Score(rt1, (12, 20), (110, 135), (15, 20)),
            Score(nra0, (5, 20), (135, 135), (0, 0)),
        ]
    )
    assert "| `rt` | 1 | 60.0% (12/20)" in text
    assert "| **`rt`, pooled** | 2 seeds | 55.0% (22/40), 39.8–69.3% | 77.8% (210/270), 72.4–82.3% | 50.0% (20/40), 35.2–64.8% |" in text
    assert "| **`no-reasoning-a`, pooled** | 1 seeds | 25.0% (5/20), 11.2–46.9% | 100.0% (135/135), 97.2–100.0% | – |" in text


def test_a_resumed_ablation_redoes_nothing_and_draws_both_variants(tmp_path, monkeypatch) -> None:
    data, base, work = tmp_path / "data", tmp_path / "base", tmp_path / "work"
    data.mkdir(), base.mkdir()
    (data / "build.json").write_text("{}"), (base / "config.json").write_text("{}")
    for run in runs(work, [0, 1]):
        (run.model).mkdir(parents=True)
        (run.model / "model.safetensors").write_bytes(b"")
        run.predictions.mkdir()
        hits = 3 if run.variant == "rt" else 1
        (run.predictions / ablation.PREDICTIONS.format(fold=0)).write_text(
            "".join(json.dumps({"correct": i < hits}) + "\n" for i in range(4))
        )
        _journal(run.sessions, ["success"] * (2 + run.seed) + ["failure"], on_part=1)
        _curves(run.folder, [2.0 / (i + 1) for i in range(30 + run.seed)], [(10, 0.2 + run.seed / 10), (20, 0.5)])

    def no_subprocess(*args, **kwargs):
        raise AssertionError(f"ran {args[0]} although its output was there")

    monkeypatch.setattr(ablation, "execute", no_subprocess)
    assert main(["--data", str(data), "--base", str(base), "--work", str(work), "--seeds", "0,1", "--jobs", "2"]) == 0
    text = (work / "ablation.md").read_text()
    assert "| **`rt`, pooled** | 2 seeds | 75.0% (6/8)" in text
    assert "| **`no-reasoning-a`, pooled** | 2 seeds | 25.0% (2/8)" in text
    assert "71.4% (5/7)" in text and "| 50.0% (2/4)" in text
    assert (work / "ablation.png").read_bytes().startswith(b"\x89PNG")


def test_a_missing_step_runs_its_command_and_a_failure_names_its_log(tmp_path, monkeypatch) -> None:
    run = Run("rt", 0, tmp_path / "run-rt-s0")
    called: list[list[str]] = []

    def fake(command, log):
        called.append(command)
        return 1

    monkeypatch.setattr(ablation, "execute", fake)
    args = ablation.argparse.Namespace(
        data=tmp_path, base=tmp_path, fold=0, validate_every=250, lr=1e-3, steps=10, objects="household.yaml"
    )
    with pytest.raises(SystemExit, match=r"run-rt-s0 train failed with exit code 1; see .*run-rt-s0-train.log"):
        ablation.score(run, args)
    assert called[0][-8:] == ["--max-steps", "10", "--pose-weight", "4", "--seed", "0", "--out", str(run.folder)]
    assert "--variant" in called[0] and called[0][called[0].index("--variant") + 1] == "rt"


@pytest.mark.parametrize(
    ("argv", "message"),
    [(["--seeds", "0,x"], "--seeds '0,x' is not a comma-separated list"), (["--base", "/nonexistent"], "is not a `model tiny` folder")],
)
def test_bad_options_exit_2_with_one_line(tmp_path, capsys, argv, message) -> None:
    data, base = tmp_path / "data", tmp_path / "base"
    data.mkdir(), base.mkdir()
    (data / "build.json").write_text("{}"), (base / "config.json").write_text("{}")
    with pytest.raises(SystemExit) as stop:
        main(["--data", str(data), "--base", str(base), "--work", str(tmp_path / "w"), *argv])
    assert stop.value.code == 2
    assert message in capsys.readouterr().err
