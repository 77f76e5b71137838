"""The end-of-session summary, in the paper's format: method, success % (k/n), per-object results."""

from __future__ import annotations

import sys
from collections import Counter
from collections.abc import Iterable

from rtgrasp_robot.record.trial_record import TrialRecord


def _marks() -> tuple[str, str]:
    encoding = (getattr(sys.stdout, "encoding", None) or "").lower()
    return ("✓", "✗") if "utf" in encoding else ("o", "x")


def format_summary(method: str, records: Iterable[TrialRecord], object_order: list[str], placements: int = 5) -> str:
    """Render the summary table.

    Args:
        method: The predictor's name, shown as the method.
        records: Journal records; only finished ones (success or failure) count.
        object_order: Object names in the order of the object file.
        placements: Placements per object.

    Returns:
        The table as text.
    """
    ok, bad = _marks()
    finished = {r.trial: r for r in records if r.finished}
    n = len(finished)
    k = sum(1 for r in finished.values() if r.succeeded)
    pct = 100.0 * k / n if n else 0.0
    name_w = max([len("Object")] + [len(o) for o in object_order])
    method_w = max(len("Method"), len(method))
    lines = [
        f"{'Method':<{method_w}}  Success",
        f"{method:<{method_w}}  {pct:.2f}% ({k}/{n})",
        "",
        f"{'Object':<{name_w}}  " + " ".join(f"{i:>2}" for i in range(1, placements + 1)) + "  Success",
    ]
    for name in object_order:
        cells, done, won = [], 0, 0
        for i in range(1, placements + 1):
            record = finished.get(f"{name}-{i}")
            if record is None:
                cells.append(" .")
                continue
            done += 1
            won += record.succeeded
            cells.append(f" {ok if record.succeeded else bad}")
        if done:
            lines.append(f"{name:<{name_w}}  " + " ".join(cells) + f"  {won}/{done}")
    reasons = Counter(r.reason for r in finished.values() if not r.succeeded)
    if reasons:
        lines.append("")
        lines.append("Failures by reason: " + ", ".join(f"{reason} {count}" for reason, count in reasons.most_common()))
    return "\n".join(lines)
