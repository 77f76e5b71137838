"""Writing one trial's Rerun log.

The recording streams to ``<session>/<trial>.rrd``. Rerun writes the file's footer only on a
clean exit and its file sink batches for about 200 ms, so :meth:`TrialLog.phase` flushes at
every phase boundary: a killed process loses at most the phase in progress, and the file reads
back up to the cut (see :mod:`rtgrasp_robot.record.reader`). Time series go through
``send_columns``, one call per series.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from franka_bridge.facts import FRANKA_HAND

from rtgrasp_robot.record import entities as E
from rtgrasp_robot.record.arm import ArmModel, finger_samples, load_arm, thin, transform_columns
from rtgrasp_robot.robot.model import FINGER_OPEN_M

if TYPE_CHECKING:
    from rtgrasp_robot.drivers.driver import ExecutionRecord, GripperEvent
    from rtgrasp_robot.geometry.calibration_file import Calibration
    from rtgrasp_robot.geometry.deprojection import GraspTarget
    from rtgrasp_robot.planning.pick import PickPlan
    from rtgrasp_robot.predictors.predictor import GraspPrediction
    from rtgrasp_robot.rgbd import CropView
    from rtgrasp_robot.robot.model import RobotModel
    from rtgrasp_robot.sim.world import LiftEvidence

APPLICATION_ID = "rtgrasp_robot"
"""The Rerun application id of every trial log."""
FINGER_LENGTH_M = 0.05
OBJECT_AXES_M = 0.04
# Rerun's flush waits for its writer thread, and one that died on a failed write never answers:
# past this [s] the flush raises, and the trial loop reports the log as unwritable.
FLUSH_TIMEOUT_S = 30.0
GRASP_COLOR = (255, 60, 200)
OPENING_FALLBACK_PX = 40.0
OPENING_DEPTH_WINDOW_PX = 5


def _rr():
    import rerun as rr

    return rr


_BLUEPRINT_STREAM: list[Any] = []
_WEDGED_STREAMS: list[Any] = []
"""Streams whose flush failed. Rerun then blocks forever in anything that finishes such a stream
(``disconnect()``, dropping it, the orphan sweep, its own flush at exit), so they are kept
referenced here, never touched again, and the program leaves through :func:`os._exit`
(``rtgrasp_robot.cli.main.entry``)."""


def wedged_recordings() -> bool:
    """Whether a trial log's stream stopped answering (a full disk): the process must then end with
    :func:`os._exit`, since the Rerun SDK's exit handler would wait on it forever."""
    return bool(_WEDGED_STREAMS)


class _LayoutCalls:
    """Stands in for a stream while the layout is turned into archetypes, keeping its ``log``
    calls: building them was about half of sending the layout, and the same archetypes can be
    logged again into every file's layout."""

    def __init__(self) -> None:
        self.calls: list[tuple[tuple[Any, ...], dict[str, Any]]] = []

    def log(self, *args: Any, **kwargs: Any) -> None:
        self.calls.append((args, kwargs))


def _send_replay_blueprint(rec: Any) -> None:
    """Send the default layout to ``rec``, through one blueprint stream per process: Rerun builds
    each ``send_blueprint`` in a stream of its own, which it never frees, and which keeps the
    recording it was sent to alive with all its data.

    The stream, its memory sink and the layout's archetypes are made once per process; sending
    the sink's storage drains it, so each call logs the archetypes into it again.
    """
    import rerun as rr
    from rerun import bindings

    if not _BLUEPRINT_STREAM:
        native = bindings.new_blueprint(application_id=APPLICATION_ID, make_default=False, make_thread_default=False, default_enabled=True)
        stream = rr.RecordingStream._from_native(native)
        layout = _LayoutCalls()
        replay_blueprint()._log_to_stream(layout)
        _BLUEPRINT_STREAM.extend([stream, stream.memory_recording(), layout.calls])
    stream, memory, calls = _BLUEPRINT_STREAM
    stream.set_time("blueprint", sequence=0)
    for args, kwargs in calls:
        stream.log(*args, **kwargs)
    bindings.send_blueprint(memory.storage, True, True, recording=rec.to_native())


