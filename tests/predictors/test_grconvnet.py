"""GR-ConvNet: the network's shapes, target maps from rectangles, peak decoding, weights and the predictor."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from rtgrasp_robot.answer import parse_pose
from rtgrasp_robot.errors import ConfigError, ModelLoadError, NoGraspError
from rtgrasp_robot.evaluation.evaluate import NOMINAL_INTRINSICS
from rtgrasp_robot.llava.checksums import write_checksums
from rtgrasp_robot.predictors.grconvnet.grconvnet_predictor import BadCropError
from rtgrasp_robot.predictors.grconvnet.maps import (
    WIDTH_SCALE_PX,
    crop_to_input_px,
    decode_peak,
    input_to_crop_px,
    network_input,
    target_maps,
)
from rtgrasp_robot.predictors.grconvnet.model import WEIGHTS_FILE, Architecture, GrConvNet, load_weights, parameter_count, save_weights
from rtgrasp_robot.predictors.predictor import Observation
from rtgrasp_robot.rgbd import CropView
from rtgrasp_robot.workcell.build_context import build_context
from rtgrasp_robot.workcell.schema import load_workcell

CROP_PX, INPUT_PX = 400, 224
CENTRE_TOL_PX = 2.0  # crop pixels: one input pixel is 400 / 224 = 1.8 crop pixels
ANGLE_TOL_RAD = 1e-5


def crop(size: tuple[int, int] = (CROP_PX, CROP_PX), seed: int = 0) -> CropView:
    rng = np.random.default_rng(seed)
    h, w = size
    depth = np.full((h, w), 0.8, np.float32)
    depth[h // 3 : h // 2, w // 3 : w // 2] = 0.74  # a box on the table
    depth[:5, :5] = 0.0  # a hole
    return CropView(rng.integers(0, 255, (h, w, 3), dtype=np.uint8), depth, NOMINAL_INTRINSICS, 0, 0)


def predictor_for(weights: Path | str, **settings: object):
    config = load_workcell({"predictor": {"type": "grconvnet", "weights": str(weights), **settings}}, "<test>")
    return config.predictor.make(build_context(config, None, None))  # type: ignore[arg-type]  # no robot or world: GR-ConvNet needs neither


def test_the_network_maps_rgbd_to_four_maps_of_its_size_with_about_2m_parameters() -> None:
    network = GrConvNet(Architecture()).eval()
    assert 1.8e6 < parameter_count(network) < 2.0e6
    with torch.no_grad():
        assert network(torch.zeros(1, 4, INPUT_PX, INPUT_PX)).shape == (1, 4, INPUT_PX, INPUT_PX)
    small = GrConvNet(Architecture(input_px=48, channels=4)).eval()
    with torch.no_grad():
        assert small(torch.zeros(2, 4, 48, 48)).shape == (2, 4, 48, 48)
    with pytest.raises(ValueError, match="multiple of 4"):
        Architecture(input_px=226)


def test_the_input_is_relative_depth_then_centred_colour() -> None:
    view = crop()
    image = network_input(view.color_rgb, view.depth_m, INPUT_PX)
    assert image.shape == (4, INPUT_PX, INPUT_PX) and image.dtype == np.float32
    assert abs(float(image[0].mean())) < 1e-5 and abs(float(image[1:].mean())) < 1e-5
    assert float(image[0, 0, 0]) == pytest.approx(float(image[0, -1, -1]), abs=1e-6), "a hole takes the median depth"
    assert float(image[0, INPUT_PX * 5 // 12, INPUT_PX * 5 // 12]) < float(image[0, -1, -1]) - 0.05, "the box is nearer"
    with pytest.raises(ValueError, match="square"):
        network_input(view.color_rgb[:, :300], view.depth_m[:, :300], INPUT_PX)


def test_targets_fill_the_middle_third_of_each_rectangle() -> None:
    x, y, theta, w, h = 200.0, 150.0, 0.6, 90.0, 40.0
    maps = target_maps(np.array([[x, y, theta, w, h]]), CROP_PX, INPUT_PX)
    along, across = np.array([math.cos(theta), -math.sin(theta)]), np.array([math.sin(theta), math.cos(theta)])

    def at(offset_along: float, offset_across: float) -> np.ndarray:
        u, v = np.array([x, y]) + offset_along * along + offset_across * across
        col, row = (int(round(float(c))) for c in crop_to_input_px(np.array([u, v]), CROP_PX, INPUT_PX))
        return maps[:, row, col]

    inside = [at(0, 0), at(0.12 * w, 0), at(-0.12 * w, 0.4 * h)]
    for values in inside:
        assert values == pytest.approx([1.0, math.cos(2 * theta), math.sin(2 * theta), w * INPUT_PX / CROP_PX / WIDTH_SCALE_PX], abs=1e-6)
    for outside in (at(0.3 * w, 0), at(0, 0.7 * h), at(0.45 * w, 0)):
        assert outside.tolist() == [0.0, 0.0, 0.0, 0.0]
    assert not target_maps(np.zeros((0, 5)), CROP_PX, INPUT_PX).any()


@pytest.mark.parametrize("theta", [0.0, 0.7, -1.2, math.pi / 2 - 1e-3, -math.pi / 2])
def test_a_known_peak_decodes_to_its_grasp(theta: float) -> None:
    row, col = 71, 150
    rows, cols = np.mgrid[:INPUT_PX, :INPUT_PX]
    quality = np.exp(-((rows - row) ** 2 + (cols - col) ** 2) / (2 * 6.0**2))
    width = 0.3
    maps = np.stack(
        [quality, np.full_like(quality, math.cos(2 * theta)), np.full_like(quality, math.sin(2 * theta)), np.full_like(quality, width)]
    )
    peak = decode_peak(maps, CROP_PX)
    assert (peak.u_px, peak.v_px) == pytest.approx(tuple(input_to_crop_px(np.array([col, row]), CROP_PX, INPUT_PX)), abs=1e-9)
    assert peak.theta_rad == pytest.approx(theta, abs=ANGLE_TOL_RAD)
    assert -math.pi / 2 <= peak.theta_rad < math.pi / 2
    assert peak.width_px == pytest.approx(width * WIDTH_SCALE_PX * CROP_PX / INPUT_PX, rel=1e-5)
    assert peak.quality == pytest.approx(1.0, abs=0.15)


def test_targets_decode_back_to_their_rectangle() -> None:
    x, y, theta, w, h = 231.3, 118.8, -0.9, 66.0, 30.0
    peak = decode_peak(target_maps(np.array([[x, y, theta, w, h]]), CROP_PX, INPUT_PX), CROP_PX)
    assert math.hypot(peak.u_px - x, peak.v_px - y) < CENTRE_TOL_PX
    assert peak.theta_rad == pytest.approx(theta, abs=ANGLE_TOL_RAD)
    assert peak.width_px == pytest.approx(w, rel=1e-4)


def test_weights_round_trip_and_bad_files_name_the_file(tmp_path: Path) -> None:
    network = GrConvNet(Architecture(input_px=32, channels=4)).eval()
    path = save_weights(network, tmp_path / WEIGHTS_FILE)
    loaded = load_weights(tmp_path)
    image = torch.randn(1, 4, 32, 32, generator=torch.Generator().manual_seed(0))
    with torch.no_grad():
        assert torch.equal(network(image), loaded(image))
    assert loaded.architecture == network.architecture
    with pytest.raises(ModelLoadError, match=f"{tmp_path / 'elsewhere' / WEIGHTS_FILE}.*no such weights file"):
        load_weights(tmp_path / "elsewhere" / WEIGHTS_FILE)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ModelLoadError, match=f"{path}: predictor.weights: not a readable safetensors file"):
        load_weights(tmp_path)
    from safetensors.torch import save_file

    save_file({"w": torch.zeros(2)}, str(path))
    with pytest.raises(ModelLoadError, match="not GR-ConvNet weights"):
        load_weights(path)


def constant_heads(network: GrConvNet, quality: float, theta: float, width: float) -> GrConvNet:
    """Make every map constant: the heads' weights zero, their biases the values."""
    with torch.no_grad():
        network.heads.weight.zero_()
        network.heads.bias.copy_(torch.tensor([quality, math.cos(2 * theta), math.sin(2 * theta), width]))
    return network


