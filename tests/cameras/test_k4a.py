"""The ``k4a`` camera against a fake pyk4a at the SDK boundary: frames, intrinsics, failures."""

from __future__ import annotations

import enum
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.cameras.k4a.config_k4a import K4aCameraConfig
from rtgrasp_robot.cameras.k4a.k4a_camera import K4aCamera
from rtgrasp_robot.errors import CaptureError, MissingExtraError

K = np.array([[605.1, 0.0, 638.2], [0.0, 604.8, 367.9], [0.0, 0.0, 1.0]])
DIST8 = np.array([0.41, -2.6, 0.0007, -0.0002, 1.5, 0.29, -2.4, 1.4])


def fake_pyk4a(*, start_error: bool = False, script: list | None = None, resolution: str = "RES_720P") -> types.ModuleType:
    """A module with pyk4a's names; ``script`` lists what successive captures do:
    a (color_bgra, depth_mm) pair, "timeout", "fail" or "eof"."""
    m = types.ModuleType("pyk4a")

    class K4AException(Exception):
        pass

    class K4ATimeoutException(K4AException):
        pass

    m.K4AException, m.K4ATimeoutException = K4AException, K4ATimeoutException
    m.ColorResolution = enum.Enum("ColorResolution", "OFF RES_720P RES_1080P")
    m.ImageFormat = enum.Enum("ImageFormat", "COLOR_MJPG COLOR_NV12 COLOR_YUY2 COLOR_BGRA32")
    m.DepthMode = enum.Enum("DepthMode", "OFF NFOV_2X2BINNED NFOV_UNBINNED WFOV_2X2BINNED WFOV_UNBINNED PASSIVE_IR")
    m.FPS = enum.Enum("FPS", "FPS_5 FPS_15 FPS_30")
    m.CalibrationType = enum.Enum("CalibrationType", "DEPTH COLOR")
    m.calls = []
    steps = list(script or [])

    class Calibration:
        def get_camera_matrix(self, which):
            assert which is m.CalibrationType.COLOR
            return K.copy()

        def get_distortion_coefficients(self, which):
            return DIST8.copy()

    class Capture:
        def __init__(self, color, depth):
            self.color, self.transformed_depth, self.color_timestamp_usec = color, depth, 1_500_000

    def next_capture():
        step = steps.pop(0) if steps else "timeout"
        if step == "timeout":
            raise K4ATimeoutException()
        if step == "fail":
            raise K4AException("device lost")
        if step == "eof":
            raise EOFError()
        return Capture(*step)

    class Config:
        def __init__(self, **kwargs):
            self.kwargs = kwargs

    class PyK4A:
        def __init__(self, config=None, device_id=0):
            self.config, self.device_id = config, device_id
            self.calibration = Calibration()

        def start(self):
            m.calls.append(("start", self.device_id, self.config.kwargs))
            if start_error:
                raise K4AException("Failed to open device")

        def stop(self):
            m.calls.append(("stop",))

        def get_capture(self, timeout=-1):
            m.calls.append(("get_capture", timeout))
            return next_capture()

    class PyK4APlayback:
        def __init__(self, path):
            self.path = path
            self.calibration = Calibration()

        def open(self):
            m.calls.append(("open", self.path))

        def close(self):
            m.calls.append(("close",))

        @property
        def configuration(self):
            return {"color_resolution": getattr(m.ColorResolution, resolution), "color_format": m.ImageFormat.COLOR_BGRA32}

        def get_next_capture(self):
            return next_capture()

    m.Config, m.PyK4A, m.PyK4APlayback = Config, PyK4A, PyK4APlayback
    return m


def frame_pair(seed: int = 0):
    rng = np.random.default_rng(seed)
    bgra = rng.integers(0, 256, (720, 1280, 4), dtype=np.uint8)
    depth_mm = rng.integers(0, 4000, (720, 1280), dtype=np.uint16)
    return bgra, depth_mm


@pytest.fixture
def install(monkeypatch):
    def put(module):
        monkeypatch.setitem(sys.modules, "pyk4a", module)
        return module

    return put


