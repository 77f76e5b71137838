"""Sessions side by side: shared trials, finished trials, Wilson intervals and the CSV (the figure: tests/figures)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
import yaml

from rtgrasp_robot.errors import SessionError
from rtgrasp_robot.objects.object_set import load_objects
from rtgrasp_robot.record.journal import SessionDir, SessionPlan
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import AttemptRecord, TrialRecord
from rtgrasp_robot.reports.comparison import ALL_OBJECTS, compare, format_report, open_sessions, wilson_interval, write_csv
from tests.conftest import write_objects

INTERVAL_ATOL = 5e-4  # the reference values below (Wilson 1927's formula, worked by hand) have 4 decimals


def make_session(
    logs: Path, objects_path: Path, predictor: str, outcomes: dict[str, str], limit: int | None = None, **meta: str
) -> SessionDir:
    """A session of ``objects_path`` (planning its first ``limit`` trials) whose journal holds
    ``trial id -> status[:reason]`` lines, in order."""
    objects = load_objects(objects_path)
    trial_ids = [f"{o.name}-{k}" for o in objects.objects for k in range(1, len(o.placements) + 1)]
    session = SessionDir.create(
        logs,
        objects_path.stem,
        {
            "objects_path": str(objects_path.resolve()),
            "objects_sha256": objects.sha256,
            "plan": SessionPlan.choose(trial_ids, limit).to_dict(),
            "predictor": predictor,
            "driver": "mock",
            "camera": "sim",
            "workcell": {},
            **meta,
        },
    )
    for trial_id, outcome in outcomes.items():
        for attempt in outcome.split(","):
            status, _, reason = attempt.partition(":")
            session.journal.append(
                TrialRecord(
                    trial_id,
                    Status(status),
                    Reason(reason or ("lifted" if status == "success" else "missed")),
                    object=trial_id.rsplit("-", 1)[0],
                    placement=int(trial_id.rsplit("-", 1)[1]),
                )
            )
    return session


@pytest.fixture
def two_objects(tmp_path: Path, household_doc: dict) -> Path:
    return write_objects(tmp_path / "pair.yaml", household_doc, ["screwdriver", "red_mug"])


def every_trial(outcome: str, *names: str) -> dict[str, str]:
    return {f"{name}-{k}": outcome for name in names for k in range(1, 6)}


@pytest.mark.parametrize(
    ("successes", "trials", "low", "high"),
    [(0, 10, 0.0, 0.2775), (5, 10, 0.2366, 0.7634), (10, 10, 0.7225, 1.0), (115, 135, 0.7822, 0.9020)],
)
def test_the_wilson_interval_matches_textbook_values(successes: int, trials: int, low: float, high: float) -> None:
    interval = wilson_interval(successes, trials)
    assert interval == pytest.approx((low, high), abs=INTERVAL_ATOL)


def test_the_wilson_interval_needs_trials_and_sane_counts() -> None:
    assert wilson_interval(0, 0) is None
    with pytest.raises(ValueError, match="successes <= trials"):
        wilson_interval(3, 2)


def test_sessions_of_one_object_file_compare_per_object_and_overall(tmp_path: Path, two_objects: Path) -> None:
    first = make_session(
        tmp_path, two_objects, "geometric", every_trial("success", "screwdriver") | every_trial("failure:no_grasp", "red_mug")
    )
    second = make_session(
        tmp_path, two_objects, "geometric", every_trial("success", "screwdriver", "red_mug") | {"red_mug-2": "failure:slipped"}
    )
    third = make_session(tmp_path, two_objects, "grconvnet", every_trial("failure:missed", "screwdriver", "red_mug"))
    comparison = compare([first, second, third])
    assert [c.label for c in comparison.columns] == [f"geometric ({first.name})", f"geometric ({second.name})", "grconvnet"]
    assert comparison.object_names() == ["screwdriver", "red_mug"]
    tallies = [(t.successes, t.trials) for t in (comparison.per_object(c, "red_mug") for c in comparison.columns)]
    assert tallies == [(0, 5), (4, 5), (0, 5)]
    assert [(t.successes, t.trials) for t in map(comparison.overall, comparison.columns)] == [(5, 10), (9, 10), (0, 10)]
    assert comparison.failure_reasons() == {"missed": [0, 0, 10], "no_grasp": [5, 0, 0], "slipped": [0, 1, 0]}
    assert comparison.notes == []
    text = format_report(comparison)
    overall = next(line for line in text.splitlines() if line.startswith("grconvnet ") and "%" in line)
    assert overall.split()[1:] == ["0.00%", "(0/10)", "[0.0%,", "27.8%]"]
    assert "red_mug" in text and "no_grasp" in text


def test_different_object_files_compare_only_the_trials_they_share(tmp_path: Path, two_objects: Path, household_doc: dict) -> None:
    doc = yaml.safe_load(two_objects.read_text())
    doc["objects"][1]["placements"][2]["x"] += 0.02  # red_mug-3 stands elsewhere
    doc["objects"].append(next(o for o in household_doc["objects"] if o["name"] == "apple"))
    moved = tmp_path / "moved.yaml"
    moved.write_text(yaml.safe_dump(doc, sort_keys=False))
    first = make_session(tmp_path, two_objects, "geometric", every_trial("success", "screwdriver", "red_mug"))
    second = make_session(tmp_path, moved, "grconvnet", every_trial("failure", "screwdriver", "red_mug", "apple"))
    comparison = compare([first, second])
    ids = [t.trial_id for t in comparison.trials]
    assert len(ids) == 9 and "red_mug-3" not in ids and not any(i.startswith("apple") for i in ids)
    assert [(t.successes, t.trials) for t in map(comparison.overall, comparison.columns)] == [(9, 9), (0, 9)]
    note = comparison.notes[0]
    assert "object files differ" in note and "9 trials they share" in note and "red_mug-3" in note and "apple-1" in note


def test_an_object_file_changed_since_is_matched_by_trial_id_and_said(tmp_path: Path, two_objects: Path) -> None:
    first = make_session(tmp_path, two_objects, "geometric", every_trial("success", "screwdriver"))
    two_objects.write_text(two_objects.read_text() + "\n# edited\n")
    second = make_session(tmp_path, two_objects, "grconvnet", every_trial("success", "screwdriver", "red_mug"))
    comparison = compare([first, second])
    assert {t.trial_id for t in comparison.trials} == set(every_trial("", "screwdriver"))
    assert any("has changed since" in note and first.name in note for note in comparison.notes)


def test_unfinished_and_resumed_sessions_count_their_finished_trials_and_say_so(tmp_path: Path, two_objects: Path) -> None:
    whole = make_session(tmp_path, two_objects, "geometric", every_trial("success", "screwdriver", "red_mug"))
    outcomes = every_trial("success", "screwdriver") | {"red_mug-1": "aborted:interrupted,failure:slipped", "red_mug-2": "success"}
    resumed = make_session(tmp_path, two_objects, "grconvnet", outcomes)
    cut = make_session(tmp_path, two_objects, "rtgrasp", {"screwdriver-1": "success", "screwdriver-2": "aborted:interrupted"})
    comparison = compare([whole, resumed, cut])
    _, column, last = comparison.columns
    assert (column.aborted, column.resumed) == (1, True)
    assert (last.aborted, last.resumed) == (1, False)
    assert [(t.successes, t.trials) for t in map(comparison.overall, comparison.columns)] == [(10, 10), (6, 7), (1, 1)]
    assert comparison.failure_reasons() == {"slipped": [0, 1, 0]}
    notes = "\n".join(comparison.notes)
    assert "grconvnet was interrupted once and resumed" in notes
    assert "grconvnet is unfinished: 7 of 10 trials finished" in notes
    assert "rtgrasp is unfinished: 1 of 10" in notes and "rtgrasp was interrupted" not in notes


def test_only_trials_every_plan_holds_are_compared_and_torn_lines_are_said(tmp_path: Path, two_objects: Path) -> None:
    whole = make_session(tmp_path, two_objects, "geometric", every_trial("success", "screwdriver", "red_mug"))
    short = make_session(tmp_path, two_objects, "grconvnet", every_trial("failure", "screwdriver"), limit=5, instruction_source="object")
    with open(short.journal.path, "ab") as handle:
        handle.write(b'{"trial": "red_mug-1", "status": "success"}\n')  # no checksum: not a record
    comparison = compare([whole, short])
    assert [t.trial_id for t in comparison.trials] == [f"screwdriver-{k}" for k in range(1, 6)]
    assert [(t.successes, t.trials) for t in map(comparison.overall, comparison.columns)] == [(5, 5), (0, 5)]
    notes = "\n".join(comparison.notes)
    assert f"{short.name} plans 5 (--limit 5)" in notes and "only the 5 trials every one planned are compared" in notes
    assert "grconvnet: 1 journal line(s) are not intact records" in notes and "line 6" in notes
    assert "instructions from different sources (object, task" in notes
    assert "unfinished" not in notes
    alike = make_session(tmp_path, two_objects, "rtgrasp", every_trial("success", "screwdriver"), limit=5)
    assert compare([short, alike]).notes[0] == "the sessions plan 5 of the 10 trials of their object file"


def test_the_csv_holds_the_table(tmp_path: Path, two_objects: Path) -> None:
    first = make_session(
        tmp_path, two_objects, "geometric", every_trial("success", "screwdriver") | {"red_mug-1": "success", "red_mug-2": "failure"}
    )
    second = make_session(tmp_path, two_objects, "grconvnet", every_trial("failure", "screwdriver"))
    comparison = compare([first, second])
    rows = list(csv.reader(write_csv(comparison, tmp_path / "report.csv").open()))
    assert rows[0] == ["object", "geometric successes", "geometric trials", "grconvnet successes", "grconvnet trials"]
    assert rows[1:] == [["screwdriver", "5", "5", "0", "5"], ["red_mug", "1", "2", "0", "0"], [ALL_OBJECTS, "6", "7", "0", "5"]]


def test_bad_input_is_refused_with_what_to_pass(tmp_path: Path, two_objects: Path) -> None:
    with pytest.raises(SessionError, match="no session folders given"):
        open_sessions([])
    with pytest.raises(SessionError, match="not a session folder"):
        open_sessions([tmp_path / "nowhere"])
    session = make_session(tmp_path / "logs", two_objects, "geometric", {})
    with pytest.raises(SessionError, match=f"holds 1 session folder; pass them instead, e.g. {session.path}"):
        open_sessions([tmp_path / "logs"])
    with pytest.raises(SessionError, match="given twice"):
        open_sessions([session.path, session.path])


def test_a_model_session_is_named_by_the_model_it_loaded(tmp_path: Path, two_objects: Path) -> None:
    shipped = {"predictor": {"type": "rtgrasp", "model": "/repo/models/rt-sim-tiny"}}
    trained = {"predictor": {"type": "rtgrasp", "model": "/runs/run-no-reasoning-a-s0/model"}}
    sessions = [
        make_session(tmp_path / name, two_objects, "rtgrasp", every_trial("success", "screwdriver"), workcell=workcell)
        for name, workcell in (("a", shipped), ("b", trained))
    ]
    comparison = compare(sessions)
    assert [c.label for c in comparison.columns] == ["rtgrasp rt-sim-tiny", "rtgrasp run-no-reasoning-a-s0"]


def _with_parts(logs: Path, objects_path: Path, predictor: str, outcomes: dict[str, str], held: dict[str, list[str]]) -> SessionDir:
    """A made session whose records carry ``target_part`` (the mug's handle) and, for the trials in
    ``held``, the ``held_parts`` a simulated run records."""
    made = make_session(logs / "made", objects_path, predictor, {})
    session = SessionDir.create(logs, objects_path.stem, dict(made.meta))
    for trial_id, outcome in outcomes.items():
        status, _, reason = outcome.partition(":")
        name = trial_id.rsplit("-", 1)[0]
        session.journal.append(
            TrialRecord(
                trial_id,
                Status(status),
                Reason(reason or ("lifted" if status == "success" else "missed")),
                object=name,
                placement=int(trial_id.rsplit("-", 1)[1]),
                target_part="handle" if name == "red_mug" else None,
                held_parts=tuple(held[trial_id]) if trial_id in held else None,
            )
        )
    return session


def test_the_report_counts_the_successes_held_by_the_named_part_with_an_interval(tmp_path: Path, two_objects: Path) -> None:
    outcomes = every_trial("success", "screwdriver", "red_mug") | {"red_mug-5": "failure:slipped"}
    held = {f"red_mug-{k}": ["handle"] for k in (1, 2)} | {"red_mug-3": ["body", "handle"], "red_mug-4": ["body"], "red_mug-5": ["handle"]}
    sim = _with_parts(tmp_path / "sim", two_objects, "geometric", outcomes, held | {f"screwdriver-{k}": ["handle"] for k in range(1, 6)})
    hardware = _with_parts(tmp_path / "hw", two_objects, "grconvnet", every_trial("success", "screwdriver", "red_mug"), {})
    comparison = compare([sim, hardware])
    sim_column, hw_column = comparison.columns
    tally = comparison.by_named_part(sim_column)
    assert (tally.successes, tally.trials) == (3, 5), "a slipped grasp on the handle and a lift by the body do not count"
    assert comparison.by_named_part(hw_column) is None, "without recorded contacts the figure is absent, not guessed"
    assert comparison.part_objects() == ["red_mug"]
    no_hold = _with_parts(
        tmp_path / "nohold",
        two_objects,
        "geometric",
        outcomes | every_trial("failure:no_grasp", "red_mug"),
        {f"screwdriver-{k}": ["handle"] for k in range(1, 6)},
    )
    tally = compare([no_hold]).by_named_part(compare([no_hold]).columns[0], "red_mug")
    assert (tally.successes, tally.trials) == (0, 5), "trials that never reached the hold count, as not held"
    text = format_report(comparison)
    assert "Held by the named part" in text and "red_mug (handle)" in text
    line = next(line for line in text.splitlines() if line.startswith(sim_column.label) and "60.00%" in line)
    low, high = wilson_interval(3, 5)
    assert f"[{100 * low:.1f}%, {100 * high:.1f}%]" in line
    assert "n/a (no contacts recorded)" in text
    mug_row = next(line for line in text.splitlines() if line.startswith("red_mug (handle)"))
    assert f"3/5 [{100 * low:.1f}%, {100 * high:.1f}%]" in mug_row, "per object, with its interval too"


def _attempts_session(logs: Path, objects_path: Path, predictor: str, trials: dict[str, list[str]]) -> SessionDir:
    """A session of ``run --attempts 3`` whose records end as their last attempt: ``trial id -> [attempt statuses]``."""
    session = make_session(logs, objects_path, predictor, {}, attempts=3)
    for trial_id, statuses in trials.items():
        attempts = tuple(
            AttemptRecord(k, Status(s), Reason.LIFTED if s == "success" else Reason.MISSED) for k, s in enumerate(statuses, start=1)
        )
        session.journal.append(
            TrialRecord(
                trial_id,
                attempts[-1].status,
                attempts[-1].reason,
                object=trial_id.rsplit("-", 1)[0],
                placement=int(trial_id.rsplit("-", 1)[1]),
                attempts_allowed=3,
                attempts=attempts,
            )
        )
    return session


def test_the_report_gives_success_at_the_first_attempt_and_within_the_attempts(tmp_path: Path, two_objects: Path) -> None:
    first = _attempts_session(
        tmp_path,
        two_objects,
        "rtgrasp",
        {
            "screwdriver-1": ["success"],
            "screwdriver-2": ["failure", "success"],
            "screwdriver-3": ["failure", "failure", "success"],
            "screwdriver-4": ["failure", "failure", "failure"],
            "screwdriver-5": ["success"],
        },
    )
    second = _attempts_session(tmp_path, two_objects, "rtgrasp", {f"screwdriver-{k}": ["failure", "success"] for k in range(1, 6)})
    once = make_session(tmp_path, two_objects, "geometric", every_trial("success", "screwdriver") | {"screwdriver-2": "failure"})
    comparison = compare([first, second, once])
    tallies = [comparison.by_attempt(c) for c in comparison.columns]
    assert [(t.first.successes, t.within.successes, t.within.trials, t.allowed) for t in tallies] == [
        (2, 4, 5, 3),
        (0, 5, 5, 3),
        (4, 4, 5, 1),
    ]
    overall = comparison.by_attempt_overall()
    assert (overall.first.successes, overall.within.successes, overall.first.trials) == (6, 13, 15)
    lines = format_report(comparison).splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("Attempts"))
    rows = {line.split("  ")[0]: line.split() for line in lines[start + 2 : start + 6]}
    label = comparison.columns[0].label
    assert rows[label][-9:] == ["3", "40.00%", "(2/5)", "[11.8%,", "76.9%]", "80.00%", "(4/5)", "[37.6%,", "96.4%]"]
    assert rows["all sessions"][-9:] == ["1-3", "40.00%", "(6/15)", "[19.8%,", "64.3%]", "86.67%", "(13/15)", "[62.1%,", "96.3%]"]
    assert rows["geometric"][-9:] == ["1", "80.00%", "(4/5)", "[37.6%,", "96.4%]", "80.00%", "(4/5)", "[37.6%,", "96.4%]"]


def test_sessions_of_one_attempt_get_no_attempts_table(tmp_path: Path, two_objects: Path) -> None:
    session = make_session(tmp_path, two_objects, "geometric", every_trial("success", "screwdriver"))
    comparison = compare([session])
    assert not comparison.has_attempts()
    assert "Attempts" not in format_report(comparison)


def test_sessions_run_on_other_machines_or_software_are_said_apart_from_the_host_name(tmp_path: Path, two_objects: Path) -> None:
    here = {"host": "lab-1", "cpu": "AMD EPYC", "logical_cpus": 2, "packages": {"torch": "2.13.0"}, "omp_num_threads": "1"}
    first = make_session(tmp_path, two_objects, "geometric", every_trial("success", "screwdriver"), machine=here)
    renamed = make_session(tmp_path, two_objects, "grconvnet", every_trial("success", "screwdriver"), machine=here | {"host": "lab-2"})
    old = make_session(tmp_path, two_objects, "rtgrasp", every_trial("success", "screwdriver"))  # recorded before session.json held it
    assert not [note for note in compare([first, renamed, old]).notes if "another machine" in note]
    other = make_session(
        tmp_path, two_objects, "grconvnet", every_trial("success", "screwdriver"), machine=here | {"packages": {"torch": "2.12.0"}}
    )
    (note,) = [note for note in compare([first, old, other]).notes if "another machine" in note]
    assert note.startswith("grconvnet ran on another machine or software than geometric (packages.torch differ: ")
    assert "torch 2.12.0 against AMD EPYC, 2 logical CPUs, OMP_NUM_THREADS=1; torch 2.13.0" in note
    assert "another machine" in format_report(compare([first, other]))
