"""The exception tree of rtgrasp-robot.

Every error the package raises on purpose derives from :class:`RtGraspError`. Subclasses keep
the data that explains the failure in attributes, so callers (the trial loop, the CLI, tests)
can act on it without parsing messages.
"""

from __future__ import annotations

import errno
import math
from collections.abc import Mapping, Sequence
from typing import ClassVar


class RtGraspError(Exception):
    """Root of all rtgrasp-robot errors.

    Every error survives pickling (a worker process's error reaches its parent whole): it is
    rebuilt from its message and attributes, without calling the subclass's ``__init__``, whose
    arguments differ from ``Exception.args``.
    """

    def __reduce__(self) -> tuple:
        return (_rebuild, (type(self), self.args, self.__dict__.copy()))


def _rebuild(cls: type[RtGraspError], args: tuple, state: dict) -> RtGraspError:
    """An error of ``cls`` with ``args`` and attributes ``state``, as pickled by :meth:`RtGraspError.__reduce__`."""
    error = cls.__new__(cls)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error


class UsageError(RtGraspError):
    """The command line is wrong: the message says what, and how to fix it."""


# --------------------------------------------------------------------------- configuration


class ConfigError(RtGraspError):
    """A configuration, calibration or object file is invalid.

    Attributes:
        source: The file (or ``"<command line>"``) the bad value came from.
        key: Dotted path of the offending key, e.g. ``"driver.time_scale"`` or
            ``"objects[3] (red_mug).placements"``.
        problem: What is wrong and, where possible, how to fix it.
    """

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source = source
        self.key = key
        self.problem = problem
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {problem}")


class MissingFileError(ConfigError):
    """A file named by the configuration does not exist.

    Attributes:
        path: The path that was looked for.
        hint: How to make the file.
    """

    def __init__(self, source: str, key: str, path: str, hint: str) -> None:
        self.path = path
        self.hint = hint
        super().__init__(source, key, f"file '{path}' does not exist. {hint}")


class UnknownBackendError(ConfigError):
    """A backend name is not in its registry.

    Attributes:
        kind: The pluggable kind, e.g. ``"driver"``.
        name: The requested name.
        choices: The registered names.
    """

    def __init__(self, source: str, key: str, kind: str, name: str, choices: Sequence[str]) -> None:
        self.kind = kind
        self.name = name
        self.choices = tuple(choices)
        super().__init__(source, key, f"unknown {kind} '{name}'; choose one of: {', '.join(self.choices)}")


class ModelLoadError(ConfigError):
    """A model or adapter directory is missing or unusable.

    Attributes:
        path: The directory.
    """

    def __init__(self, path: str, key: str, problem: str) -> None:
        self.path = path
        super().__init__(path, key, problem)


class OutputWriteError(ConfigError):
    """What a command writes could not be written (a full disk, a folder that went away, no
    permission); the partial output was removed.

    Attributes:
        path: The output.
        reason: The operating system's reason.
    """

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(
            path, "", f"could not be written ({reason}); nothing was left there. Make room (df -h) or choose another path, then run again"
        )


class MissingExtraError(RtGraspError):
    """An optional dependency is not installed.

    Attributes:
        module: The module that failed to import.
        extra: The ``pip install 'rtgrasp-robot[extra]'`` extra that provides it.
    """

    def __init__(self, module: str, extra: str) -> None:
        self.module = module
        self.extra = extra
        super().__init__(f"'{module}' is not installed; install it with: pip install 'rtgrasp-robot[{extra}]'")


# --------------------------------------------------------------------------- perception


class CaptureError(RtGraspError):
    """The camera could not deliver a frame."""


class NoDepthError(RtGraspError):
    """No valid depth pixel lies near the grasp centre.

    Attributes:
        u_px: Column of the grasp centre in the full image [px].
        v_px: Row of the grasp centre in the full image [px].
        radius_px: Radius of the window that was searched [px].
    """

    def __init__(self, u_px: float, v_px: float, radius_px: int) -> None:
        self.u_px = u_px
        self.v_px = v_px
        self.radius_px = radius_px
        super().__init__(f"no valid depth within {radius_px} px of the grasp centre ({u_px:.1f}, {v_px:.1f})")


class PredictionError(RtGraspError):
    """The predictor gave no usable grasp; ``code`` is the trial's failure reason.

    Attributes:
        reason: Why, in words.
    """

    code = "no_grasp"

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)


