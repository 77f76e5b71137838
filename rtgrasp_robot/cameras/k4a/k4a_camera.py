"""The Azure Kinect through pyk4a: 1280x720 colour, depth transformed to colour, factory intrinsics.

Every SDK failure becomes a :class:`~rtgrasp_robot.errors.CaptureError` that says what to do: no
device or a device held by another program when connecting, a timeout (``timeout_s``) when no
frame comes, and the end of a recording. No call waits without a timeout.
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any

import numpy as np

from rtgrasp_robot.cameras.camera import Camera
from rtgrasp_robot.cameras.k4a.config_k4a import K4aCameraConfig
from rtgrasp_robot.errors import CaptureError, MissingExtraError
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.rgbd import Frame

WIDTH_PX, HEIGHT_PX = 1280, 720


def _pyk4a() -> Any:
    try:
        import pyk4a
    except ImportError:
        raise MissingExtraError("pyk4a", "k4a") from None
    return pyk4a


class K4aCamera(Camera):
    """An Azure Kinect, live or played back from an MKV file.

    Args:
        config: Device settings.
        recording: An MKV file to play back instead of the live device.
    """

    def __init__(self, config: K4aCameraConfig, recording: Path | None = None) -> None:
        super().__init__()
        self.config = config
        self.recording = recording
        self._sdk: Any = None
        self._device: Any = None
        self._playback: Any = None

    def connect(self) -> None:
        """Open the device (or the recording) and start the colour and depth streams.

        Raises:
            MissingExtraError: pyk4a is not installed.
            CaptureError: No device, the device is busy, or the recording cannot be read.
        """
        k4a = self._sdk = _pyk4a()
        if self.recording is not None:
            if not self.recording.is_file():
                raise CaptureError(f"Azure Kinect recording '{self.recording}' does not exist; set camera.recording to an MKV file")
            playback = k4a.PyK4APlayback(str(self.recording))
            try:
                playback.open()
                resolution = playback.configuration["color_resolution"]
            except k4a.K4AException as err:
                raise CaptureError(
                    f"cannot open the Azure Kinect recording '{self.recording}': {err or 'not an MKV recording from k4arecorder'}"
                ) from None
            if resolution != k4a.ColorResolution.RES_720P:
                playback.close()
                raise CaptureError(
                    f"'{self.recording}' was recorded at {getattr(resolution, 'name', resolution)}; record with --color-mode 720p"
                )
            self._playback = playback
        else:
            device = k4a.PyK4A(
                config=k4a.Config(
                    color_resolution=k4a.ColorResolution.RES_720P,
                    color_format=k4a.ImageFormat.COLOR_BGRA32,
                    depth_mode=getattr(k4a.DepthMode, self.config.depth_mode),
                    camera_fps=getattr(k4a.FPS, f"FPS_{self.config.fps}"),
                    synchronized_images_only=True,
                ),
                device_id=self.config.device_id,
            )
            try:
                device.start()
            except k4a.K4AException as err:
                raise CaptureError(
                    f"cannot open Azure Kinect {self.config.device_id} ({err or 'failed to open'}): check it is plugged in "
                    "(USB 3 and power) and that no other program (k4aviewer, another run) holds it"
                ) from None
            self._device = device
        super().connect()

    def disconnect(self) -> None:
        """Stop the streams and release the device."""
        # Closing a device that already vanished must not mask the error that ended the session.
        with contextlib.suppress(Exception):
            if self._device is not None:
                self._device.stop()
            if self._playback is not None:
                self._playback.close()
        self._device = self._playback = None
        super().disconnect()

    def _calibration(self) -> Any:
        return self._playback.calibration if self._playback is not None else self._device.calibration

    def factory_intrinsics(self) -> tuple[Intrinsics, tuple[float, ...]]:
        """The colour camera's factory intrinsics and its (k1, k2, p1, p2, k3) distortion."""
        self._require_connected()
        calibration = self._calibration()
        colour = self._sdk.CalibrationType.COLOR
        K = np.asarray(calibration.get_camera_matrix(colour), dtype=float)
        d = [float(v) for v in np.asarray(calibration.get_distortion_coefficients(colour)).ravel()]
        intrinsics = Intrinsics(
            width_px=WIDTH_PX, height_px=HEIGHT_PX, fx_px=float(K[0, 0]), fy_px=float(K[1, 1]), cx_px=float(K[0, 2]), cy_px=float(K[1, 2])
        )
        # pyk4a gives (k1, k2, p1, p2, k3, k4, k5, k6); the rational terms k4..k6 are not modelled
        return intrinsics, (d[0], d[1], d[2], d[3], d[4])

    def capture(self) -> Frame:
        """The next frame: colour as RGB, depth transformed to the colour camera [m].

        Raises:
            CaptureError: Timeout, disconnect, end of the recording, or a frame without colour or depth.
        """
        self._require_connected()
        k4a = self._sdk
        try:
            if self._playback is not None:
                capture = self._playback.get_next_capture()
            else:
                capture = self._device.get_capture(timeout=int(self.config.timeout_s * 1000))
        except EOFError:
            raise CaptureError(f"the recording '{self.recording}' has no more frames") from None
        except k4a.K4ATimeoutException:
            raise CaptureError(
                f"no frame from the Azure Kinect within {self.config.timeout_s:g} s (camera.timeout_s): is it still connected?"
            ) from None
        except k4a.K4AException as err:
            raise CaptureError(
                f"the Azure Kinect failed ({err or 'device error'}): it may have been unplugged; reconnect it and start again"
            ) from None
        color, depth = capture.color, capture.transformed_depth
        if color is None or depth is None:
            raise CaptureError("the Azure Kinect delivered a frame without colour or depth; is the depth camera running?")
        color = np.asarray(color)
        if color.ndim == 1:  # MJPG recordings hold encoded colour
            import cv2

            decoded = cv2.imdecode(color, cv2.IMREAD_COLOR)
            if decoded is None:
                raise CaptureError("the Azure Kinect delivered a colour image that does not decode (MJPG)")
            rgb = np.asarray(cv2.cvtColor(decoded, cv2.COLOR_BGR2RGB), dtype=np.uint8)
        else:
            rgb = np.ascontiguousarray(color[:, :, 2::-1])
        if rgb.shape[:2] != (HEIGHT_PX, WIDTH_PX):
            raise CaptureError(f"the Azure Kinect delivered {rgb.shape[1]}x{rgb.shape[0]} colour; expected {WIDTH_PX}x{HEIGHT_PX}")
        depth_m = np.asarray(depth, dtype=np.float32) / 1000.0
        return Frame(color_rgb=rgb, depth_m=depth_m, timestamp_s=float(getattr(capture, "color_timestamp_usec", 0)) / 1e6)
