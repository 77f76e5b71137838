"""The Orbbec Femto Bolt through pyorbbecsdk2 (imported as ``pyorbbecsdk``).

Colour is RGB 1280x720; depth is aligned to colour by the SDK's ``AlignFilter`` and scaled to
metres with the frame's depth scale. Every SDK failure becomes a
:class:`~rtgrasp_robot.errors.CaptureError`: no device or a busy one when connecting, and a
timeout (``timeout_s``) when no frame comes. ``wait_for_frames`` always gets a timeout.
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np

from rtgrasp_robot.cameras.camera import Camera
from rtgrasp_robot.cameras.femto.config_femto import FemtoCameraConfig
from rtgrasp_robot.errors import CaptureError, MissingExtraError
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.rgbd import Frame

WIDTH_PX, HEIGHT_PX = 1280, 720


def _sdk() -> Any:
    try:
        import pyorbbecsdk
    except ImportError:
        raise MissingExtraError("pyorbbecsdk (pip package 'pyorbbecsdk2')", "femto") from None
    return pyorbbecsdk


class FemtoCamera(Camera):
    """An Orbbec Femto Bolt.

    Args:
        config: Device settings.
    """

    def __init__(self, config: FemtoCameraConfig) -> None:
        super().__init__()
        self.config = config
        self._ob: Any = None
        self._pipeline: Any = None
        self._align: Any = None

    def _open_pipeline(self, ob: Any) -> Any:
        if not self.config.serial:
            return ob.Pipeline()
        devices = ob.Context().query_devices()
        for i in range(devices.get_count()):
            if devices.get_device_serial_number_by_index(i) == self.config.serial:
                return ob.Pipeline(devices.get_device_by_index(i))
        raise CaptureError(
            f"no Orbbec camera with serial {self.config.serial!r} is connected ({devices.get_count()} found); check camera.serial"
        )

    def connect(self) -> None:
        """Open the camera and start RGB and depth, synchronised.

        Raises:
            MissingExtraError: pyorbbecsdk2 is not installed.
            CaptureError: No camera, a busy one, or no 1280x720 RGB mode.
        """
        ob = self._ob = _sdk()
        try:
            pipeline = self._open_pipeline(ob)
            colour = pipeline.get_stream_profile_list(ob.OBSensorType.COLOR_SENSOR).get_video_stream_profile(
                WIDTH_PX, HEIGHT_PX, ob.OBFormat.RGB, self.config.fps
            )
            depth = pipeline.get_stream_profile_list(ob.OBSensorType.DEPTH_SENSOR).get_default_video_stream_profile()
            config = ob.Config()
            config.enable_stream(colour)
            config.enable_stream(depth)
            config.set_frame_aggregate_output_mode(ob.OBFrameAggregateOutputMode.FULL_FRAME_REQUIRE)
            pipeline.enable_frame_sync()
            pipeline.start(config)
        except ob.OBError as err:
            raise CaptureError(
                f"cannot start the Orbbec camera ({err}): check it is plugged in (USB 3 or Ethernet, with power), that no other "
                "program (OrbbecViewer, another run) holds it, and that it offers 1280x720 RGB"
            ) from None
        self._pipeline = pipeline
        self._align = ob.AlignFilter(align_to_stream=ob.OBStreamType.COLOR_STREAM)
        super().connect()

    def disconnect(self) -> None:
        """Stop the pipeline."""
        if self._pipeline is not None:
            with contextlib.suppress(Exception):  # a vanished device must not mask the error that ended the session
                self._pipeline.stop()
        self._pipeline = None
        super().disconnect()

    def factory_intrinsics(self) -> tuple[Intrinsics, tuple[float, ...]]:
        """The colour camera's factory intrinsics and its (k1, k2, p1, p2, k3) distortion."""
        self._require_connected()
        param = self._pipeline.get_camera_param()
        k, d = param.rgb_intrinsic, param.rgb_distortion
        if (int(k.width), int(k.height)) != (WIDTH_PX, HEIGHT_PX):
            raise CaptureError(f"the Orbbec camera reports intrinsics for {k.width}x{k.height}, not {WIDTH_PX}x{HEIGHT_PX}")
        intrinsics = Intrinsics(
            width_px=WIDTH_PX, height_px=HEIGHT_PX, fx_px=float(k.fx), fy_px=float(k.fy), cx_px=float(k.cx), cy_px=float(k.cy)
        )
        return intrinsics, (float(d.k1), float(d.k2), float(d.p1), float(d.p2), float(d.k3))

    def capture(self) -> Frame:
        """The next synchronised frame: RGB, and depth aligned to it [m].

        Raises:
            CaptureError: Timeout, disconnect, or an incomplete frame.
        """
        self._require_connected()
        ob = self._ob
        try:
            frames = self._pipeline.wait_for_frames(int(self.config.timeout_s * 1000))
            if frames is None:
                raise CaptureError(
                    f"no frame from the Orbbec camera within {self.config.timeout_s:g} s (camera.timeout_s): is it still connected?"
                )
            aligned = self._align.process(frames)
            frameset = aligned.as_frame_set() if aligned is not None else None
        except ob.OBError as err:
            raise CaptureError(f"the Orbbec camera failed ({err}): it may have been unplugged; reconnect it and start again") from None
        colour = frameset.get_color_frame() if frameset is not None else None
        depth = frameset.get_depth_frame() if frameset is not None else None
        if colour is None or depth is None:
            raise CaptureError("the Orbbec camera delivered a frame without colour or aligned depth")
        w, h = colour.get_width(), colour.get_height()
        if colour.get_format() != ob.OBFormat.RGB or (w, h) != (WIDTH_PX, HEIGHT_PX):
            raise CaptureError(f"the Orbbec camera delivered {w}x{h} {colour.get_format()}; expected {WIDTH_PX}x{HEIGHT_PX} RGB")
        rgb = np.frombuffer(colour.get_data(), dtype=np.uint8).reshape(h, w, 3).copy()
        raw = np.frombuffer(depth.get_data(), dtype=np.uint16).reshape(depth.get_height(), depth.get_width())
        if raw.shape != (h, w):
            raise CaptureError(f"aligned depth is {raw.shape[1]}x{raw.shape[0]}, colour {w}x{h}: the alignment failed")
        depth_m = raw.astype(np.float32) * float(depth.get_depth_scale()) / 1000.0
        return Frame(color_rgb=rgb, depth_m=depth_m, timestamp_s=float(colour.get_timestamp()) / 1000.0)
