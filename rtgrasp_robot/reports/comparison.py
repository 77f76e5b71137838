"""Sessions side by side: the paper's Table II (success per method) and its per-object results.

A comparison counts each session's *finished* trials (success or failure; an aborted attempt is
left out, and a trial run again after a resume counts by its finished run), and only the trials
every session planned alike: in its plan (``session.json``), and the same object (shape, mass,
colour, instruction) in the same placement. Where the object files or the plans differ, the
trials they do not share are left out and a note says so; so are journal lines that are not
intact records.
"""

from __future__ import annotations

import csv
import math
from collections import Counter
from dataclasses import dataclass, fields
from pathlib import Path, PurePath
from typing import Any

from rtgrasp_robot.errors import ConfigError, SessionError
from rtgrasp_robot.record.journal import SESSION_FILE, SessionDir
from rtgrasp_robot.record.machine import MACHINE_KEY, describe, differences
from rtgrasp_robot.record.outcome import Reason, Status
from rtgrasp_robot.record.trial_record import TrialRecord

WILSON_Z_95 = 1.959964
ALL_SESSIONS = "all sessions"
NOTE_LIST_MAX = 6
ALL_OBJECTS = "all objects"  # the CSV's total row; object names have no spaces


@dataclass(frozen=True)
class PlannedTrial:
    """One trial of a session's object file.

    Attributes:
        trial_id: ``<object>-<placement>``.
        object_name: The object.
        signature: The object (without its other placements) and this placement; ``None`` when
            the object file is not available as recorded, so the trial can be matched by id only.
    """

    trial_id: str
    object_name: str
    signature: tuple[Any, ...] | None


@dataclass(frozen=True)
class Tally:
    """Successes out of finished trials, with a 95% Wilson score interval.

    Attributes:
        successes: Successful trials.
        trials: Finished trials.
    """

    successes: int
    trials: int

    @property
    def rate(self) -> float | None:
        """The success rate in [0, 1], or ``None`` without trials."""
        return self.successes / self.trials if self.trials else None

    @property
    def interval(self) -> tuple[float, float] | None:
        """The 95% Wilson score interval of the rate, or ``None`` without trials."""
        return wilson_interval(self.successes, self.trials)


@dataclass(frozen=True)
class AttemptTallies:
    """Success at the first attempt and within the attempts allowed (``run --attempts``).

    Attributes:
        first: Trials lifted at their first attempt, out of the finished trials.
        within: Trials lifted at any attempt, out of the same trials.
        allowed: The most attempts a trial was allowed.
        fewest: The fewest (below ``allowed`` where sessions of different ``--attempts`` are pooled).
    """

    first: Tally
    within: Tally
    allowed: int
    fewest: int

    def allowed_text(self) -> str:
        """The attempts allowed, as the report shows them: ``3``, or ``1-3`` for pooled sessions that differ."""
        return str(self.allowed) if self.fewest == self.allowed else f"{self.fewest}-{self.allowed}"


def attempt_tallies(records: list[TrialRecord]) -> AttemptTallies:
    """First-attempt and within-N success of finished trial records."""
    allowed = [r.attempts_given for r in records] or [1]
    first = sum(r.first_attempt_succeeded for r in records)
    within = sum(r.succeeded for r in records)
    return AttemptTallies(Tally(first, len(records)), Tally(within, len(records)), max(allowed), min(allowed))


@dataclass
class Column:
    """One session in the comparison.

    Attributes:
        session: The session folder.
        label: Its column heading: the method, with the folder's name when two sessions share it.
        method: The predictor named in ``session.json``.
        finished: The last finished record of each compared trial, by trial id.
        aborted: Aborted attempts in its journal (interrupted, or a lost connection).
        resumed: Whether it went on after an aborted attempt.
    """

    session: SessionDir
    label: str
    method: str
    finished: dict[str, TrialRecord]
    aborted: int
    resumed: bool