def test_frames_are_rgb_with_depth_in_metres_aligned_to_colour(install) -> None:
    bgra, depth_mm = frame_pair()
    sdk = install(fake_pyk4a(script=[(bgra, depth_mm)]))
    with K4aCamera(K4aCameraConfig()) as camera:
        frame = camera.capture()
    start = sdk.calls[0]
    assert start[2]["color_resolution"] is sdk.ColorResolution.RES_720P and start[2]["synchronized_images_only"] is True
    assert start[2]["depth_mode"] is sdk.DepthMode.NFOV_UNBINNED and start[2]["camera_fps"] is sdk.FPS.FPS_30
    np.testing.assert_array_equal(frame.color_rgb, bgra[:, :, [2, 1, 0]])
    np.testing.assert_allclose(frame.depth_m, depth_mm / 1000.0, rtol=1e-6)
    assert frame.timestamp_s == pytest.approx(1.5)
    assert ("stop",) in sdk.calls


def test_factory_intrinsics_come_from_the_device(install) -> None:
    install(fake_pyk4a())
    with K4aCamera(K4aCameraConfig()) as camera:
        intrinsics, distortion = camera.factory_intrinsics()
    assert (intrinsics.width_px, intrinsics.height_px) == (1280, 720)
    np.testing.assert_allclose(intrinsics.matrix, K)
    assert distortion == pytest.approx(tuple(DIST8[:5]))


def test_a_missing_or_busy_device_is_a_clear_error(install) -> None:
    install(fake_pyk4a(start_error=True))
    with pytest.raises(CaptureError, match="plugged in.*no other program"):
        K4aCamera(K4aCameraConfig(device_id=1)).connect()


def test_a_timeout_is_an_error_not_a_hang(install) -> None:
    sdk = install(fake_pyk4a(script=["timeout"]))
    with K4aCamera(K4aCameraConfig(timeout_s=0.5)) as camera, pytest.raises(CaptureError, match="within 0.5 s"):
        camera.capture()
    assert ("get_capture", 500) in sdk.calls, "the SDK must be given a finite timeout"


def test_an_unplugged_device_is_a_clear_error(install) -> None:
    install(fake_pyk4a(script=[frame_pair(), "fail"]))
    with K4aCamera(K4aCameraConfig()) as camera:
        camera.capture()
        with pytest.raises(CaptureError, match="unplugged"):
            camera.capture()


def test_an_mkv_recording_plays_back_through_the_same_interface(install, tmp_path: Path) -> None:
    mkv = tmp_path / "session.mkv"
    mkv.write_bytes(b"\x1a\x45\xdf\xa3")
    first, second = frame_pair(1), frame_pair(2)
    sdk = install(fake_pyk4a(script=[first, second, "eof"]))
    with K4aCamera(K4aCameraConfig(recording=str(mkv)), recording=mkv) as camera:
        a, b = camera.capture(), camera.capture()
        intrinsics, _ = camera.factory_intrinsics()
        with pytest.raises(CaptureError, match="no more frames"):
            camera.capture()
    np.testing.assert_array_equal(a.color_rgb, first[0][:, :, [2, 1, 0]])
    np.testing.assert_array_equal(b.color_rgb, second[0][:, :, [2, 1, 0]])
    assert intrinsics.fx_px == pytest.approx(K[0, 0])
    assert ("open", str(mkv)) in sdk.calls and not any(c[0] == "start" for c in sdk.calls)


def test_a_recording_at_another_resolution_is_refused(install, tmp_path: Path) -> None:
    mkv = tmp_path / "big.mkv"
    mkv.write_bytes(b"x")
    install(fake_pyk4a(resolution="RES_1080P"))
    with pytest.raises(CaptureError, match="720p"):
        K4aCamera(K4aCameraConfig(), recording=mkv).connect()


def test_without_pyk4a_the_error_names_the_extra(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pyk4a", None)
    with pytest.raises(MissingExtraError, match=r"rtgrasp-robot\[k4a\]"):
        K4aCamera(K4aCameraConfig()).connect()


def test_the_workcell_selects_it_by_name(install) -> None:
    from rtgrasp_robot.workcell.schema import load_workcell

    cell = load_workcell({"camera": {"type": "k4a", "depth_mode": "WFOV_UNBINNED", "timeout_s": 1.0}}, "<test>")
    assert isinstance(cell.camera, K4aCameraConfig) and cell.camera.depth_mode == "WFOV_UNBINNED"
