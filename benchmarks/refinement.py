"""Where a model grasps, and what it lifts, before and after a refinement that names the object's part.

Every placement of the household objects that are held by one part (a mug by its handle, a bowl
by its rim, tools by their handles, scissors by a ring) runs twice through the trial loop with a
scripted operator (``run --operator-script``): once accepting the model's first answer, once
after the refinement ``grasp the <part> instead`` (``rtgrasp_robot.dataset.refinement``, its
first phrasing), answered with the whole conversation. Both grasps of the second run (its turns)
are deprojected from the crop ``run`` renders and put in the object's frame; a grasp lies on the
named part when the part's footprint is the nearest to it and within 10 mm (a bowl's rim: 45-75
mm from its axis). Success is the simulated lift, as in ``run``.

    MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python benchmarks/refinement.py --model models/rt-sim-tiny [--logs DIR]

These objects are test objects: nothing is tuned on them.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import rtgrasp_robot.workcell.backends  # noqa: F401 - fills the backend registries, as the command line does
from rtgrasp_robot.config.builtin import HOUSEHOLD_OBJECTS, builtin_file
from rtgrasp_robot.dataset.refinement import GRASPED_PART, PHRASINGS
from rtgrasp_robot.errors import NoDepthError
from rtgrasp_robot.objects.object_set import BoxPart, CylinderPart, ObjectSpec, PartSpec, TrialSpec, load_objects
from rtgrasp_robot.record.journal import SessionDir
from rtgrasp_robot.record.outcome import Status
from rtgrasp_robot.reports.comparison import wilson_interval
from rtgrasp_robot.rgbd import CropView, crop_frame
from rtgrasp_robot.trials.listing import all_trials
from rtgrasp_robot.trials.loop import TrialRunner
from rtgrasp_robot.trials.operator_script import OperatorScript, ScriptedOperator, ScriptedTrial
from rtgrasp_robot.trials.recovery import go_home
from rtgrasp_robot.workcell.build import build_workcell
from rtgrasp_robot.workcell.cell import Workcell
from rtgrasp_robot.workcell.schema import load_workcell

ON_PART_M = 0.010
"""How far outside a part's footprint a grasp centre may lie and still be on it [m]."""
RIM_M = (0.045, 0.075)
"""A bowl's rim: distances from its axis [m] (household's bowl is 65 mm in radius)."""
NAMED_PARTS: dict[str, tuple[int, ...]] = {
    "red_mug": (1,),
    "screwdriver": (0,),
    "scissors": (2, 3),
    "spoon": (0,),
    "wooden_spatula": (0,),
    "hairbrush": (0,),
}
"""Which of each object's parts (household.yaml's order) the refinement names."""


def footprint_distance_m(part: PartSpec, xy_m: np.ndarray) -> float:
    """Distance from a point of the object's xy plane to a part's footprint (0 inside) [m]."""
    d = np.abs(xy_m - np.array(part.pos[:2]))
    if isinstance(part, BoxPart):
        half = np.array(part.size[:2]) / 2
    elif isinstance(part, CylinderPart) and part.axis != "z":
        half = np.array([part.height / 2, part.radius] if part.axis == "x" else [part.radius, part.height / 2])
    else:
        return max(float(np.hypot(*d)) - part.radius, 0.0)
    return float(np.hypot(*np.maximum(d - half, 0.0)))


def on_named_part(obj: ObjectSpec, xy_m: np.ndarray) -> bool:
    """Whether a grasp centre in the object's frame lies on the part the refinement names."""
    if obj.category == "bowl":
        return RIM_M[0] <= float(np.hypot(*xy_m)) <= RIM_M[1]
    distances = [footprint_distance_m(part, xy_m) for part in obj.shape]
    nearest = int(np.argmin(distances))
    return nearest in NAMED_PARTS[obj.name] and distances[nearest] <= ON_PART_M


def grasp_in_object(cell: Workcell, crop, prediction, base_T_object: np.ndarray) -> np.ndarray | None:
    """The grasp centre in the object's xy plane [m], or ``None`` without depth there."""
    try:
        target = cell.deproject(prediction, crop)
    except NoDepthError:
        return None
    point = np.linalg.inv(base_T_object) @ np.append(target.surface_point_base_m, 1.0)
    return point[:2]


