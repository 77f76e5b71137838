"""The ``femto`` camera against a fake pyorbbecsdk at the SDK boundary: frames, intrinsics, failures."""

from __future__ import annotations

import enum
import sys
import types
from types import SimpleNamespace

import numpy as np
import pytest

from rtgrasp_robot.cameras.femto.config_femto import FemtoCameraConfig
from rtgrasp_robot.cameras.femto.femto_camera import FemtoCamera
from rtgrasp_robot.errors import CaptureError, MissingExtraError


def fake_sdk(*, start_error: bool = False, script: list | None = None, serials: tuple[str, ...] = ("CL8F00001",)) -> types.ModuleType:
    """pyorbbecsdk's names; ``script``: successive wait_for_frames results: (rgb, depth_raw, scale), None (timeout) or "fail"."""
    m = types.ModuleType("pyorbbecsdk")

    class OBError(Exception):
        pass

    m.OBError = OBError
    m.OBSensorType = enum.Enum("OBSensorType", "COLOR_SENSOR DEPTH_SENSOR")
    m.OBFormat = enum.Enum("OBFormat", "RGB MJPG Y16")
    m.OBStreamType = enum.Enum("OBStreamType", "COLOR_STREAM DEPTH_STREAM")
    m.OBFrameAggregateOutputMode = enum.Enum("OBFrameAggregateOutputMode", "ALL_TYPE_FRAME_REQUIRE FULL_FRAME_REQUIRE")
    m.calls = []
    steps = list(script or [])

    class Frame:
        def __init__(self, data, w, h, fmt=None, scale=1.0):
            self._data, self._w, self._h, self._fmt, self._scale = data, w, h, fmt, scale

        def get_data(self):
            return self._data.tobytes()

        def get_width(self):
            return self._w

        def get_height(self):
            return self._h

        def get_format(self):
            return self._fmt

        def get_depth_scale(self):
            return self._scale

        def get_timestamp(self):
            return 2500

    class FrameSet:
        def __init__(self, rgb, depth, scale):
            h, w = rgb.shape[:2]
            self.colour = Frame(rgb, w, h, m.OBFormat.RGB)
            self.depth = Frame(depth, depth.shape[1], depth.shape[0], m.OBFormat.Y16, scale)

        def get_color_frame(self):
            return self.colour

        def get_depth_frame(self):
            return self.depth

        def as_frame_set(self):
            return self

    class Profiles:
        def __init__(self, sensor):
            self.sensor = sensor

        def get_video_stream_profile(self, w, h, fmt, fps):
            m.calls.append(("profile", self.sensor, w, h, fmt, fps))
            return (self.sensor, w, h, fmt, fps)

        def get_default_video_stream_profile(self):
            return (self.sensor, "default")

    class Config:
        def __init__(self):
            self.streams = []

        def enable_stream(self, profile):
            self.streams.append(profile)

        def set_frame_aggregate_output_mode(self, mode):
            m.calls.append(("aggregate", mode))

    class Pipeline:
        def __init__(self, device=None):
            m.calls.append(("pipeline", device))

        def get_stream_profile_list(self, sensor):
            return Profiles(sensor)

        def enable_frame_sync(self):
            pass

        def start(self, config):
            m.calls.append(("start", len(config.streams)))
            if start_error:
                raise OBError("device is busy")

        def stop(self):
            m.calls.append(("stop",))

        def wait_for_frames(self, timeout_ms):
            m.calls.append(("wait", timeout_ms))
            step = steps.pop(0) if steps else None
            if step == "fail":
                raise OBError("usb transfer failed")
            return None if step is None else FrameSet(*step)

        def get_camera_param(self):
            return SimpleNamespace(
                rgb_intrinsic=SimpleNamespace(fx=610.0, fy=609.5, cx=641.0, cy=363.0, width=1280, height=720),
                rgb_distortion=SimpleNamespace(k1=0.07, k2=-0.05, k3=0.01, k4=0.0, k5=0.0, k6=0.0, p1=0.001, p2=-0.0005),
            )

    class AlignFilter:
        def __init__(self, align_to_stream):
            assert align_to_stream is m.OBStreamType.COLOR_STREAM

        def process(self, frames):
            return frames

    class DeviceList:
        def get_count(self):
            return len(serials)

        def get_device_serial_number_by_index(self, i):
            return serials[i]

        def get_device_by_index(self, i):
            return f"device-{serials[i]}"

    class Context:
        def query_devices(self):
            return DeviceList()

    m.Pipeline, m.Config, m.AlignFilter, m.Context = Pipeline, Config, AlignFilter, Context
    return m


@pytest.fixture
def install(monkeypatch):
    def put(module):
        monkeypatch.setitem(sys.modules, "pyorbbecsdk", module)
        return module

    return put


def frames(seed: int = 0):
    rng = np.random.default_rng(seed)
    return rng.integers(0, 256, (720, 1280, 3), dtype=np.uint8), rng.integers(0, 5000, (720, 1280), dtype=np.uint16), 1.0


def test_frames_are_rgb_with_depth_aligned_to_colour_in_metres(install) -> None:
    rgb, raw, _ = frames()
    sdk = install(fake_sdk(script=[(rgb, raw, 0.5)]))
    with FemtoCamera(FemtoCameraConfig()) as camera:
        frame = camera.capture()
    assert ("profile", sdk.OBSensorType.COLOR_SENSOR, 1280, 720, sdk.OBFormat.RGB, 30) in sdk.calls
    assert ("aggregate", sdk.OBFrameAggregateOutputMode.FULL_FRAME_REQUIRE) in sdk.calls
    np.testing.assert_array_equal(frame.color_rgb, rgb)
    np.testing.assert_allclose(frame.depth_m, raw * 0.5 / 1000.0, rtol=1e-6)
    assert ("stop",) in sdk.calls


def test_factory_intrinsics_come_from_the_device(install) -> None:
    install(fake_sdk())
    with FemtoCamera(FemtoCameraConfig()) as camera:
        intrinsics, distortion = camera.factory_intrinsics()
    assert (intrinsics.fx_px, intrinsics.cy_px) == (610.0, 363.0)
    assert distortion == pytest.approx((0.07, -0.05, 0.001, -0.0005, 0.01))


def test_a_busy_camera_is_a_clear_error(install) -> None:
    install(fake_sdk(start_error=True))
    with pytest.raises(CaptureError, match="no other\\s+program"):
        FemtoCamera(FemtoCameraConfig()).connect()


def test_an_unknown_serial_names_what_is_there(install) -> None:
    install(fake_sdk(serials=("A1", "B2")))
    with pytest.raises(CaptureError, match="serial 'C3'.*2 found"):
        FemtoCamera(FemtoCameraConfig(serial="C3")).connect()


def test_a_timeout_is_an_error_not_a_hang(install) -> None:
    sdk = install(fake_sdk(script=[None]))
    with FemtoCamera(FemtoCameraConfig(timeout_s=0.25)) as camera, pytest.raises(CaptureError, match="within 0.25 s"):
        camera.capture()
    assert ("wait", 250) in sdk.calls


def test_a_disconnect_during_capture_is_a_clear_error(install) -> None:
    install(fake_sdk(script=[frames(), "fail"]))
    with FemtoCamera(FemtoCameraConfig()) as camera:
        camera.capture()
        with pytest.raises(CaptureError, match="unplugged"):
            camera.capture()


def test_without_the_sdk_the_error_names_the_extra(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pyorbbecsdk", None)
    with pytest.raises(MissingExtraError, match=r"rtgrasp-robot\[femto\]"):
        FemtoCamera(FemtoCameraConfig()).connect()