@dataclass
class Comparison:
    """Sessions compared over the trials they share.

    Attributes:
        columns: One per session, in the order given.
        trials: The compared trials, in object-file order.
        notes: What the reader must know: trials left out, unfinished or resumed sessions.
    """

    columns: list[Column]
    trials: list[PlannedTrial]
    notes: list[str]

    def object_names(self) -> list[str]:
        """The compared objects that some session finished a trial of, in object-file order."""
        done = {t.object_name for t in self.trials if any(t.trial_id in c.finished for c in self.columns)}
        return [name for name in dict.fromkeys(t.object_name for t in self.trials) if name in done]

    def per_object(self, column: Column, object_name: str) -> Tally:
        """A session's finished trials of one object."""
        records = [column.finished[t.trial_id] for t in self.trials if t.object_name == object_name and t.trial_id in column.finished]
        return Tally(sum(r.succeeded for r in records), len(records))

    @staticmethod
    def overall(column: Column) -> Tally:
        """A session's compared finished trials."""
        return Tally(sum(r.succeeded for r in column.finished.values()), len(column.finished))

    def by_named_part(self, column: Column, object_name: str | None = None) -> Tally | None:
        """A session's finished trials of the objects that name a ``target_part`` (of one object,
        with ``object_name``), and how many of them lifted it held by that part.

        Returns:
            The tally, or ``None`` where no trial of the session recorded the parts it held
            (hardware, or journals written before the parts were recorded); a trial that ended
            before its hold counts as not held.
        """
        if not any(r.held_parts is not None for r in column.finished.values()):
            return None
        records = [r for r in column.finished.values() if r.target_part and (object_name is None or r.object_name == object_name)]
        return Tally(sum(r.held_by_target_part() for r in records), len(records))

    def part_objects(self) -> list[str]:
        """The compared objects whose trials name a ``target_part``, in object-file order."""
        named = {r.object_name for c in self.columns for r in c.finished.values() if r.target_part}
        return [name for name in self.object_names() if name in named]

    def has_attempts(self) -> bool:
        """Whether some compared session allowed a trial more than one attempt."""
        return any(attempt_tallies(list(c.finished.values())).allowed > 1 for c in self.columns)

    @staticmethod
    def by_attempt(column: Column) -> AttemptTallies:
        """A session's compared trials lifted at the first attempt and within its attempts."""
        return attempt_tallies(list(column.finished.values()))

    def by_attempt_overall(self) -> AttemptTallies:
        """Every compared session's trials together."""
        return attempt_tallies([r for c in self.columns for r in c.finished.values()])

    def failure_reasons(self) -> dict[Reason, list[int]]:
        """Failure counts by reason, one count per column, the most frequent reason first."""
        counts = [Counter(r.reason for r in c.finished.values() if not r.succeeded) for c in self.columns]
        total = sum(counts, Counter())
        return {reason: [c[reason] for c in counts] for reason, _ in total.most_common()}


@dataclass(frozen=True)
class OfflineColumn:
    """A predictor run offline on a session's logged crops (``reevaluate``'s ``reevaluation.csv``).

    Attributes:
        label: Its column heading: the predictor, marked offline.
        session: The session whose crops it ran on.
        lifted: Per object (and :data:`ALL_OBJECTS`), new grasps that match an executed grasp that
            lifted the object, out of those grasps.
        failed: The same for executed grasps that failed on the object, over all objects.
    """

    label: str
    session: str
    lifted: dict[str, Tally]
    failed: Tally


REEVALUATION_COLUMNS = ("session", "predictor", "object", "lifted", "lifted_matched", "failed", "failed_matched")


