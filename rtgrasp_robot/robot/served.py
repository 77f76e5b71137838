"""Compare the URDF a robot serves with the kinematic model the planner uses.

libfranka >= 0.15 robots serve their own URDF, and the bridge passes it on in its handshake. The
planner keeps its model (it carries the collision meshes and the SRDF pairs); before the first
motion the served kinematics must agree with it, or the session stops: a planner whose model is
not the arm's would check the wrong trajectories.
"""

from __future__ import annotations

import numpy as np

from rtgrasp_robot.errors import RobotModelMismatchError
from rtgrasp_robot.robot.model import RobotModel, _pinocchio

AGREEMENT_M = 1e-4
"""Largest flange position difference accepted between the two models [m]."""
SAMPLES = 50


def served_model_error_m(robot: RobotModel, urdf_text: str, *, samples: int = SAMPLES, seed: int = 0) -> float:
    """Largest distance between the flange (joint 7) positions of ``robot`` and of the served URDF
    over random in-limit configurations [m].

    Raises:
        RobotModelMismatchError: The served URDF does not parse or lacks the arm's joints.
    """
    pin = _pinocchio()
    try:
        served = pin.buildModelFromXML(urdf_text)
    except (RuntimeError, ValueError) as error:
        raise RobotModelMismatchError(robot.name, f"its URDF does not parse: {error}") from None
    ours, theirs, missing = [], [], []
    for i in range(1, 8):
        name = f"{robot.prefix}joint{i}"
        ours.append(robot.model.getJointId(name))
        # a robot names its joints without the description's prefix (joint1 for fr3_joint1)
        served_name = next((n for n in (name, f"joint{i}") if served.existJointName(n)), None)
        if served_name is None:
            missing.append(name)
        else:
            theirs.append(served.getJointId(served_name))
    if missing:
        raise RobotModelMismatchError(robot.name, f"its URDF has no joints {', '.join(missing)} (nor without the prefix)")
    served_data = served.createData()
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(samples):
        q = rng.uniform(robot.limits.q_min_rad, robot.limits.q_max_rad)
        q_served = pin.neutral(served)
        for k, joint in enumerate(theirs):
            q_served[served.joints[joint].idx_q] = q[k]
        pin.forwardKinematics(robot.model, robot.data, q)
        pin.forwardKinematics(served, served_data, q_served)
        worst = max(worst, float(np.linalg.norm(robot.data.oMi[ours[-1]].translation - served_data.oMi[theirs[-1]].translation)))
    return worst


def check_served_urdf(robot: RobotModel, urdf_text: str) -> float:
    """Refuse a robot whose served kinematics differ from the planner's model.

    Returns:
        The largest flange position difference seen [m].

    Raises:
        RobotModelMismatchError: It differs by more than :data:`AGREEMENT_M`, or is unusable.
    """
    error_m = served_model_error_m(robot, urdf_text)
    if error_m > AGREEMENT_M:
        raise RobotModelMismatchError(
            robot.name,
            f"its served URDF puts the flange up to {error_m * 1000:.1f} mm away from the planner's {robot.name} model "
            f"({robot.urdf_path}); set robot.model to the arm you have, or update the model",
        )
    return error_m
