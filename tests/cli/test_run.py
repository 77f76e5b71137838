"""``rtgrasp-robot run`` end to end on the mock driver, with real .rrd files and journals."""

from __future__ import annotations

import json
import random
import signal
import subprocess
import time
from pathlib import Path

import pytest

from rtgrasp_robot.cameras.files.files_camera import DEPTH_NAME
from rtgrasp_robot.cli.main import EXIT_USAGE, main
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.reader import read_trial_log
from tests.conftest import HANG_GUARD_S, guard_s, popen_at_a_terminal, python_cli, record_frames, subprocess_env, wait_for_motion

TRIAL_ENTITIES = {
    E.CAMERA,
    E.CROP,
    E.CROP_RGB,
    E.CROP_DEPTH,
    E.CROP_GRASP,
    E.PREDICTOR_TEXT,
    E.GRASP,
    E.PLANNED_Q,
    E.EXECUTED_Q,
    E.GRIPPER_WIDTH,
    E.OUTCOME,
    E.EVENTS,
    E.INFO,
}


def only_session(logs: Path) -> Path:
    sessions = [p for p in logs.iterdir() if p.is_dir()]
    assert len(sessions) == 1, sessions
    return sessions[0]


def journal(session: Path) -> list[dict]:
    return [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]


def test_a_mock_run_with_recorded_frames_logs_every_trial(tmp_path, sim_cell, screwdriver_objects, capsys) -> None:
    frames = tmp_path / "frames"
    trial_ids = record_frames(sim_cell, screwdriver_objects, frames, 3)
    rc = main(
        [
            "run",
            "--objects",
            str(screwdriver_objects),
            "--camera",
            "files",
            "--set",
            f"camera.folder={frames}",
            "--limit",
            "3",
            "--predictor",
            "geometric",
            "--out",
            str(tmp_path / "logs"),
        ]
    )
    assert rc == 0
    session = only_session(tmp_path / "logs")
    assert sorted(p.stem for p in session.glob("*.rrd")) == sorted(trial_ids)
    for trial_id in trial_ids:
        readout = read_trial_log(session / f"{trial_id}.rrd")
        assert TRIAL_ENTITIES <= readout.entities, TRIAL_ENTITIES - readout.entities
        assert not readout.truncated
        for static in (E.CAMERA, E.CROP):
            assert "log_time" not in readout.columns(static), f"{static} must be static"
        assert readout.count(E.PLANNED_Q) > 1000
        assert readout.count(E.EXECUTED_Q) == readout.count(E.PLANNED_Q)
        assert readout.count(E.GRIPPER_WIDTH) >= 2
        assert "Grasp:" in readout.first(E.PREDICTOR_TEXT, "TextDocument:text")
        assert readout.summary()["status"] == "success"
        events = readout.summary()["events"]
        assert [e.split(":")[0] for e in events] == ["started", "captured", "predicted", "planned", "executed", "outcome"]
    records = journal(session)
    assert [r["trial"] for r in records] == trial_ids
    assert all(r["status"] == "success" and r["reason"] == "lifted" for r in records)
    assert all(0.015 < r["gripper_width_m"] < 0.04 for r in records)
    assert {"capture", "predict", "deproject", "plan", "execute", "log"} <= set(records[0]["durations_s"])
    out = capsys.readouterr().out
    assert "geometric" in out and "100.00% (3/3)" in out
    assert (session / "summary.txt").read_text().startswith("Method")
    import cv2

    chart = cv2.imread(str(session / "summary.png"))
    assert chart is not None and chart.shape[0] > 300