def read_reevaluation(path: Path) -> OfflineColumn:
    """Read ``reevaluate``'s CSV (or the folder holding ``reevaluation.csv``).

    Raises:
        ConfigError: The file is missing or not a reevaluation.
    """
    path = Path(path) / "reevaluation.csv" if Path(path).is_dir() else Path(path)
    try:
        rows = list(csv.DictReader(path.read_text(encoding="utf-8").splitlines()))
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(
            str(path), "--reevaluation", f"cannot be read ({getattr(err, 'strerror', None) or err}); pass a folder that `reevaluate` wrote"
        ) from None
    if not rows or any(key not in rows[0] for key in REEVALUATION_COLUMNS) or rows[-1]["object"] != ALL_OBJECTS:
        raise ConfigError(
            str(path),
            "--reevaluation",
            f"is not a reevaluation (columns {', '.join(REEVALUATION_COLUMNS)}); pass a folder that `reevaluate` wrote",
        )
    short = next((number for number, row in enumerate(rows, start=2) if None in row.values() or None in row), None)
    if short is not None:
        raise ConfigError(
            str(path),
            "--reevaluation",
            f"line {short} does not hold the {sum(k is not None for k in rows[0])} columns of its header; pass a folder that `reevaluate` wrote",
        )
    try:
        lifted = {row["object"]: Tally(int(row["lifted_matched"]), int(row["lifted"])) for row in rows}
        failed = Tally(int(rows[-1]["failed_matched"]), int(rows[-1]["failed"]))
    except (ValueError, TypeError) as err:  # a short row reads its missing cells as None
        raise ConfigError(str(path), "--reevaluation", f"holds a count that is missing or not a whole number ({err})") from None
    for name, tally in [*lifted.items(), (f"{ALL_OBJECTS} (failed)", failed)]:
        if not 0 <= tally.successes <= tally.trials:
            raise ConfigError(
                str(path),
                "--reevaluation",
                f"{name}: {tally.successes} matches of {tally.trials} trials is not a count; pass a folder that `reevaluate` wrote",
            )
    return OfflineColumn(f"{rows[0]['predictor']} offline", rows[0]["session"], lifted, failed)


def wilson_interval(successes: int, trials: int, z: float = WILSON_Z_95) -> tuple[float, float] | None:
    """The Wilson score interval of a binomial proportion.

    Args:
        successes: Successes, ``0 <= successes <= trials``.
        trials: Trials.
        z: The normal quantile (1.96 for 95%).

    Returns:
        ``(low, high)`` in [0, 1], or ``None`` when ``trials`` is 0.

    Raises:
        ValueError: Counts out of range.
    """
    if trials < 0 or not 0 <= successes <= max(trials, 0):
        raise ValueError(f"need 0 <= successes <= trials, got {successes}/{trials}")
    if trials == 0:
        return None
    p = successes / trials
    scale = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / scale
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / scale
    return max(0.0, centre - half), min(1.0, centre + half)


def open_sessions(paths: list[Path]) -> list[SessionDir]:
    """Open every session folder.

    Raises:
        SessionError: No folder, one named twice, or one that is not a session.
    """
    if not paths:
        raise SessionError("no session folders given; pass one or more folders under logs/ that `run` wrote")
    seen: set[Path] = set()
    sessions = []
    for path in paths:
        resolved = Path(path).resolve()
        if resolved in seen:
            raise SessionError(f"'{path}' is given twice; pass each session once")
        seen.add(resolved)
        if Path(path).is_dir() and not (Path(path) / SESSION_FILE).is_file():
            inner = sorted(p.name for p in Path(path).iterdir() if (p / SESSION_FILE).is_file())
            if inner:
                raise SessionError(
                    f"'{path}' is not a session folder (no {SESSION_FILE}) but holds {len(inner)} session folder{'s' * (len(inner) > 1)}; "
                    f"pass them instead, e.g. {Path(path) / inner[0]}"
                )
        sessions.append(SessionDir.open(Path(path)))
    return sessions


def compare(sessions: list[SessionDir]) -> Comparison:
    """Put sessions side by side over the trials they share.

    Args:
        sessions: Open session folders (see :func:`open_sessions`).

    Returns:
        The comparison, with its notes.
    """
    notes: list[str] = []
    trials = _planned_everywhere(sessions, _shared_trials(sessions, notes), notes)
    shared = {t.trial_id for t in trials}
    sources = {str(s.meta.get("instruction_source", "task")) for s in sessions}
    if len(sources) > 1:
        notes.append(
            f"the sessions gave the predictor instructions from different sources ({', '.join(sorted(sources))}; see run --instruction-source)"
        )
    labels = _labels(sessions)
    notes.extend(_machine_notes(sessions, labels))
    columns = []
    for session, label in zip(sessions, labels):
        readout = session.journal.read()
        records = readout.records
        finished = {k: r for k, r in readout.finished().items() if k in shared}
        aborted_at = [i for i, r in enumerate(records) if r.status is Status.ABORTED]
        column = Column(session, label, _method(session), finished, len(aborted_at), bool(aborted_at) and aborted_at[-1] < len(records) - 1)
        columns.append(column)
        if readout.skipped:
            notes.append(f"{label}: {len(readout.skipped)} journal line(s) are not intact records and are left out ({readout.skipped[0]})")
        notes.extend(_session_notes(column, len(trials)))
    return Comparison(columns, trials, notes)


