"""The same trials in two worlds (the MuJoCo world and the physics world): why each verdict differs.

    python benchmarks/worlds.py MUJOCO_SESSION PHYSICS_SESSION [--markdown]

For every trial that lifted in one world and not in the other, it names the first cause its
journals show, in this order:

1. ``driver``: the physics world's bridge refused or failed a motion (``driver_error``), most
   often because contact pushed the arm more than the bridge's start tolerance off its plan;
2. ``prediction``: the predictor answered another grasp (its centre moved by more than
   ``PREDICTION_TOLERANCE`` of the crop, or its angle by more than ``ANGLE_TOLERANCE_RAD``, or one
   world got no grasp): the two worlds render the scene differently, and the model sees that;
3. ``placement``: the same answer was deprojected to another grasp in the base frame (by more than
   ``POSITION_TOLERANCE_M`` or ``ANGLE_TOLERANCE_RAD``): the depth images differ;
4. ``hand``: the same grasp, held in one world and not the other: the hands differ (the MuJoCo
   world's hand against the FR3's fingers in franky-sim).

It prints the success of each world, the counts per cause, and each trial with both outcomes.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections import Counter
from enum import StrEnum
from pathlib import Path

from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.outcome import Reason
from rtgrasp_robot.record.trial_record import TrialRecord

PREDICTION_TOLERANCE = 0.02
"""The largest move of the predicted centre, as a fraction of the crop, that is the same answer."""
ANGLE_TOLERANCE_RAD = math.radians(10.0)
"""The largest turn of the predicted or planned grasp that is the same grasp [rad]."""
POSITION_TOLERANCE_M = 0.005
"""The largest move of the planned grasp in the base frame that is the same grasp [m]."""


class Cause(StrEnum):
    """Why a trial's verdict differs between the two worlds (see the module's docstring)."""

    DRIVER = "driver"
    PREDICTION = "prediction"
    PLACEMENT = "placement"
    HAND = "hand"


def _angle_apart_rad(a_rad: float, b_rad: float) -> float:
    """How far apart two closing directions are, which are the same every pi [rad]."""
    apart = abs(a_rad - b_rad) % math.pi
    return min(apart, math.pi - apart)


def same_prediction(a: TrialRecord, b: TrialRecord) -> bool:
    """Whether two records hold the same predicted grasp, within the tolerances."""
    if a.prediction is None or b.prediction is None:
        return a.prediction is None and b.prediction is None and a.reason == b.reason
    p, q = a.prediction, b.prediction
    return max(abs(p.x - q.x), abs(p.y - q.y)) <= PREDICTION_TOLERANCE and _angle_apart_rad(p.theta_rad, q.theta_rad) <= ANGLE_TOLERANCE_RAD


def same_placement(a: TrialRecord, b: TrialRecord) -> bool:
    """Whether two records planned the same grasp in the base frame, within the tolerances."""
    if a.grasp_base is None or b.grasp_base is None:
        return a.grasp_base is None and b.grasp_base is None
    p, q = a.grasp_base, b.grasp_base
    moved_m = math.dist((p.x_m, p.y_m, p.z_m), (q.x_m, q.y_m, q.z_m))
    return moved_m <= POSITION_TOLERANCE_M and _angle_apart_rad(p.yaw_rad, q.yaw_rad) <= ANGLE_TOLERANCE_RAD


def cause_of(mujoco: TrialRecord, physics: TrialRecord) -> Cause:
    """The first cause, in the module's order, of a verdict that differs between the worlds."""
    if physics.reason == Reason.DRIVER_ERROR:
        return Cause.DRIVER
    if not same_prediction(mujoco, physics):
        return Cause.PREDICTION
    if not same_placement(mujoco, physics):
        return Cause.PLACEMENT
    return Cause.HAND


def finished(path: Path) -> dict[str, TrialRecord]:
    """The last finished record of each trial of a session."""
    return SessionDir.open(path).journal.read().finished()


def differing(mujoco: dict[str, TrialRecord], physics: dict[str, TrialRecord]) -> list[tuple[str, Cause]]:
    """The shared trials that lifted in one world only, with their causes, in the physics journal's order."""
    return [(t, cause_of(mujoco[t], p)) for t, p in physics.items() if t in mujoco and mujoco[t].succeeded != p.succeeded]


def _outcome(record: TrialRecord) -> str:
    return f"{record.status} ({record.reason})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "sessions", type=Path, nargs=2, metavar=("MUJOCO", "PHYSICS"), help="the MuJoCo world's session folder, then the physics world's"
    )
    parser.add_argument("--markdown", action="store_true", help="the differing trials as a Markdown table")
    args = parser.parse_args(argv)
    mujoco, physics = (finished(path) for path in args.sessions)
    for name, records in (("MuJoCo", mujoco), ("physics", physics)):
        print(f"{name}: {sum(r.succeeded for r in records.values())}/{len(records)} lifted")
    found = differing(mujoco, physics)
    lifted_in = Counter("MuJoCo only" if mujoco[t].succeeded else "physics only" for t, _ in found)
    print(
        f"{len(found)} of {sum(t in mujoco for t in physics)} shared trials lifted in one world only: "
        + ", ".join(f"{n} {where}" for where, n in sorted(lifted_in.items()))
    )
    for cause, n in Counter(c for _, c in found).most_common():
        print(f"  {cause}: {n} ({', '.join(t for t, c in found if c == cause)})")
    if args.markdown:
        print("\n| trial | MuJoCo | physics | cause | physics' detail |\n| --- | --- | --- | --- | --- |")
    for trial, cause in found:
        m, p = mujoco[trial], physics[trial]
        if args.markdown:
            print(f"| {trial} | {_outcome(m)} | {_outcome(p)} | {cause} | {p.detail[:120]} |")
        else:
            print(f"  {trial}: MuJoCo {_outcome(m)}, physics {_outcome(p)}: {cause}: {p.detail[:120]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