def test_the_predictor_loads_weights_and_predicts_on_a_crop(tmp_path: Path) -> None:
    theta = -0.4
    save_weights(constant_heads(GrConvNet(Architecture(input_px=64, channels=4)), 0.9, theta, 0.25), tmp_path / WEIGHTS_FILE)
    predictor = predictor_for(tmp_path)
    prediction = predictor.predict(Observation(crop(), "grasp it"))
    assert prediction.theta_rad == pytest.approx(theta, abs=ANGLE_TOL_RAD)
    assert prediction.width_px == pytest.approx(0.25 * WIDTH_SCALE_PX * CROP_PX / 64, rel=1e-5)
    assert 0.0 <= prediction.x < 1.0 and 0.0 <= prediction.y < 1.0
    pose = parse_pose(prediction.text)
    assert (pose.x, pose.y, pose.theta_rad) == pytest.approx((prediction.x, prediction.y, prediction.theta_rad), abs=5e-4)
    assert "GR-ConvNet" in prediction.text and f"{prediction.width_px:.0f} px" in prediction.text
    assert set(prediction.timings_s or {}) == {"network", "decode"}
    with pytest.raises(NoGraspError, match="below predictor.min_quality 0.95"):
        predictor_for(tmp_path, min_quality=0.95).predict(Observation(crop(), "grasp it"))
    with pytest.raises(BadCropError, match="square"):
        predictor.predict(Observation(crop((400, 300)), "grasp it"))


def test_a_missing_weights_file_says_how_to_get_one(tmp_path: Path) -> None:
    with pytest.raises(ModelLoadError, match=f"{tmp_path / WEIGHTS_FILE}: predictor.weights: no such weights file; train one"):
        predictor_for(tmp_path)
    with pytest.raises(ConfigError, match="predictor.device.*use auto, cpu, cuda or cuda:N"):
        predictor_for(tmp_path, device="gpu0")


def test_a_folder_with_checksums_is_checked_before_its_weights_load(tmp_path: Path) -> None:
    path = save_weights(GrConvNet(Architecture(input_px=32, channels=4)), tmp_path / WEIGHTS_FILE)
    write_checksums(tmp_path)
    assert load_weights(tmp_path).architecture.input_px == 32
    data = bytearray(path.read_bytes())
    data[-1] ^= 0x01
    path.write_bytes(bytes(data))
    with pytest.raises(ModelLoadError, match=f"{path}: predictor.weights: this file's SHA-256 differs from checksums.sha256"):
        load_weights(tmp_path)
    path.unlink()
    with pytest.raises(ModelLoadError, match=f"{path}: predictor.weights: this file of the model is missing"):
        load_weights(path)