def _method(session: SessionDir) -> str:
    """The predictor named in ``session.json``, with the model folder it loaded, if any (a run's
    ``model/`` or ``merged/`` folder goes by its run's name)."""
    method = str(session.meta.get("predictor") or "unknown")
    predictor = (session.meta.get("workcell") or {}).get("predictor")
    model = predictor.get("model") if isinstance(predictor, dict) else None
    if not isinstance(model, str) or not model:
        return method
    folder = PurePath(model)
    return f"{method} {folder.parent.name if folder.name in ('model', 'merged') else folder.name}"


def _labels(sessions: list[SessionDir]) -> list[str]:
    methods = Counter(_method(s) for s in sessions)
    labels = [_method(s) if methods[_method(s)] == 1 else f"{_method(s)} ({s.name})" for s in sessions]
    if len(set(labels)) < len(labels):
        labels = [f"{_method(s)} ({s.path})" for s in sessions]
    return labels


def _plan(session: SessionDir) -> list[PlannedTrial] | None:
    """The trials of a session's object file, if that file is still there as recorded."""
    from rtgrasp_robot.objects.object_set import load_objects

    path = session.meta.get("objects_path")
    if not path or not Path(path).is_file():
        return None
    try:
        objects = load_objects(Path(path))
    except ConfigError:
        return None
    if objects.sha256 != session.meta.get("objects_sha256"):
        return None
    plan: list[PlannedTrial] = []
    for obj in objects.objects:
        spec = tuple(getattr(obj, f.name) for f in fields(obj) if f.name != "placements")
        plan.extend(PlannedTrial(f"{obj.name}-{k}", obj.name, spec + (p,)) for k, p in enumerate(obj.placements, start=1))
    return plan


def _journal_plan(sessions: list[SessionDir]) -> list[PlannedTrial]:
    """The trials some session of a group recorded, matched by id only."""
    seen: dict[str, PlannedTrial] = {}
    for session in sessions:
        for record in session.journal.records():
            seen.setdefault(record.trial, PlannedTrial(record.trial, record.object_name, None))
    return list(seen.values())


def _shared_trials(sessions: list[SessionDir], notes: list[str]) -> list[PlannedTrial]:
    """The trials planned alike in every session, in the first plan's order; notes say what was left out."""
    groups: dict[str, list[SessionDir]] = {}
    for session in sessions:
        groups.setdefault(str(session.meta.get("objects_sha256")), []).append(session)
    plans = []
    for group in groups.values():
        plan = _plan(group[0])
        if plan is None:
            plan = _journal_plan(group)
            notes.append(
                f"the object file of {', '.join(s.name for s in group)} ({group[0].meta.get('objects_path')}) is gone or "
                "has changed since: its trials are those its journal names, matched by object and placement number only"
            )
        plans.append(plan)
    if len(plans) == 1:
        return plans[0]
    others = [{t.trial_id: t.signature for t in plan} for plan in plans[1:]]
    every = [t for plan in plans for t in plan]
    shared = [
        t
        for t in plans[0]
        if all(
            t.trial_id in other and (t.signature is None or other[t.trial_id] is None or other[t.trial_id] == t.signature)
            for other in others
        )
    ]
    kept = {t.trial_id for t in shared}
    left_out = list(dict.fromkeys(t.trial_id for t in every if t.trial_id not in kept))
    if left_out:
        listed = ", ".join(left_out[:NOTE_LIST_MAX]) + (
            f" and {len(left_out) - NOTE_LIST_MAX} more" if len(left_out) > NOTE_LIST_MAX else ""
        )
        notes.append(
            f"the sessions' object files differ: only the {len(shared)} trials they share (same object in the same placement) "
            f"are compared; left out: {listed}"
        )
    else:
        notes.append("the sessions' object files differ in bytes but plan the same trials: all of them are compared")
    return shared


