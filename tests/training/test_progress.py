"""The training console: a bar on a terminal, plain lines elsewhere, and the log in the run folder."""

from __future__ import annotations

import io
import json
from pathlib import Path

from rtgrasp_robot.training.progress import LINES_PER_RUN, TrainingConsole


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def feed(console: TrainingConsole, total_steps: int) -> None:
    console.begin(total_steps=total_steps, start_step=0, samples_per_step=8)
    for step in range(1, total_steps + 1):
        console.step(step)
        console.record(step, {"loss": 1.0 / step, "learning_rate": 1e-3, "total_flos": 5.0})
    console.record(total_steps, {"train_runtime": 1.5, "train_loss": 0.3})
    console.close(total_steps)


def test_without_a_terminal_it_writes_a_line_every_few_steps_and_the_last(tmp_path: Path) -> None:
    stream = io.StringIO()
    feed(TrainingConsole(tmp_path / "log.jsonl", label="lora", stream=stream), total_steps=100)
    lines = stream.getvalue().splitlines()
    assert "\r" not in stream.getvalue()
    assert len(lines) == LINES_PER_RUN
    assert lines[-1].startswith("lora: step 100/100, loss 0.0100, lr 1.00e-03, ") and lines[-1].endswith(" samples/s")


def test_a_short_run_without_a_terminal_writes_every_step_once(tmp_path: Path) -> None:
    stream = io.StringIO()
    feed(TrainingConsole(tmp_path / "log.jsonl", stream=stream), total_steps=3)
    assert [line.split(",")[0] for line in stream.getvalue().splitlines()] == ["train: step 1/3", "train: step 2/3", "train: step 3/3"]


def test_on_a_terminal_it_draws_a_bar_with_loss_rate_and_throughput(tmp_path: Path) -> None:
    stream = Terminal()
    feed(TrainingConsole(tmp_path / "log.jsonl", stream=stream), total_steps=5)
    text = stream.getvalue()
    assert "\r" in text and "5/5" in text and "loss 0.2000, lr 1.00e-03" in text and "samples/s" in text
    assert "{'loss'" not in text


def test_every_record_goes_to_the_log_without_flops(tmp_path: Path) -> None:
    log = tmp_path / "run" / "train_log.jsonl"
    feed(TrainingConsole(log, stream=io.StringIO()), total_steps=4)
    records = [json.loads(line) for line in log.read_text().splitlines()]
    assert [r["step"] for r in records] == [1, 2, 3, 4, 4]
    assert records[0] == {"step": 1, "loss": 1.0, "learning_rate": 1e-3}
    assert records[-1]["train_runtime"] == 1.5


def test_a_resumed_run_appends_and_counts_throughput_from_where_it_started(tmp_path: Path) -> None:
    log = tmp_path / "train_log.jsonl"
    log.write_text(json.dumps({"step": 1, "loss": 2.0}) + "\n")
    console = TrainingConsole(log, stream=io.StringIO())
    console.begin(total_steps=4, start_step=3, samples_per_step=8)
    assert console.samples_per_second(3) == 0.0
    console.record(4, {"loss": 0.5})
    assert [json.loads(line)["step"] for line in log.read_text().splitlines()] == [1, 4]