def release_recordings() -> None:
    """Free the recording streams nothing refers to any more.

    Rerun's Python SDK only disconnects a ``RecordingStream`` that Python drops; it keeps its
    batcher threads and the data it logged (rerun-io/rerun issue 2116). A session opens one
    stream per trial, so without this sweep the app kept about 2.5 MB a trial (the soak in
    BENCHMARKS.md). The sweep is a binding of 0.41; where it is missing, nothing is freed.
    """
    from rerun import bindings

    sweep = getattr(bindings, "flush_and_cleanup_orphaned_recordings", None)
    if sweep is not None:
        sweep()


def gripper_outline_crop(x_px: float, y_px: float, theta_rad: float, opening_px: float, finger_px: float) -> list[list[list[float]]]:
    """Line strips that draw a parallel gripper on the crop: two finger bars and the closing axis."""
    c, s = math.cos(theta_rad), -math.sin(theta_rad)
    axis = np.array([c, s])
    across = np.array([-s, c])
    centre = np.array([x_px, y_px])
    strips = []
    for side in (-1.0, 1.0):
        base = centre + side * axis * opening_px / 2
        strips.append([(base - across * finger_px / 2).tolist(), (base + across * finger_px / 2).tolist()])
    strips.append([(centre - axis * opening_px / 2).tolist(), (centre + axis * opening_px / 2).tolist()])
    return strips


def opening_on_crop_px(prediction: GraspPrediction, crop: CropView) -> float:
    """The grasp's opening on the crop [px]: the predictor's own where it predicts one, else the
    hand's full opening at the depth of the grasp centre (:data:`OPENING_FALLBACK_PX` without depth there)."""
    from rtgrasp_robot.errors import NoDepthError
    from rtgrasp_robot.geometry.deprojection import robust_depth_m

    if prediction.width_px:
        return float(prediction.width_px)
    h, w = crop.depth_m.shape
    try:
        z_m = robust_depth_m(crop.depth_m, prediction.x * w, prediction.y * h, OPENING_DEPTH_WINDOW_PX)
    except NoDepthError:
        return OPENING_FALLBACK_PX
    return FRANKA_HAND.max_width_m * crop.intrinsics.fx_px / z_m


def replay_blueprint():
    """The viewer's default layout: the workcell in 3D beside the plots, on ``robot_time``.

    The crop was captured before the robot clock started, so it shows on ``trial_time``.
    """
    rrb = _rr().blueprint
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin=E.WORLD, name="workcell"),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="robot", name="joints and gripper"),
                rrb.Tabs(
                    rrb.TimeSeriesView(origin="sim", name="lift"),
                    rrb.Spatial2DView(origin=E.CROP, name="crop (trial_time)"),
                    rrb.TextLogView(origin="trial", name="events"),
                    rrb.TextDocumentView(origin=E.PREDICTOR_TEXT, name="predictor"),
                ),
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=E.ROBOT_TIME),
        rrb.SelectionPanel(state="collapsed"),
    )