def test_a_depth_hole_at_the_grasp_fails_that_trial_and_the_session_goes_on(tmp_path, sim_cell, household_doc) -> None:
    import cv2

    from tests.conftest import write_objects

    # A box is symmetric about its centroid, so a small hole there leaves the predicted grasp
    # where it was: on pixels with no depth.
    objects = write_objects(tmp_path / "box.yaml", household_doc, ["toothpaste_box"])
    frames = tmp_path / "frames"
    first, second = record_frames(sim_cell, objects, frames, 2)
    rc = main(["run", "--predictor", "geometric", "--objects", str(objects), "--limit", "1", "--out", str(tmp_path / "probe")])
    assert rc == 0
    prediction = journal(only_session(tmp_path / "probe"))[0]["prediction"]
    crop = sim_cell.config.camera.crop
    depth = cv2.imread(str(frames / first / DEPTH_NAME), cv2.IMREAD_UNCHANGED)
    u = int(round(crop.u0_px + prediction["x"] * crop.width_px))
    v = int(round(crop.v0_px + prediction["y"] * crop.height_px))
    cv2.circle(depth, (u, v), 7, 0, thickness=-1)
    cv2.imwrite(str(frames / first / DEPTH_NAME), depth)

    rc = main(
        [
            "run",
            "--objects",
            str(objects),
            "--camera",
            "files",
            "--set",
            f"camera.folder={frames}",
            "--limit",
            "2",
            "--predictor",
            "geometric",
            "--out",
            str(tmp_path / "logs"),
        ]
    )
    assert rc == 0
    records = journal(only_session(tmp_path / "logs"))
    assert [(r["trial"], r["status"], r["reason"]) for r in records] == [(first, "failure", "no_depth"), (second, "success", "lifted")]
    readout = read_trial_log(only_session(tmp_path / "logs") / f"{first}.rrd")
    assert readout.summary()["reason"] == "no_depth"


def test_the_default_run_covers_every_placement_with_the_shipped_reasoning_model(tmp_path, household_doc) -> None:
    from tests.conftest import write_objects

    objects = write_objects(tmp_path / "two.yaml", household_doc, ["soda_can", "small_bowl"])
    assert main(["run", "--objects", str(objects), "--out", str(tmp_path / "logs")]) == 0
    session = only_session(tmp_path / "logs")
    records = journal(session)
    assert [r["trial"] for r in records] == [f"{n}-{k}" for n in ("soda_can", "small_bowl") for k in range(1, 6)]
    assert json.loads((session / "session.json").read_text())["workcell"]["predictor"]["type"] == "rtgrasp"
    assert all(r["prediction"]["text"].count("Grasp:") == 1 for r in records), "every answer is the model's, reasoning then pose"
    by_rim = [r for r in records if r["trial"].startswith("small_bowl") and r["status"] == "success" and "rim" in r["held_parts"]]
    assert len(by_rim) >= 4, "RT-Grasp lifts the bowl by its rim (5 of 5 measured; the weight-free baseline declines it)"


def wait_for_journal(session_parent: Path, lines: int, timeout_s: float = guard_s(90.0)) -> Path:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        sessions = [p for p in session_parent.glob("*") if p.is_dir()] if session_parent.exists() else []
        if sessions and (sessions[0] / "journal.jsonl").exists() and len((sessions[0] / "journal.jsonl").read_text().splitlines()) >= lines:
            return sessions[0]
        time.sleep(0.05)
    raise AssertionError("the run never journaled a trial")


