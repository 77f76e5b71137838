"""The arm in a trial log, read back with Rerun's own reader."""

from __future__ import annotations

import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from rtgrasp_robot.drivers.driver import ExecutionRecord, GripperEvent
from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.arm import ARM_PERIOD_S, PLANNED_FRAME_PREFIX, finger_samples, load_arm, thin
from rtgrasp_robot.record.reader import TrialReadout, read_trial_log
from rtgrasp_robot.record.trial_log import TrialLog
from rtgrasp_robot.robot.model import find_panda_urdf, load_robot
from tests.conftest import HOME_Q_RAD

POSITION_ATOL_M = 1e-5  # the log stores float32
ROTATION_ATOL = 1e-5
LINKS = [f"panda_link{k}" for k in range(8)] + ["panda_hand", "panda_leftfinger", "panda_rightfinger"]


def moved_q(n: int) -> np.ndarray:
    """``n`` samples from home to a configuration 0.3 rad away in every joint [rad]."""
    return HOME_Q_RAD + np.linspace(0.0, 0.3, n)[:, None] * np.array([1, -1, 1, 1, -1, 1, 1])


def write_trial(path: Path, robot, samples: int = 400) -> np.ndarray:
    """A trial that starts at home, moves for ``samples`` ms at 1 kHz and closes the gripper."""
    log = TrialLog(path, "thing-1", "test")
    log.robot(robot, HOME_Q_RAD, 0.08)
    times = 100.0 + np.arange(samples) * 0.001
    record = ExecutionRecord("home->pregrasp", times, moved_q(samples), completed=True)
    close = GripperEvent("grasp", times[-1] + 0.05, times[-1] + 0.25, 0.03, success=True)
    log.executed([record], [close])
    log.close()
    return times - times[0]


def transform(readout: TrialReadout, entity: str, row: int = -1) -> dict[str, tuple[str, np.ndarray]]:
    """Child frame to (parent frame, ``parent_T_child``) of one row of each joint at ``entity``."""
    out = {}
    for batch in readout.batches[entity]:
        columns = {name: batch.column(name).to_pylist() for name in batch.schema.names if name.startswith("Transform3D:")}
        rows = range(batch.num_rows) if entity.endswith("tf_static") else [range(batch.num_rows)[row]]
        for i in rows:
            T = np.eye(4)
            x, y, z, w = columns["Transform3D:quaternion"][i][0]
            T[:3, :3] = quaternion_matrix(x, y, z, w)
            T[:3, 3] = columns["Transform3D:translation"][i][0]
            out[columns["Transform3D:child_frame"][i][0]] = (columns["Transform3D:parent_frame"][i][0], T)
    return out


def quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def base_T(frame: str, tree: dict[str, tuple[str, np.ndarray]], root: str) -> np.ndarray:
    """Compose the logged transforms from ``root`` down to ``frame``."""
    T = np.eye(4)
    while frame != root:
        parent, parent_T_child = tree[frame]
        T = parent_T_child @ T
        frame = parent
    return T


@pytest.fixture(scope="module")
def panda():
    return load_robot("panda")


@pytest.fixture(scope="module")
def logged(tmp_path_factory, panda) -> tuple[TrialReadout, np.ndarray]:
    path = tmp_path_factory.mktemp("arm") / "thing-1.rrd"
    times = write_trial(path, panda)
    return read_trial_log(path), times


def test_both_arms_hold_every_link_of_the_urdf(logged) -> None:
    readout, _ = logged
    for arm in (E.ARM_EXECUTED, E.ARM_PLANNED):
        for link in LINKS:
            entity = f"{arm}/panda/visual_geometries/{link}/visual_0"
            assert readout.count(entity) >= 1, entity
    colours = {
        arm: readout.first(f"{arm}/panda/visual_geometries/panda_link3/visual_0", "Asset3D:albedo_factor")
        for arm in (E.ARM_EXECUTED, E.ARM_PLANNED)
    }
    assert colours[E.ARM_EXECUTED] & 0xFF == 0xFF and colours[E.ARM_PLANNED] & 0xFF < 0xFF  # the ghost is translucent


