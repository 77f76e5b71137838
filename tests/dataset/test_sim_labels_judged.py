"""One judge for labels and outcomes: a grasp ``dataset sim`` labels positive is one the honest
judge accepts when the simulated hand makes it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rtgrasp_robot.dataset.sim_catalogue import make_object
from rtgrasp_robot.dataset.sim_grasps import object_grasps
from rtgrasp_robot.objects.object_set import Placement
from rtgrasp_robot.record.outcome import Reason
from tests.sim.test_hand_rules import grasp, judge

FAMILIES = ("mug", "bowl", "box", "can", "screwdriver", "tape")


@pytest.mark.parametrize("family", FAMILIES)
def test_a_positive_label_is_a_grasp_the_judge_accepts(sim_cell, family: str) -> None:
    rng = np.random.default_rng(7)
    obj = make_object(family, f"probe_{family}", rng)
    positives = object_grasps(obj, rng).positives
    assert positives, f"the {family} drew no positive"
    spec = dataclasses.replace(obj.spec, placements=(Placement(x=0.0, y=0.0, yaw=0.3),))
    g = positives[len(positives) // 2]
    width, snapshot, lift = grasp(sim_cell, spec, g.centre_xy_m, g.closing_yaw_rad, g.tcp_z_m, placement=spec.placements[0])
    _status, reason, detail = judge(width, snapshot, lift)
    assert reason is not Reason.IMPOSSIBLE_GRASP, f"{family}: the label's grasp is refused: {detail}"
    assert reason is Reason.LIFTED, f"{family}: {reason} {detail}"
