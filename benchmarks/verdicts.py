"""Two sessions of the same trials, trial by trial: which verdicts changed, and the honest judge's checks.

    python benchmarks/verdicts.py BEFORE_SESSION AFTER_SESSION [--markdown]

Prints each session's success count, the successes held by the object's ``target_part`` (where
the session recorded ``held_parts``), every trial whose status or reason differs with both
details, how many shared trials have the same grasp (prediction and planned grasp) and the same
whole record but its stage times and when it was written (a refactor that changes nothing keeps
all of them), and, for the second session, whether any success has fingers past the stroke or a
sink deeper than the bound (there should be none: the judge refuses them).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.trial_record import TrialRecord, record_to_mapping
from rtgrasp_robot.reports.comparison import compare
from rtgrasp_robot.sim.hand_rules import SINK_BOUND_M, STROKE_M, STROKE_TOLERANCE_M

TIMES = ("durations_s", "finished_at")
"""The fields of a record that differ between two runs of the same trials however alike they are."""


def finished(path: Path) -> dict[str, TrialRecord]:
    """The last finished record of each trial of a session."""
    return SessionDir.open(path).journal.read().finished()


def held_by_part(path: Path) -> tuple[int, int] | None:
    """Successes held by the target part, of the trials whose object names one, as ``report`` counts
    them (``None``: the session recorded no parts)."""
    comparison = compare([SessionDir.open(path)])
    tally = comparison.by_named_part(comparison.columns[0])
    return None if tally is None else (tally.successes, tally.trials)


def dishonest(records: dict[str, TrialRecord]) -> list[str]:
    """Successes whose fingers went past the stroke or sank deeper than the bound."""
    bad = []
    for trial, r in records.items():
        width, sink = (r.hand.max_width_m, r.hand.max_sink_m) if r.hand is not None else (None, None)
        if r.succeeded and ((width is not None and width > STROKE_M + STROKE_TOLERANCE_M) or (sink or 0.0) > SINK_BOUND_M):
            bad.append(f"{trial}: width {width}, sink {sink}")
    return bad


def alike(before: TrialRecord, after: TrialRecord) -> tuple[bool, bool]:
    """Whether two records of a trial hold the same grasp, and the same record but its times."""
    grasp = (before.prediction, before.grasp_base) == (after.prediction, after.grasp_base)
    b, a = record_to_mapping(before), record_to_mapping(after)
    return grasp, {k: v for k, v in b.items() if k not in TIMES} == {k: v for k, v in a.items() if k not in TIMES}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path, help="the first session folder")
    parser.add_argument("after", type=Path, help="the second session folder, of the same trials")
    parser.add_argument("--markdown", action="store_true", help="the changed trials as a Markdown table")
    args = parser.parse_args(argv)
    before, after = finished(args.before), finished(args.after)
    for name, records, path in (("before", before, args.before), ("after", after, args.after)):
        wins = sum(r.succeeded for r in records.values())
        part = held_by_part(path)
        part_text = "no parts recorded" if part is None else f"{part[0]}/{part[1]} held by the named part"
        print(f"{name}: {wins}/{len(records)} success; {part_text}")
    changed = [t for t in after if t in before and (before[t].status, before[t].reason) != (after[t].status, after[t].reason)]
    shared = [t for t in after if t in before]
    print(f"{len(changed)} of {len(shared)} shared trials changed verdict")
    same = [alike(before[t], after[t]) for t in shared]
    print(
        f"the same grasp: {sum(g for g, _ in same)} of {len(shared)}; the same record but its times: {sum(r for _, r in same)} of {len(shared)}"
    )
    if args.markdown:
        print("\n| trial | before | after | after's detail |\n| --- | --- | --- | --- |")
    for t in changed:
        b, a = before[t], after[t]
        if args.markdown:
            print(f"| {t} | {b.status} ({b.reason}) | {a.status} ({a.reason}) | {a.detail[:150]} |")
        else:
            print(f"  {t}: {b.status}/{b.reason} -> {a.status}/{a.reason}: {a.detail[:150]}")
    bad = dishonest(after)
    print(f"successes past the stroke or the sink bound in 'after': {len(bad)}")
    for line in bad:
        print(f"  {line}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