def test_the_link_transforms_have_one_row_per_thinned_sample(logged) -> None:
    readout, times = logged
    expected = len(thin(times))
    assert expected == pytest.approx(times[-1] / ARM_PERIOD_S + 1, abs=1)
    for k in range(1, 8):
        assert readout.count(f"{E.ARM_EXECUTED}/joints/panda_joint{k}") == expected
    finger_times, _ = finger_samples(np.array([0.45, 0.65]), np.array([0.08, 0.03]))
    assert readout.count(f"{E.ARM_EXECUTED}/joints/panda_finger_joint1") == len(finger_times) == 11


def test_the_static_pose_and_the_last_sample_give_the_models_tcp(logged, panda) -> None:
    readout, _ = logged
    static = transform(readout, f"{E.ARM_EXECUTED}/tf_static")
    np.testing.assert_allclose(base_T("panda_hand_tcp", static, "panda_link0"), panda.fk(HOME_Q_RAD), atol=POSITION_ATOL_M)
    moved = dict(static)
    for k in range(1, 8):
        moved.update(transform(readout, f"{E.ARM_EXECUTED}/joints/panda_joint{k}"))
    np.testing.assert_allclose(base_T("panda_hand_tcp", moved, "panda_link0"), panda.fk(moved_q(400)[-1]), atol=POSITION_ATOL_M)
    fingers = transform(readout, f"{E.ARM_EXECUTED}/joints/panda_finger_joint1")
    assert fingers["panda_leftfinger"][1][1, 3] == pytest.approx(0.03 / 2, abs=POSITION_ATOL_M)
    ghost = transform(readout, f"{E.ARM_PLANNED}/tf_static")
    assert set(ghost) == {f"{PLANNED_FRAME_PREFIX}{frame}" for frame in static}


def test_the_joint_transforms_agree_with_rerun_s_own_urdf_maths(panda) -> None:
    from rerun.urdf import UrdfTree

    arm = load_arm(panda)
    tree = UrdfTree.from_file_path(find_panda_urdf())
    q = moved_q(2)[-1:]
    ours = arm.link_transforms(q, np.array([0.05]))
    for name, value in [(f"panda_joint{k}", q[0, k - 1]) for k in range(1, 8)] + [("panda_finger_joint1", 0.025)]:
        theirs = tree.get_joint_by_name(name).compute_transform(value)
        translation, quaternion = ours[name]
        np.testing.assert_allclose(translation[0], np.asarray(theirs.translation.pa_array.to_pylist()[0]), atol=POSITION_ATOL_M)
        expected = np.asarray(theirs.quaternion.pa_array.to_pylist()[0])
        assert abs(np.dot(quaternion[0], expected)) == pytest.approx(1.0, abs=ROTATION_ATOL), name


def test_without_its_meshes_a_trial_logs_no_arm_and_warns_once(tmp_path: Path) -> None:
    urdf = tmp_path / "panda.urdf"
    urdf.write_text(find_panda_urdf().read_text().replace("package://example-robot-data", "package://not-installed"))
    robot = SimpleNamespace(name="panda", urdf_path=urdf)
    with pytest.warns(UserWarning, match="no arm: mesh 'package://not-installed/.*' of panda.urdf is not installed"):
        assert load_arm(robot) is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        log = TrialLog(tmp_path / "thing-1.rrd", "thing-1", "test")
        log.robot(robot, HOME_Q_RAD, 0.08)
        log.close()
    assert not any(e.startswith("world/arm") for e in read_trial_log(tmp_path / "thing-1.rrd").entities)


def test_thinning_keeps_the_first_sample_of_each_period_and_the_last() -> None:
    times = np.arange(0.0, 0.1, 0.001)
    assert list(times[thin(times, 0.02)]) == pytest.approx([0.0, 0.02, 0.04, 0.06, 0.08, 0.099])
    assert len(thin(np.arange(0))) == 0