class NoGraspError(PredictionError):
    """The predictor found no grasp it can stand behind."""


class AnswerParseError(PredictionError):
    """A model's answer holds no well-formed pose.

    Attributes:
        text: The answer.
    """

    code = "unparseable"

    def __init__(self, text: str, reason: str) -> None:
        self.text = text
        super().__init__(f"{reason}: {text[-120:]!r}")


class ModelServerError(PredictionError):
    """The model server could not be reached, or answered something that is not a chat completion.

    Attributes:
        url: The server's address.
    """

    code = "server_error"

    def __init__(self, url: str, reason: str) -> None:
        self.url = url
        super().__init__(f"model server {url}: {reason}")


# --------------------------------------------------------------------------- planning


class PlanningError(RtGraspError):
    """A motion could not be planned."""


class UnreachableError(PlanningError):
    """Inverse kinematics found no valid configuration for a target.

    Attributes:
        target: Name of the target, e.g. ``"pregrasp"``.
        why: ``"out_of_reach"``, ``"joint_limits"``, ``"collision"``, or ``"discontinuity"``
            (a straight path's joints would jump between two waypoints, e.g. a wrist flip).
        position_error_m: Best residual position error reached [m].
        rotation_error_rad: Best residual rotation error reached [rad].
    """

    def __init__(self, target: str, why: str, position_error_m: float, rotation_error_rad: float) -> None:
        self.target = target
        self.why = why
        self.position_error_m = position_error_m
        self.rotation_error_rad = rotation_error_rad
        super().__init__(
            f"{target} is unreachable ({why}): best residual {position_error_m * 1000:.1f} mm, {math.degrees(rotation_error_rad):.2f} deg"
        )


class TrajectoryGenerationError(PlanningError):
    """Ruckig could not compute a trajectory."""


class TrajectoryRejectedError(PlanningError):
    """A trajectory failed validation and must not be sent to the robot."""