def start_run(tmp_path: Path, objects: Path, time_scale: float, *extra: str) -> subprocess.Popen:
    return popen_at_a_terminal(
        python_cli()
        + [
            "run",
            "--predictor",
            "geometric",
            "--objects",
            str(objects),
            "--out",
            str(tmp_path / "logs"),
            "--set",
            f"driver.time_scale={time_scale}",
            *extra,
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=subprocess_env(),
    )


@pytest.mark.slow
def test_sigkill_mid_trial_loses_nothing_and_resume_completes(tmp_path, screwdriver_objects) -> None:
    process = start_run(tmp_path, screwdriver_objects, time_scale=0.3)
    session = wait_for_journal(tmp_path / "logs", 1)
    delay_s = random.Random(18).uniform(0.0, 1.0)  # one trial takes about 1.3 s at this pace
    time.sleep(delay_s)  # the moment of the kill is what is under test: any moment must lose nothing
    process.send_signal(signal.SIGKILL)
    process.communicate(timeout=HANG_GUARD_S)
    survived = journal(session)
    assert 1 <= len(survived) < 5, f"killed {delay_s:.2f} s after the first trial"
    assert all(r["status"] == "success" for r in survived)
    journaled = {r["rrd"] for r in survived}
    for rrd in session.glob("*.rrd"):
        readout = read_trial_log(rrd)  # every file reads, the one cut mid-trial included
        if rrd.name in journaled:
            assert readout.summary()["status"] == "success", rrd
        else:
            assert readout.summary()["status"] is None, rrd
            assert readout.summary()["object"] in ("screwdriver", None)

    assert main(["run", "--resume", str(session)]) == 0
    finished = [r["trial"] for r in journal(session) if r["status"] in ("success", "failure")]
    assert sorted(finished) == [f"screwdriver-{k}" for k in range(1, 6)], f"delay {delay_s:.2f} s"
    for rrd in session.glob("*.rrd"):
        assert read_trial_log(rrd).summary()["status"] == "success"


@pytest.mark.slow
def test_ctrl_c_stops_the_robot_records_the_abort_and_says_how_to_resume(tmp_path, screwdriver_objects) -> None:
    process = start_run(tmp_path, screwdriver_objects, 0.5, "--limit", "3")  # stopped in the second trial
    session = wait_for_journal(tmp_path / "logs", 1)
    wait_for_motion(tmp_path / "logs")
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=HANG_GUARD_S)
    assert process.returncode == 130, err
    assert f"rtgrasp-robot run --resume {session}" in err
    records = journal(session)
    aborted = [r for r in records if r["status"] == "aborted"]
    assert len(aborted) == 1 and aborted[0]["reason"] == "interrupted"
    assert read_trial_log(session / aborted[0]["rrd"]).summary()["status"] == "aborted"

    assert main(["run", "--resume", str(session)]) == 0
    redone = next(r for r in journal(session) if r["trial"] == aborted[0]["trial"] and r["status"] != "aborted")
    assert redone["status"] == "success"
    assert sorted(r["trial"] for r in journal(session) if r["status"] == "success") == [f"screwdriver-{k}" for k in range(1, 4)]


def test_the_fr3_runs_with_its_own_limits(tmp_path, screwdriver_objects) -> None:
    assert (
        main(
            [
                "run",
                "--predictor",
                "geometric",
                "--objects",
                str(screwdriver_objects),
                "--set",
                "robot.model=fr3",
                "--limit",
                "2",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    session = only_session(tmp_path)
    assert json.loads((session / "session.json").read_text())["workcell"]["robot"]["model"] == "fr3"
    assert [r["status"] for r in journal(session)] == ["success", "success"]


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--interactive"], "--interactive needs an operator at a terminal"),
        (["--driver", "bridge"], "moves a real robot and needs an operator at a terminal"),
    ],
)
def test_an_unattended_run_that_needs_an_operator_is_refused_before_the_workcell_is_built(
    tmp_path: Path, screwdriver_objects: Path, monkeypatch, capsys, flags: list[str], message: str
) -> None:
    from rtgrasp_robot.workcell import build

    def build_workcell(*args, **kwargs):
        raise AssertionError("the workcell was built before the options were checked")

    monkeypatch.setattr(build, "build_workcell", build_workcell)
    monkeypatch.setattr("sys.stdin.isatty", lambda: False)
    assert (
        main(["run", "--predictor", "geometric", "--objects", str(screwdriver_objects), "--out", str(tmp_path / "logs"), *flags])
        == EXIT_USAGE
    )
    assert message in capsys.readouterr().err
    assert not (tmp_path / "logs").exists()