def test_the_fingers_follow_each_gripper_event_linearly() -> None:
    times, widths = finger_samples(np.array([1.0, 1.1, 2.0, 2.0]), np.array([0.08, 0.02, 0.02, 0.06]))
    assert list(times) == pytest.approx([1.0, 1.02, 1.04, 1.06, 1.08, 1.1, 2.0])
    assert widths[2] == pytest.approx(0.08 - 0.06 * 0.4)


def test_the_logged_motion_transforms_agree_with_rerun_s_urdf_maths_at_every_sample(panda) -> None:
    from rerun.urdf import UrdfTree

    from rtgrasp_robot.record.arm import JointAxis

    tree = UrdfTree.from_file_path(find_panda_urdf())
    moving = [j for j in tree.joints() if j.joint_type != "fixed"]
    assert {j.joint_type for j in moving} == {"revolute", "prismatic"}
    for joint in moving:
        values = np.linspace(-2.5, 2.5, 9) if joint.joint_type == "revolute" else np.linspace(0.0, 0.04, 5)
        translation, quaternion = JointAxis.of(joint).transforms(values)
        for i, value in enumerate(values):
            theirs = joint.compute_transform(float(value), clamp=False)
            np.testing.assert_allclose(translation[i], theirs.translation.pa_array.to_pylist()[0], atol=POSITION_ATOL_M)
            expected = np.asarray(theirs.quaternion.pa_array.to_pylist()[0])
            assert abs(np.dot(quaternion[i], expected)) == pytest.approx(1.0, abs=ROTATION_ATOL), (joint.name, value)


def test_each_file_holds_its_own_static_pose_when_the_poses_repeat(tmp_path: Path, panda) -> None:
    poses = [HOME_Q_RAD, HOME_Q_RAD, moved_q(2)[-1], HOME_Q_RAD]  # the second and the last reuse the first's columns
    for i, q in enumerate(poses):
        log = TrialLog(tmp_path / f"thing-{i}.rrd", f"thing-{i}", "test")
        log.robot(panda, q, 0.08)
        log.close()
    for i, q in enumerate(poses):
        static = transform(read_trial_log(tmp_path / f"thing-{i}.rrd"), f"{E.ARM_EXECUTED}/tf_static")
        np.testing.assert_allclose(base_T("panda_hand_tcp", static, "panda_link0"), panda.fk(q), atol=POSITION_ATOL_M)


@pytest.mark.parametrize("rotation", ["quaternion", "mat3x3"])
def test_the_logged_transform_columns_are_rerun_s_own(rotation: str) -> None:
    import rerun as rr

    from rtgrasp_robot.record.arm import transform_columns

    rng = np.random.default_rng(0)
    translation, quaternion, matrices = rng.normal(size=(5, 3)), rng.normal(size=(5, 4)), rng.normal(size=(5, 3, 3))
    if rotation == "quaternion":
        ours_list = transform_columns(translation, quaternion_xyzw=quaternion, parent_frame="panda_link3", child_frame="panda_link4")
        theirs_list = rr.Transform3D.columns(
            translation=translation, quaternion=quaternion, parent_frame=["panda_link3"] * 5, child_frame=["panda_link4"] * 5
        )
    else:
        ours_list = transform_columns(translation, rotation=matrices)
        theirs_list = rr.Transform3D.columns(translation=translation, mat3x3=matrices)
    ours = {str(c.descriptor.component): c for c in ours_list}
    theirs = {str(c.descriptor.component): c for c in theirs_list}
    assert ours.keys() == theirs.keys()
    for name, column in theirs.items():
        mine, expected = ours[name].as_arrow_array(), column.as_arrow_array()
        described = [(d.archetype, d.component, d.component_type) for d in (ours[name].descriptor, column.descriptor)]
        assert described[0] == described[1] and mine.type == expected.type, name
        assert mine.to_pylist() == expected.to_pylist(), name