class TrialLog:
    """A trial's recording.

    Args:
        path: The ``.rrd`` file to write.
        trial_id: ``<object>-<placement>``.
        session: Session name, for the recording's id.
        live_url: Also stream to the Rerun viewer listening there (``--interactive``).
    """

    def __init__(self, path: Path, trial_id: str, session: str, live_url: str | None = None) -> None:
        rr = _rr()
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(APPLICATION_ID, recording_id=f"{session}/{trial_id}")
        if live_url:
            self.rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink(live_url))
        else:
            self.rec.save(str(self.path))
        self.rec.send_recording_name(trial_id)
        self._t0 = time.monotonic()
        self._robot_t0: float | None = None
        self._robot_end_s = 0.0
        self._arm: ArmModel | None = None
        self._flush_error: Exception | None = None

    def _flush(self) -> None:
        """Flush the file, within :data:`FLUSH_TIMEOUT_S`.

        Raises:
            Exception: Rerun's error, this time or (without waiting again) at an earlier flush:
                the stream is then left as it is, see :data:`_WEDGED_STREAMS`.
        """
        if self._flush_error is not None:
            raise self._flush_error
        try:
            self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        except Exception as err:
            self._flush_error = err
            _WEDGED_STREAMS.append(self.rec)
            raise

    def _trial_time(self) -> None:
        self.rec.set_time(E.TRIAL_TIME, duration=time.monotonic() - self._t0)

    def phase(self, name: str, detail: str = "") -> None:
        """Mark a phase boundary on the event log and flush the file."""
        rr = _rr()
        self._trial_time()
        self.rec.log(E.EVENTS, rr.TextLog(f"{name}: {detail}" if detail else name, level=rr.TextLogLevel.INFO))
        self._flush()

    def attempt(self, index: int) -> None:
        """Put what is logged from now on on the ``attempt`` timeline at ``index`` (from 1).

        Rows sent as columns on ``robot_time`` (joints, gripper, lift) carry no attempt; a later
        attempt's follow the earlier ones' on that timeline instead.
        """
        self.rec.set_time(E.ATTEMPT, sequence=index)

    def attempt_outcome(self, index: int, status: str, reason: str, detail: str, feedback: str | None = None) -> None:
        """Log how an attempt ended and, where another follows, the feedback the model got; flush."""
        rr = _rr()
        self._trial_time()
        extra = {} if feedback is None else {"feedback": feedback}
        self.rec.log(E.ATTEMPTS, rr.AnyValues(attempt_number=index, status=status, reason=reason, detail=detail, **extra))
        self._flush()

    def info(
        self,
        *,
        trial_id: str,
        object_name: str,
        category: str,
        placement: int,
        x_m: float,
        y_m: float,
        yaw_rad: float,
        instruction: str,
        predictor: str,
        driver: str,
    ) -> None:
        """Log what the trial is, statically."""
        rr = _rr()
        self.rec.log(
            E.INFO,
            rr.AnyValues(
                trial_id=trial_id,
                object=object_name,
                category=category,
                placement=placement,
                placement_x_m=x_m,
                placement_y_m=y_m,
                placement_yaw_rad=yaw_rad,
                instruction=instruction,
                predictor=predictor,
                driver=driver,
            ),
            static=True,
        )

    def camera(self, calibration: Calibration, crop: CropView) -> None:
        """Log ``base_T_camera`` and the crop's pinhole, statically."""
        rr = _rr()
        T = calibration.base_T_camera
        self.rec.log(E.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.rec.log(
            E.CAMERA,
            rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3], relation=rr.TransformRelation.ParentFromChild),
            static=True,
        )
        k = crop.intrinsics
        self.rec.log(
            E.CROP,
            rr.Pinhole(
                focal_length=[k.fx_px, k.fy_px],
                principal_point=[k.cx_px, k.cy_px],
                resolution=[k.width_px, k.height_px],
                camera_xyz=rr.ViewCoordinates.RDF,
                image_plane_distance=0.1,
            ),
            static=True,
        )

    def robot(self, robot: RobotModel, q_rad: np.ndarray, gripper_width_m: float) -> None:
        """Log the arm statically, posed as at the trial's start; :meth:`plan` and :meth:`executed` move it.

        Without the robot's meshes the trial logs no arm (see :func:`~rtgrasp_robot.record.arm.load_arm`).
        """
        self._arm = load_arm(robot)
        if self._arm is not None:
            self._arm.log_static(self.rec, q_rad, gripper_width_m)

    def capture(self, crop: CropView) -> None:
        """Log the colour and depth crop."""
        rr = _rr()
        self._trial_time()
        self.rec.log(E.CROP_RGB, rr.Image(crop.color_rgb))
        depth_mm = np.clip(np.round(crop.depth_m * 1000.0), 0, 65535).astype(np.uint16)
        self.rec.log(E.CROP_DEPTH, rr.DepthImage(depth_mm, meter=1000.0))

    def prediction(self, prediction: GraspPrediction, crop: CropView, opening_px: float | None = None) -> None:
        """Log the predictor's text and draw its grasp on the crop, as wide as ``opening_px``
        (default: :func:`opening_on_crop_px`)."""
        rr = _rr()
        self._trial_time()
        h, w = crop.depth_m.shape
        opening_px = opening_on_crop_px(prediction, crop) if opening_px is None else opening_px
        strips = gripper_outline_crop(prediction.x * w, prediction.y * h, prediction.theta_rad, opening_px, opening_px / 3)
        self.rec.log(E.CROP_GRASP, rr.LineStrips2D(strips, colors=[GRASP_COLOR], radii=1.5))
        self.rec.log(E.PREDICTOR_TEXT, rr.TextDocument(prediction.text or "(no text)"))
        if prediction.timings_s:
            self.rec.log(E.PREDICTOR_TIMING, rr.AnyValues(**{f"{k}_s": float(v) for k, v in prediction.timings_s.items()}))

    def turn(self, index: int, role: str, text: str) -> None:
        """Log one turn of the conversation with the predictor, and flush."""
        rr = _rr()
        self._trial_time()
        self.rec.log(E.CONVERSATION, rr.TextLog(f"[{index}] {role}: {text}", level=rr.TextLogLevel.INFO))
        self._flush()

    def predictor_text(self, text: str) -> None:
        """Log the predictor's text when it produced no grasp."""
        rr = _rr()
        self._trial_time()
        self.rec.log(E.PREDICTOR_TEXT, rr.TextDocument(text))

    def grasp(self, target: GraspTarget, base_T_grasp: np.ndarray | None = None, width_m: float = FRANKA_HAND.max_width_m) -> None:
        """Log the 3D grasp pose with a gripper drawn in its frame."""
        rr = _rr()
        self._trial_time()
        T = target.base_T_grasp if base_T_grasp is None else base_T_grasp
        self.rec.log(E.GRASP, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), rr.TransformAxes3D(0.05))
        half = width_m / 2
        fingers = [
            [[0, -half, -FINGER_LENGTH_M], [0, -half, 0]],
            [[0, half, -FINGER_LENGTH_M], [0, half, 0]],
            [[0, -half, -FINGER_LENGTH_M], [0, half, -FINGER_LENGTH_M]],
            [[0, 0, -FINGER_LENGTH_M], [0, 0, -FINGER_LENGTH_M - 0.05]],
        ]
        self.rec.log(E.GRASP_GRIPPER, rr.LineStrips3D(fingers, colors=[GRASP_COLOR], radii=0.002))

    def plan(self, plan: PickPlan, robot: RobotModel, gripper_gap_s: float) -> None:
        """Log the planned joint trajectories on the robot timeline, and the TCP path in 3D."""
        from rtgrasp_robot.planning.trajectory_checks import tcp_poses

        rr = _rr()
        self._trial_time()
        self.rec.log(
            E.PREGRASP,
            rr.Transform3D(translation=plan.base_T_pregrasp[:3, 3], mat3x3=plan.base_T_pregrasp[:3, :3]),
            rr.TransformAxes3D(0.03),
        )
        times: list[np.ndarray] = []
        qs: list[np.ndarray] = []
        tcp: list[np.ndarray] = []
        t = self._robot_end_s  # a later attempt's plan starts where the motions logged so far end
        for trajectory in plan.trajectories:
            times.append(t + trajectory.times_s)
            qs.append(trajectory.q_rad)
            stride = max(1, len(trajectory.q_rad) // 50)
            tcp.extend(tcp_poses(robot, trajectory.q_rad[::stride])[:, :3, 3])
            t += trajectory.duration_s + gripper_gap_s
        times_s, q_rad = np.concatenate(times), np.concatenate(qs)
        self._send_q(E.PLANNED_Q, times_s, q_rad)
        self.rec.log(E.PLANNED_TCP, rr.LineStrips3D([np.array(tcp)], radii=0.002, colors=[(80, 160, 255)]))
        if self._arm is not None:
            from rtgrasp_robot.planning.pick import GripperStep

            keep = thin(times_s)
            openings = [s.width_m for s in plan.steps if isinstance(s, GripperStep)]
            opening_m = max(openings) if openings else 2 * FINGER_OPEN_M
            self._arm.send(self.rec, E.ARM_PLANNED, times_s[keep], q_rad[keep])
            self._arm.send_fingers(self.rec, E.ARM_PLANNED, times_s[:1], np.array([opening_m]))

    def executed(self, records: list[ExecutionRecord], gripper: list[GripperEvent]) -> None:
        """Log the executed joint trajectories and the gripper width on the robot timeline."""
        rr = _rr()
        self._trial_time()
        if self._robot_t0 is not None:  # a later attempt's motions go on from the first's
            t0 = self._robot_t0
        else:
            t0 = records[0].robot_time_s[0] if records else (gripper[0].start_time_s if gripper else 0.0)
        t = np.array([[g.start_time_s, g.end_time_s] for g in gripper]).ravel() - t0
        widths = []
        previous = None
        for g in gripper:
            widths.extend([g.width_m if previous is None else previous, g.width_m])
            previous = g.width_m
        if len(t):
            self._robot_end_s = max(self._robot_end_s, float(t.max()))
        if records:
            self._robot_t0 = float(t0)
            times = np.concatenate([r.robot_time_s for r in records]) - t0
            self._robot_end_s = max(self._robot_end_s, float(times.max()))
            q_rad = np.concatenate([r.q_rad for r in records])
            self._send_q(E.EXECUTED_Q, times, q_rad)
            if self._arm is not None:
                keep = thin(times)
                self._arm.send(self.rec, E.ARM_EXECUTED, times[keep], q_rad[keep])
        if gripper and self._arm is not None:
            self._arm.send_fingers(self.rec, E.ARM_EXECUTED, *finger_samples(t, np.array(widths)))
        if gripper:
            self.rec.send_columns(
                E.GRIPPER_WIDTH,
                indexes=[rr.TimeColumn(E.ROBOT_TIME, duration=t)],
                columns=rr.Scalars.columns(scalars=np.array(widths)),
            )

    def object_pose(self, base_T_object: np.ndarray | None, name: str) -> None:
        """Log the simulated object's ground-truth pose (the frame at the table under it)."""
        rr = _rr()
        self._trial_time()
        if base_T_object is None:
            return
        T = base_T_object
        self.rec.log(E.OBJECT, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]), rr.TransformAxes3D(OBJECT_AXES_M))
        self.rec.log(E.OBJECT, rr.AnyValues(object=name))

    def world_evidence(self, evidence: LiftEvidence) -> None:
        """Log the object's height above rest over robot time (the physical evidence), and its pose where recorded."""
        rr = _rr()
        self._trial_time()
        if evidence.times_s:
            t0 = self._robot_t0 if self._robot_t0 is not None else evidence.times_s[0]
            times_s = np.array(evidence.times_s) - t0
            self.rec.send_columns(
                E.LIFT,
                indexes=[rr.TimeColumn(E.ROBOT_TIME, duration=times_s)],
                columns=rr.Scalars.columns(scalars=np.array(evidence.lift_m)),
            )
            if len(evidence.base_T_object) == len(times_s):
                self._send_object_poses(times_s, np.array(evidence.base_T_object))
        if evidence.collision:
            self.rec.log(E.EVENTS, rr.TextLog(f"collision: {evidence.collision}", level=rr.TextLogLevel.WARN))

    def _send_object_poses(self, times_s: np.ndarray, base_T_object: np.ndarray) -> None:
        """The object's frame over robot time, one pose per :data:`~rtgrasp_robot.record.arm.ARM_PERIOD_S`."""
        rr = _rr()
        keep = thin(times_s)
        self.rec.send_columns(
            E.OBJECT,
            indexes=[rr.TimeColumn(E.ROBOT_TIME, duration=times_s[keep])],
            columns=[
                *transform_columns(base_T_object[keep, :3, 3], rotation=base_T_object[keep, :3, :3]),
                *rr.TransformAxes3D.columns(axis_length=np.full(len(keep), OBJECT_AXES_M)),
            ],
        )

    def _send_q(self, entity: str, times_s: np.ndarray, q_rad: np.ndarray) -> None:
        rr = _rr()
        n, dof = q_rad.shape
        self.rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(E.ROBOT_TIME, duration=times_s)],
            columns=rr.Scalars.columns(scalars=q_rad.reshape(-1)).partition(np.full(n, dof)),
        )

    def outcome(
        self,
        *,
        status: str,
        reason: str,
        detail: str,
        gripper_width_m: float | None,
        held_parts: tuple[str, ...] | None = None,
        target_part: str | None = None,
    ) -> None:
        """Log the outcome with its failure reason, and the object's parts the pads held at the
        end of the hold where the world could tell (``held_parts``; absent otherwise).

        Args:
            status: The trial's status.
            reason: Why it ended so.
            detail: One line of explanation.
            gripper_width_m: Finger width after the lift [m].
            held_parts: The parts a pad touched at the end of the hold, by name (``None``: unknown).
            target_part: The part the object is held by, if its object names one.
        """
        rr = _rr()
        self._trial_time()
        width = float("nan") if gripper_width_m is None else float(gripper_width_m)
        extra: dict[str, object] = {}
        if held_parts is not None:
            extra["held_parts"] = ",".join(held_parts)
        if target_part is not None:
            extra["target_part"] = target_part
        self.rec.log(
            E.OUTCOME,
            rr.AnyValues(status=status, success=status == "success", reason=reason, detail=detail, gripper_width_m=width, **extra),
        )

    def close(self) -> None:
        """Add the viewer's default layout, flush and finish the file (writing its footer).

        The layout comes last so that a file cut short still reads from its first frames.
        """
        if self._flush_error is not None:
            return  # finishing a stream whose writer died would block forever
        _send_replay_blueprint(self.rec)
        self._flush()
        self.rec.disconnect()
        release_recordings()