def hit(obj: ObjectSpec, xy_m: np.ndarray | None) -> int:
    """1 for a grasp on the named part, else 0 (also without depth at its centre)."""
    return int(xy_m is not None and on_named_part(obj, xy_m))


def scene(cell: Workcell, trial: TrialSpec) -> tuple[CropView, np.ndarray]:
    """The trial's crop, rendered as ``run`` renders it, and ``base_T_object``."""
    cell.world.place(trial.obj, trial.placement, cell.robot.fk(cell.driver.q_rad), cell.driver.gripper_width_m)
    cell.camera.prepare(trial)
    return crop_frame(cell.camera.capture(), cell.crop, cell.calibration.intrinsics), cell.world.object_pose()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, required=True, metavar="DIR")
    parser.add_argument("--objects", type=Path, default=builtin_file(HOUSEHOLD_OBJECTS))
    parser.add_argument("--logs", type=Path, default=None, metavar="DIR", help="keep the two sessions' logs here")
    args = parser.parse_args()

    config = load_workcell({"predictor": {"type": "rtgrasp", "model": str(args.model)}}, "<benchmark>")
    objects = load_objects(args.objects)
    chosen = [o for o in objects.objects if o.name in NAMED_PARTS or o.category == "bowl"]
    trials = [t for t in all_trials(objects) if t.obj in chosen]
    refine = OperatorScript(
        trials=tuple(ScriptedTrial(object=o.name, refinements=(PHRASINGS[0].format(part=GRASPED_PART[o.category]),)) for o in chosen)
    )
    quiet = {"say": lambda text: None}
    cell = build_workcell(config, "<benchmark>", chosen)
    rows: dict[str, list[int]] = {o.name: [0, 0, 0, 0, 0] for o in chosen}
    with tempfile.TemporaryDirectory() as tmp, cell.camera, cell.driver:
        logs = args.logs or Path(tmp)
        runners = [
            TrialRunner(cell, SessionDir.create(logs, name, {}), operator, interactive=True)
            for name, operator in (
                ("first-answer", ScriptedOperator(OperatorScript(), **quiet)),
                ("refined", ScriptedOperator(refine, **quiet)),
            )
        ]
        go_home(cell)
        for trial in trials:
            crop, base_T_object = scene(cell, trial)
            first, refined = (runner.run(trial) for runner in runners)
            # the journals' predictions are in the crop; an answer's text is in what the model saw,
            # which for a model trained on object windows is the window
            answered = [runner.session.journal.read().finished()[trial.trial_id].prediction for runner in runners]
            row = rows[trial.obj.name]
            row[0] += 1
            row[1] += hit(trial.obj, answered[0] and grasp_in_object(cell, crop, answered[0], base_T_object))
            row[2] += hit(trial.obj, answered[1] and grasp_in_object(cell, crop, answered[1], base_T_object))
            row[3] += first.status is Status.SUCCESS
            row[4] += refined.status is Status.SUCCESS
    print(f"{args.model}: grasp on the named part and lifted, first answer -> after 'grasp the <part> instead'")
    print(f"{'object':<16} {'on part':>15} {'lifted':>15}")
    for name, (n, *counts) in rows.items():
        print(f"{name:<16} {counts[0]:>6}/{n} -> {counts[1]}/{n} {counts[2]:>6}/{n} -> {counts[3]}/{n}")
    n, *totals = (sum(row[i] for row in rows.values()) for i in range(5))
    for label, before, after in (("on the named part", totals[0], totals[1]), ("lifted", totals[2], totals[3])):
        (lo0, hi0), (lo1, hi1) = wilson_interval(before, n), wilson_interval(after, n)
        print(
            f"{label}: {before}/{n} ({100 * before / n:.1f}%, 95% CI {100 * lo0:.1f}-{100 * hi0:.1f}%) -> "
            f"{after}/{n} ({100 * after / n:.1f}%, 95% CI {100 * lo1:.1f}-{100 * hi1:.1f}%)"
        )


if __name__ == "__main__":
    main()