def _planned_everywhere(sessions: list[SessionDir], trials: list[PlannedTrial], notes: list[str]) -> list[PlannedTrial]:
    """The trials that every session's plan holds; a note names the plans that leave some out.

    Raises:
        SessionError: A ``session.json`` holds no valid plan.
    """
    plans = [{t.trial_id for t in trials} & set(s.plan.trial_ids) for s in sessions]
    kept = [t for t in trials if all(t.trial_id in plan for plan in plans)]
    if any(plan != plans[0] for plan in plans):
        each = [f"{s.name} plans {len(s.plan.trial_ids)}" + (f" (--limit {s.plan.limit})" if s.plan.limit else "") for s in sessions]
        notes.append(f"the sessions plan different trials ({'; '.join(each)}): only the {len(kept)} trials every one planned are compared")
    elif len(kept) < len(trials):
        notes.append(f"the sessions plan {len(kept)} of the {len(trials)} trials of their object file")
    return kept


def _machine_notes(sessions: list[SessionDir], labels: list[str]) -> list[str]:
    """A note for each session that ran on another machine or software than the first that
    recorded one (sessions recorded before ``session.json`` held its machine say nothing)."""
    recorded = [(label, s.meta[MACHINE_KEY]) for s, label in zip(sessions, labels) if isinstance(s.meta.get(MACHINE_KEY), dict)]
    if not recorded:
        return []
    (first_label, first), notes = recorded[0], []
    for label, machine in recorded[1:]:
        if changed := differences(first, machine):
            notes.append(
                f"{label} ran on another machine or software than {first_label} ({', '.join(changed)} differ: {describe(machine)} against "
                f"{describe(first)}): a learned model's greedy answers can flip on other floats, so its figures may move by a trial or two"
            )
    return notes


def _session_notes(column: Column, planned: int) -> list[str]:
    notes = []
    if column.resumed:
        times = "once" if column.aborted == 1 else f"{column.aborted} times"
        notes.append(
            f"{column.label} was interrupted {times} and resumed: aborted attempts are not counted, a trial run again counts by its finished run"
        )
    if len(column.finished) < planned:
        notes.append(f"{column.label} is unfinished: {len(column.finished)} of {planned} trials finished, and its figures count those")
    return notes


def _percent(tally: Tally) -> str:
    return "n/a" if tally.rate is None else f"{100 * tally.rate:.2f}% ({tally.successes}/{tally.trials})"


def _interval(tally: Tally) -> str:
    interval = tally.interval
    return "n/a" if interval is None else f"[{100 * interval[0]:.1f}%, {100 * interval[1]:.1f}%]"


def _table(header: list[str], rows: list[list[str]], left: int = 1) -> list[str]:
    """Columns padded to their widest cell: the first ``left`` aligned left, the others right."""
    widths = [max(len(row[i]) for row in [header] + rows) for i in range(len(header))]
    return [
        "  ".join(cell.ljust(w) if i < left else cell.rjust(w) for i, (cell, w) in enumerate(zip(row, widths))).rstrip()
        for row in [header] + rows
    ]


def format_report(comparison: Comparison, offline: list[OfflineColumn] | None = None) -> str:
    """Render the sessions, the per-object table, each method's success and the failure reasons.

    Args:
        comparison: What :func:`compare` returned.
        offline: Reevaluations to add as columns (matches of the lifted grasps, not successes).

    Returns:
        The report as text.
    """
    columns = comparison.columns
    lines = ["Sessions"]
    lines += _table(
        ["Method", "Folder", "Driver", "Camera", "Finished"],
        [
            [
                c.label,
                str(c.session.path),
                str(c.session.meta.get("driver")),
                str(c.session.meta.get("camera")),
                f"{len(c.finished)}/{len(comparison.trials)}",
            ]
            for c in columns
        ],
        left=4,
    )
    lines.append("")
    offline = offline or []
    per_object = [
        [name] + [_cell(comparison.per_object(c, name)) for c in columns] + [_cell(o.lifted.get(name, Tally(0, 0))) for o in offline]
        for name in comparison.object_names()
    ]
    lines += _table(["Object"] + [c.label for c in columns] + [o.label for o in offline], per_object)
    lines.append("")
    lines += _table(
        ["Method", "Success", "95% CI (Wilson)"],
        [[c.label, _percent(comparison.overall(c)), _interval(comparison.overall(c))] for c in columns],
    )
    if offline:
        lines.append("")
        lines.append(
            "Offline, on a session's logged crops (reevaluate): new grasps that match the executed grasps that lifted, and that failed"
        )
        lines += _table(
            ["Method", "Matches lifted", "Matches failed", "Session"],
            [[o.label, _percent(o.lifted[ALL_OBJECTS]), _percent(o.failed), o.session] for o in offline],
        )
        compared = {str(c.session.path.resolve()) for c in columns}
        lines += [
            f"  {o.label} ran on the crops of {o.session}, which is not among the compared sessions"
            for o in offline
            if o.session not in compared
        ]
    lines += _attempt_section(comparison)
    lines += _part_section(comparison)
    reasons = comparison.failure_reasons()
    lines.append("")
    if reasons:
        lines.append("Failures by reason")
        lines += _table(
            ["Reason"] + [c.label for c in columns], [[reason] + [str(n) for n in counts] for reason, counts in reasons.items()]
        )
    else:
        lines.append("Failures by reason: none")
    if comparison.notes:
        lines.append("")
        lines.append("Notes")
        lines += [f"- {note}" for note in comparison.notes]
    return "\n".join(lines)