class TrajectoryLimitError(TrajectoryRejectedError):
    """A trajectory exceeds a joint limit, as libfranka would report it.

    Attributes:
        joint: 1-based joint number.
        limit: ``"position"``, ``"velocity"``, ``"acceleration"`` or ``"jerk"``.
        value: The offending value [rad, rad/s, rad/s^2 or rad/s^3].
        bound: The bound it crossed, in the same unit.
        time_s: Time from the start of the trajectory [s].
    """

    UNITS: ClassVar[Mapping[str, str]] = {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s^2", "jerk": "rad/s^3"}

    def __init__(self, joint: int, limit: str, value: float, bound: float, time_s: float) -> None:
        self.joint = joint
        self.limit = limit
        self.value = value
        self.bound = bound
        self.time_s = time_s
        unit = self.UNITS[limit]
        super().__init__(
            f"joint {joint} violates its {limit} limit at t={time_s:.3f} s: {value:.4g} {unit} beyond the bound {bound:.4g} {unit}"
        )


class TrajectoryStartError(TrajectoryRejectedError):
    """A trajectory does not start at the robot's current state.

    Attributes:
        joint: 1-based joint number with the largest discrepancy.
        error_rad: Its discrepancy [rad].
        tolerance_rad: The accepted discrepancy [rad].
    """

    def __init__(self, joint: int, error_rad: float, tolerance_rad: float) -> None:
        self.joint = joint
        self.error_rad = error_rad
        self.tolerance_rad = tolerance_rad
        super().__init__(
            f"trajectory does not start at the current state: joint {joint} is off by "
            f"{error_rad:.4g} rad (tolerance {tolerance_rad:.1g} rad)"
        )


class WorkspaceError(TrajectoryRejectedError):
    """The TCP or a link leaves the workspace bounds or dips below the table.

    Attributes:
        frame: The frame that left, e.g. ``"panda_hand_tcp"``.
        position_m: Its position in the base frame [m].
        time_s: Time from the start of the trajectory [s].
        bound: Which bound was crossed, e.g. ``"z >= 0.005"``.
    """

    def __init__(self, frame: str, position_m: Sequence[float], time_s: float, bound: str) -> None:
        self.frame = frame
        self.position_m = tuple(float(p) for p in position_m)
        self.time_s = time_s
        self.bound = bound
        x, y, z = self.position_m
        super().__init__(f"{frame} leaves the workspace at t={time_s:.3f} s: at ({x:.3f}, {y:.3f}, {z:.3f}) m, violating {bound}")


class CollisionError(TrajectoryRejectedError):
    """Two bodies of the plan touch: a robot link and the table, or two robot links.

    Attributes:
        first: The robot link, e.g. ``"panda_leftfinger"``.
        second: What it touches: another link, or ``"table"``.
        time_s: Time from the start of the trajectory [s].
        trajectory: The trajectory's name.
    """

    def __init__(self, first: str, second: str, time_s: float, trajectory: str) -> None:
        self.first = first
        self.second = second
        self.time_s = time_s
        self.trajectory = trajectory
        super().__init__(f"'{trajectory}' collides at t={time_s:.3f} s: {first} touches {second}")


class PathDeviationError(TrajectoryRejectedError):
    """A straight Cartesian segment strays from its line or turns the hand.

    Attributes:
        trajectory: The trajectory's name.
        position_error_m: Largest TCP distance from the segment [m].
        rotation_error_rad: Largest TCP rotation from the segment's orientation [rad].
        time_s: Time of the worst sample [s].
    """

    def __init__(self, trajectory: str, position_error_m: float, rotation_error_rad: float, time_s: float) -> None:
        self.trajectory = trajectory
        self.position_error_m = position_error_m
        self.rotation_error_rad = rotation_error_rad
        self.time_s = time_s
        super().__init__(
            f"'{trajectory}' leaves its straight line at t={time_s:.3f} s: "
            f"{position_error_m * 1000:.2f} mm off, {math.degrees(rotation_error_rad):.2f} deg turned"
        )


# --------------------------------------------------------------------------- execution


class DriverError(RtGraspError):
    """The driver failed to execute a command."""


class DriverNotConnectedError(DriverError):
    """A driver method was called before ``connect()``."""


class GripperCommandError(RtGraspError, ValueError):
    """A gripper command with an argument outside what the hand can do; nothing was sent.

    Attributes:
        argument: The offending argument, e.g. ``"width_m"``.
        value: Its value, in the argument's unit.
        allowed: The values the hand takes, in words, e.g. ``"within [0, 0.08] m"``.
    """

    def __init__(self, argument: str, value: float, allowed: str) -> None:
        self.argument = argument
        self.value = value
        self.allowed = allowed
        super().__init__(f"gripper {argument} must be {allowed}, got {value:g}")


class MotionStoppedError(DriverError):
    """A motion was stopped before it finished (e.g. by Ctrl-C).

    Attributes:
        time_s: How far into the trajectory the robot came to rest [s].
        reason: Who stopped it and why, when the driver knows (e.g. the bridge's watchdog); "" otherwise.
    """

    def __init__(self, time_s: float, reason: str = "") -> None:
        self.time_s = time_s
        self.reason = reason
        super().__init__(f"motion stopped at t={time_s:.3f} s" + (f": {reason}" if reason else ""))


class ArmNotHomeError(DriverError):
    """The arm could not be brought home, even after the recovery; the session stops.

    Attributes:
        joint: The joint furthest from home, 1 to 7.
        offset_rad: How far it is from home [rad].
        tried: What the recovery did and what failed, in order, in words.
    """

    def __init__(self, joint: int, offset_rad: float, tried: Sequence[str]) -> None:
        self.joint = joint
        self.offset_rad = offset_rad
        self.tried = tuple(tried)
        steps = "; ".join(self.tried) or "nothing"
        super().__init__(
            f"the arm cannot be brought home: joint {joint} is {offset_rad:.4g} rad from home after the recovery (tried: {steps})"
        )


class BridgeError(DriverError):
    """The franka bridge refused or failed a command.

    Attributes:
        code: The protocol's error code, e.g. ``"BUSY"`` or ``"ROBOT_ERROR"``.
        detail: The bridge's message.
    """

    def __init__(self, code: str, detail: str) -> None:
        self.code = code
        self.detail = detail
        super().__init__(f"bridge error {code}: {detail}")


class ConnectionLostError(RtGraspError):
    """The link to the arm is gone, so its state is in doubt; each backend's lost link subclasses this.

    Attributes:
        peer: What stopped answering, in words (``"the arm"``).
        on_its_own: What brings the arm to rest without us, in words, when something does.
    """

    peer = "the arm"
    on_its_own = ""


class BridgeConnectionError(DriverError, ConnectionLostError):
    """The franka bridge did not answer: it is down, unreachable, or refused our keys.

    Attributes:
        endpoint: The command endpoint, e.g. ``"tcp://10.0.0.2:5555"``.
        reason: What happened.
    """

    peer = "the bridge"
    on_its_own = (
        "the bridge's watchdog brakes the arm when it stops hearing from us, and the robot stops itself when the bridge falls silent"
    )

    def __init__(self, endpoint: str, reason: str) -> None:
        self.endpoint = endpoint
        self.reason = reason
        super().__init__(self._describe())

    def _describe(self) -> str:
        return (
            f"lost the franka bridge at {self.endpoint}: {self.reason}; check that the bridge runs "
            "(python -m franka_bridge --robot-ip ...), the address and the CurveZMQ keys, then connect again"
        )


class BridgeReplyError(BridgeConnectionError):
    """Something at the bridge's endpoint answered a message that is not a valid reply (not
    msgpack, a missing or mistyped field, another request's id): no later reply can be trusted,
    so the link counts as lost.

    Attributes:
        endpoint: The command endpoint.
        reason: What was wrong with the message.
    """

    def _describe(self) -> str:
        return (
            f"the bridge at {self.endpoint} answered a message that is not a valid reply: {self.reason}; "
            "check that a franka bridge of this release serves that address (python -m franka_bridge)"
        )


class BridgeVersionError(BridgeReplyError):
    """The bridge speaks another version of the wire protocol.

    Attributes:
        endpoint: The command endpoint.
        bridge_version: The version the bridge's message carried (any value a peer sent).
        client_version: The version this application speaks.
    """

    def __init__(self, endpoint: str, bridge_version: object, client_version: int) -> None:
        self.bridge_version = bridge_version
        self.client_version = client_version
        super().__init__(endpoint, f"it speaks protocol {bridge_version!r}, this app needs {client_version}")

    def _describe(self) -> str:
        return (
            f"the bridge at {self.endpoint} speaks protocol {self.bridge_version!r}, this app needs {self.client_version}: "
            "update the bridge (install the same rtgrasp-robot release on the robot PC and restart python -m franka_bridge)"
        )


# --------------------------------------------------------------------------- sessions


class RobotModelMismatchError(DriverError):
    """The robot's own (served) model disagrees with the one the planner uses.

    Attributes:
        model: The planner's model name (``"fr3"``).
        reason: How they differ.
    """

    def __init__(self, model: str, reason: str) -> None:
        super().__init__(f"the connected robot does not match the {model} model: {reason}")
        self.model = model
        self.reason = reason


class SimulatorProcessError(ConnectionLostError):
    """A child process of the physics workcell (simulator or bridge) failed to start or died.

    Attributes:
        process: Which one (``"physics simulator"``, ``"franka bridge"``).
        reason: What went wrong, with the tail of its output.
    """

    peer = "the simulated workcell"

    def __init__(self, process: str, reason: str) -> None:
        super().__init__(f"the {process} {reason}")
        self.process = process
        self.reason = reason


class SessionError(RtGraspError):
    """A session directory cannot be created or resumed."""


class SessionLockedError(SessionError):
    """Another process runs the session.

    Attributes:
        path: The session folder.
        pid: The process that holds it, when its lock file names one.
    """

    def __init__(self, path: object, pid: int | None) -> None:
        self.path = path
        self.pid = pid
        holder = f"process {pid}" if pid is not None else "another process"
        super().__init__(f"session {path} is in use by {holder}; wait for that run to end, or stop it, then resume")


class SessionStorageError(SessionError):
    """The session folder cannot be written (a full disk, no permission): the session stops.

    Attributes:
        path: The session folder.
        reason: The operating system's reason.
        fix: What to do about it (by default: make room).
    """

    def __init__(self, path: object, reason: str, fix: str | None = None) -> None:
        self.path = path
        self.reason = reason
        self.fix = fix or f"make room (df -h {path})"
        super().__init__(
            f"cannot write to the session folder {path}: {reason}; {self.fix}, then resume with: rtgrasp-robot run --resume {path}"
        )

    @classmethod
    def of(cls, path: object, err: OSError, what: str | None = None) -> SessionStorageError:
        """The error for ``err``, with the fix its cause calls for.

        Args:
            path: The session folder.
            err: The operating system's error.
            what: What could not be written, when ``err`` does not name it.
        """
        target = err.filename or what or path
        reason = f"{target}: {err.strerror or err}"
        fixes = {
            errno.EISDIR: "a file belongs there: move that directory away",
            errno.EACCES: f"the folder is not writable for this user; fix its permissions (ls -ld {path})",
            errno.EPERM: f"the folder is not writable for this user; fix its permissions (ls -ld {path})",
            errno.EROFS: "the file system is read-only; put the logs on a writable one (run --out DIR)",
            errno.ENAMETOOLONG: "a file name is longer than the file system allows; shorten the object names in the object file",
            errno.ELOOP: "remove the symbolic link loop",
        }
        return cls(path, reason, fixes.get(err.errno or 0))


class RecordContentError(RtGraspError, ValueError):
    """A journal line is a whole, intact JSON object, but a value in it is not what ``run`` writes
    (the journal skips the line, as it skips any line that is not a record).

    Attributes:
        trial: The line's trial id, where it has one.
        key: The value's key, dotted (``prediction.x``, ``attempts[1].reason``).
        problem: What the value is, and what it must be.
    """

    def __init__(self, trial: str | None, key: str, problem: str) -> None:
        self.trial = trial
        self.key = key
        self.problem = problem
        super().__init__(f"{key} {problem}")


class JournalContentError(SessionError):
    """A journal record is intact (its checksum holds) but a value in it is not what ``run`` writes.

    Attributes:
        path: The journal file.
        trial: The record's trial id.
        key: The offending key, e.g. ``"prediction.x"``.
        problem: What is wrong with it.
    """

    def __init__(self, path: str, trial: str, key: str, problem: str) -> None:
        self.path = path
        self.trial = trial
        self.key = key
        self.problem = problem
        super().__init__(
            f"{path}: trial {trial}: {key} {problem}; the line was not written by `run` (restore the journal, or leave that session out)"
        )


class TrialLogError(RtGraspError):
    """A trial's ``.rrd`` log cannot be read."""


# --------------------------------------------------------------------------- hand-eye calibration


class CalibrationError(RtGraspError):
    """Hand-eye calibration could not produce a result that can be trusted."""


class BoardNotFoundError(CalibrationError):
    """The calibration board is not (or not well enough) visible in an image.

    Attributes:
        markers_found: ArUco markers detected.
        corners_found: ChArUco corners interpolated.
        corners_needed: The fewest corners a usable view has.
        hint: What to do about it.
    """

    def __init__(self, markers_found: int, corners_found: int, corners_needed: int, hint: str) -> None:
        self.markers_found = markers_found
        self.corners_found = corners_found
        self.corners_needed = corners_needed
        self.hint = hint
        super().__init__(
            f"calibration board not found: {markers_found} markers and {corners_found} ChArUco corners "
            f"detected, at least {corners_needed} corners are needed. {hint}"
        )


class TooFewSamplesError(CalibrationError):
    """Not enough usable samples to solve.

    Attributes:
        usable: Samples left after rejection.
        needed: The fewest the solver accepts.
        rejected: ``(sample index, reason)`` for each rejected sample.
    """

    def __init__(self, usable: int, needed: int, rejected: Sequence[tuple[int, str]] = ()) -> None:
        self.usable = usable
        self.needed = needed
        self.rejected = tuple(rejected)
        why = "".join(f"\n  sample {i}: {reason}" for i, reason in self.rejected)
        super().__init__(
            f"only {usable} usable samples, at least {needed} are needed: collect more "
            f"(rtgrasp-robot calibrate --poses {max(15, needed + 5)}) with the board fully in view" + (f"; rejected:{why}" if why else "")
        )


class DegeneratePoseSetError(CalibrationError):
    """The sample poses do not vary rotation enough for hand-eye calibration.

    Attributes:
        reason: What is degenerate, in words.
    """

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(
            f"degenerate pose set: {reason}. Hand-eye calibration needs rotations about at least two "
            "non-parallel axes (tilt the board or camera about different axes, 15-40 degrees apart), "
            "as the automatic pose set of 'rtgrasp-robot calibrate' does"
        )


class CalibrationCheckError(CalibrationError):
    """A calibration failed its check against the scene.

    Attributes:
        error_mm: The error measured [mm].
        limit_mm: The accepted error [mm].
        diagnosis: The most likely cause, in words.
    """

    def __init__(self, error_mm: float, limit_mm: float, diagnosis: str) -> None:
        self.error_mm = error_mm
        self.limit_mm = limit_mm
        self.diagnosis = diagnosis
        super().__init__(f"calibration check FAILED: error {error_mm:.1f} mm > {limit_mm:.1f} mm. {diagnosis}")
