"""The soak's arithmetic: peaks, growth from the first session to the last, restarts, and its report."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.soak import APP, Sample, SessionRun, drift, format_summary, growth, peaks, restarts, role_of, session_command
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import TrialRecord

MB = 2**20


def samples_of(session: int, app_mb: float, sim_mb: float, sim_pids: tuple[int, ...] = (200,), fds: int = 40) -> list[Sample]:
    """Three samples of a session: the app alone at its start, then the app with its children."""
    out = [Sample(session, 0.0, APP, 100 + session, int(app_mb * MB / 2), 10)]
    for k, sim_pid in enumerate(sim_pids, start=1):
        out += [
            Sample(session, 60.0 * k, APP, 100 + session, int(app_mb * MB), fds),
            Sample(session, 60.0 * k, "simulator", sim_pid + session, int(sim_mb * MB), fds // 2),
            Sample(session, 60.0 * k, "bridge", 300 + session, 50 * MB, 12),
        ]
    return out


def run(number: int, records: list[TrialRecord] | None = None, left_running: list[str] | None = None) -> SessionRun:
    return SessionRun(number, Path(f"logs/s{number}"), 0, 700.0, records or [], left_running or [])


def test_growth_is_relative_to_the_first_session() -> None:
    assert growth(200.0, 210.0) == pytest.approx(0.05)
    assert growth(200.0, 190.0) == pytest.approx(-0.05)
    assert growth(0.0, 0.0) == 0.0 and growth(0.0, 1.0) == float("inf")


def test_peaks_take_each_processs_largest_sample_per_session() -> None:
    found = peaks(samples_of(1, 400, 300) + samples_of(2, 404, 330))
    assert found[APP] == {1: (400 * MB, 40), 2: (404 * MB, 40)}
    assert found["simulator"][2] == (330 * MB, 20)


def test_drift_compares_a_sessions_later_samples_with_its_earlier_ones_after_start_up() -> None:
    start_up = [Sample(1, 0.0, "simulator", 201, 30 * MB, 20)]
    leaking = start_up + [Sample(1, 60.0 * k, "simulator", 201, (300 + 10 * k) * MB, 20) for k in range(1, 6)]
    flat = [Sample(2, 0.0, "simulator", 202, 30 * MB, 20)] + [Sample(2, 60.0 * k, "simulator", 202, 300 * MB, 20) for k in range(1, 6)]
    assert drift(leaking + flat)["simulator"] == pytest.approx((345 - 315) / 315)
    assert drift(flat) == {"simulator": 0.0}, "the start-up sample does not count"


def test_a_child_whose_pid_changes_within_a_session_is_a_restart_but_a_new_session_is_not() -> None:
    samples = samples_of(1, 400, 300) + samples_of(2, 400, 300, sim_pids=(200, 250))
    assert restarts(samples) == {(2, "simulator"): [202, 252]}


def test_helpers_of_one_role_that_start_together_are_not_restarts() -> None:
    helpers = [Sample(1, t, "helper", pid, MB, 3) for t in (60.0, 120.0) for pid in (500, 501)]
    assert restarts(samples_of(1, 400, 300) + helpers) == {}


def test_the_summary_flags_growth_over_the_goal_restarts_and_unusual_trials() -> None:
    samples = samples_of(1, 400, 300) + samples_of(2, 400, 300) + samples_of(3, 404, 330, sim_pids=(200, 250))
    records = [
        TrialRecord("soda_can-1", Status.SUCCESS, Reason.LIFTED, durations_s={"plan": 1.0, "execute": 4.0}),
        TrialRecord(
            "soda_can-2",
            Status.ABORTED,
            Reason.CONNECTION_LOST,
            detail="the physics simulator was killed by SIGKILL",
            durations_s={"plan": 1.0},
        ),
    ]
    text = format_summary(samples, [run(1), run(2), run(3, records, ["bridge (303)"])])
    app_line = next(line for line in text.splitlines() if line.startswith(APP))
    sim_line = next(line for line in text.splitlines() if line.startswith("simulator"))
    assert "+1.0%" in app_line and "goal" not in app_line
    assert "+10.0%" in sim_line and "over the 5% goal" in sim_line
    assert "session 3 simulator: PIDs 203, 253" in text
    assert "children left running after their session: session 3: bridge (303)" in text
    assert "session 3 soda_can-2: aborted (connection_lost) the physics simulator was killed by SIGKILL" in text
    assert "soda_can-1" not in text, "a success is not listed"
    assert "3.00" in next(line for line in text.splitlines() if line.startswith("3 ")), "the median trial time of session 3"


def test_a_soak_without_faults_says_so() -> None:
    text = format_summary(samples_of(1, 400, 300) + samples_of(2, 400, 300), [run(1), run(2)])
    assert "child restarts: none" in text and "trials neither success nor failure: none" in text
    assert "children left running after their session: none" in text and "goal" not in text


@pytest.mark.parametrize(
    ("cmdline", "role"),
    [
        (["python", "-m", "rtgrasp_robot.sim.physics.server", "spec.json"], "simulator"),
        (["python", "-m", "franka_bridge", "--robot-ip", "127.0.0.1"], "bridge"),
        (["python", "-m", "helper.main", "-x"], "helper.main"),
        (["python", "-B", "-c", "from multiprocessing.resource_tracker import main;main(16)"], "multiprocessing.resource_tracker"),
        (["rerun"], "rerun"),
    ],
)
def test_a_child_is_named_by_its_command_line(cmdline: list[str], role: str) -> None:
    assert role_of(cmdline, cmdline[0]) == role


def test_a_session_runs_the_physics_world_with_the_model_or_predictor_asked_for() -> None:
    plain = session_command(Path("h.yaml"), Path("logs"))
    assert plain[plain.index("--world") + 1] == "physics" and "--model" not in plain and "--predictor" not in plain
    learned = session_command(Path("h.yaml"), Path("logs"), limit=6, model=Path("models/rt-sim-tiny"))
    assert learned[learned.index("--model") + 1] == "models/rt-sim-tiny" and learned[learned.index("--limit") + 1] == "6"
    named = session_command(Path("h.yaml"), Path("logs"), predictor="grconvnet")
    assert named[named.index("--predictor") + 1] == "grconvnet"