def _cell(tally: Tally) -> str:
    return f"{tally.successes}/{tally.trials}" if tally.trials else "-"


def _attempt_section(comparison: Comparison) -> list[str]:
    """Success at the first attempt and within N, per session and overall, where some session allowed more than one."""
    if not comparison.has_attempts():
        return []
    rows = [(c.label, comparison.by_attempt(c)) for c in comparison.columns]
    if len(rows) > 1:
        rows.append((ALL_SESSIONS, comparison.by_attempt_overall()))
    lines = ["", "Attempts (run --attempts: after a failed grasp the model is told what happened and grasps again)"]
    lines += _table(
        ["Method", "Attempts", "First attempt", "95% CI (Wilson)", "Within the attempts", "95% CI (Wilson)"],
        [[label, t.allowed_text(), _percent(t.first), _interval(t.first), _percent(t.within), _interval(t.within)] for label, t in rows],
    )
    return lines


def _part_section(comparison: Comparison) -> list[str]:
    """The trials of objects held by one part: lifted and held by that part, overall and per object."""
    objects = comparison.part_objects()
    if not objects:
        return []
    columns = comparison.columns
    lines = ["", "Held by the named part (successes whose fingers held the object's target_part at the end of the hold)"]
    overall = [comparison.by_named_part(c) for c in columns]
    lines += _table(
        ["Method", "By the named part", "95% CI (Wilson)"],
        [
            [c.label, "n/a (no contacts recorded)" if t is None else _percent(t), "n/a" if t is None else _interval(t)]
            for c, t in zip(columns, overall)
        ],
    )
    rows = []
    for name in objects:
        target = next(r.target_part for c in columns for r in c.finished.values() if r.object_name == name and r.target_part)
        tallies = [comparison.by_named_part(c, name) for c in columns]
        rows.append([f"{name} ({target})"] + ["n/a" if t is None else f"{_cell(t)} {_interval(t)}" for t in tallies])
    lines += [""] + _table(["Object (part)"] + [c.label for c in columns], rows)
    return lines


def write_csv(comparison: Comparison, path: Path, offline: list[OfflineColumn] | None = None) -> Path:
    """Write the per-object table: one row per object and an ``all objects`` row, two columns per session.

    Args:
        comparison: What :func:`compare` returned.
        path: The CSV file.
        offline: Reevaluations, two columns each: matches of the lifted grasps, and those grasps.

    Returns:
        ``path``.
    """
    header = ["object"]
    for column in comparison.columns:
        header += [f"{column.label} successes", f"{column.label} trials"]
    for extra in offline or []:
        header += [f"{extra.label} matches lifted", f"{extra.label} lifted"]
    rows = []
    for name in comparison.object_names() + [ALL_OBJECTS]:
        row: list[Any] = [name]
        for column in comparison.columns:
            tally = comparison.overall(column) if name == ALL_OBJECTS else comparison.per_object(column, name)
            row += [tally.successes, tally.trials]
        for extra in offline or []:
            tally = extra.lifted.get(name, Tally(0, 0))
            row += [tally.successes, tally.trials]
        rows.append(row)
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)
    return path
