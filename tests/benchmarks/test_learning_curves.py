"""What benchmarks/learning_curves.py reads of a run folder."""

from __future__ import annotations

import json
from pathlib import Path

from benchmarks.learning_curves import read_run


def test_a_resumed_run_keeps_the_resumed_loss_of_each_step_it_logged_twice(tmp_path: Path) -> None:
    # Killed after step 5, resumed from the checkpoint at step 3: steps 4 and 5 are logged again.
    rows = [{"step": s, "loss": float(s)} for s in range(1, 6)] + [{"step": s, "loss": 10.0 * s} for s in range(4, 7)]
    rows.append({"step": 6, "train_runtime": 1.0})
    (tmp_path / "train_log.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    (tmp_path / "validation.csv").write_text("step,accuracy\n3,25.0\n6,50.0\n")
    losses, points = read_run(tmp_path)
    assert losses == [1.0, 2.0, 3.0, 40.0, 50.0, 60.0]
    assert points == [(3, 25.0), (6, 50.0)]
