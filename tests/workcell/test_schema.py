"""The workcell file: defaults, overrides, where paths resolve, and errors that name the file and key."""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path

import pytest

from rtgrasp_robot.cameras.files.config_files import FilesCameraConfig
from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
from rtgrasp_robot.config.loader import Tagged, to_plain
from rtgrasp_robot.errors import ConfigError, UnknownBackendError
from rtgrasp_robot.geometry.calibration_file import load_calibration
from rtgrasp_robot.workcell.schema import WorkcellConfig, build_raw, default_raw, load_workcell


def load_file(tmp_path: Path, text: str, overrides: list[str] | None = None, **backends) -> WorkcellConfig:
    path = tmp_path / "cell.yaml"
    path.write_text(text)
    return load_workcell(build_raw(path, overrides or [], backends), str(path))


def test_defaults_describe_the_simulated_workcell() -> None:
    cell = load_workcell({}, "<built-in>")
    assert (cell.robot.model, cell.driver.type, cell.camera.type, cell.predictor.type) == ("panda", "mock", "sim", "rtgrasp")
    assert cell.driver.world.type == "mujoco"
    assert (cell.camera.crop.width_px, cell.camera.crop.height_px) == (400, 400)
    assert cell.resolve(cell.camera.calibration) == builtin_file(BUILTIN_CALIBRATION)
    assert 0 < cell.motion.speed_scale <= 1


def test_plain_data_round_trips() -> None:
    assert to_plain(load_workcell(default_raw(), "<x>")) == default_raw()


def test_a_partial_file_keeps_the_other_defaults_and_resolves_paths_next_to_it(tmp_path: Path) -> None:
    cell = load_file(tmp_path, "robot: {model: fr3}\ncamera: {calibration: cal.yaml}\nmotion: {speed_scale: 0.3}\n")
    assert cell.robot.model == "fr3"
    assert cell.camera.type == "sim"
    assert cell.resolve(cell.camera.calibration) == tmp_path / "cal.yaml"
    assert cell.motion.speed_scale == 0.3
    assert cell.grasp.pregrasp_height_m == 0.10


def test_flags_override_single_values(tmp_path: Path) -> None:
    cell = load_file(tmp_path, "driver: {type: mock, time_scale: 0.5}\n", ["driver.time_scale=0", "grasp.force_n=30"], camera="files")
    assert cell.driver.time_scale == 0.0
    assert cell.grasp.force_n == 30.0
    assert isinstance(cell.camera, FilesCameraConfig)


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("robot: {modle: panda}\n", "robot.modle", "unknown key"),
        ("robot: {model: ur5}\n", "robot.model", "panda, fr3"),
        ("motion: {speed_scale: 1.5}\n", "motion.speed_scale", "<= 1"),
        ("motion: {speed_scale: fast}\n", "motion.speed_scale", "expected a number"),
        ("driver: {type: franka}\n", "driver.type", "choose one of: bridge, mock"),
        ("driver: {world: {type: bullet}}\n", "driver.world.type", "choose one of: kinematic, mujoco"),
        ("driver: {world: {timestep_s: 0.5}}\n", "driver.world.timestep_s", "<= 0.01"),
        ("camera: {crop: {width_px: 400, height_px: -1}}\n", "camera.crop.height_px", "> 0"),
        ("workspace: {x_m: [0.8, 0.2]}\n", "workspace", "lower bound"),
        ("robot: {home_q_rad: [0, 0, 0]}\n", "robot.home_q_rad", "exactly 7"),
        ("grasp: {force_n: true}\n", "grasp.force_n", "expected a number"),
    ],
)
def test_bad_values_name_the_file_and_key(tmp_path: Path, text: str, key: str, words: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_file(tmp_path, text)
    err = info.value
    assert err.source == str(tmp_path / "cell.yaml")
    assert err.key == key
    assert words in str(err)


def test_unknown_backends_list_the_choices() -> None:
    with pytest.raises(UnknownBackendError) as info:
        load_workcell({"predictor": {"type": "gpt"}}, "<x>")
    assert "geometric" in info.value.choices


def test_a_default_backend_is_named_by_key_and_looked_up_when_built() -> None:
    class ToyConfig(Tagged):
        kind = "toy"

    build = ToyConfig.default("wooden")
    with pytest.raises(LookupError, match="toy 'wooden' is not registered .*import rtgrasp_robot.workcell.backends"):
        build()

    @ToyConfig.register("wooden")
    @dataclasses.dataclass(frozen=True)
    class WoodenToyConfig(ToyConfig):
        pass

    assert isinstance(build(), WoodenToyConfig)


def test_broken_yaml_names_the_line(tmp_path: Path) -> None:
    path = tmp_path / "cell.yaml"
    path.write_text("robot:\n  model: [panda\n")
    with pytest.raises(ConfigError, match="line"):
        build_raw(path, [], {})


def test_a_set_without_equals_is_an_error() -> None:
    with pytest.raises(ConfigError, match="KEY=VALUE"):
        build_raw(None, ["motion.speed_scale"], {})


def test_a_minimal_file_outside_the_project_uses_the_built_in_calibration(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    cell = load_file(tmp_path, "robot: {model: fr3}\n")
    assert cell.resolve(cell.camera.calibration) == builtin_file(BUILTIN_CALIBRATION)
    assert load_calibration(cell.resolve(cell.camera.calibration)).intrinsics.width_px == 1280


@pytest.mark.parametrize("with_file", [False, True], ids=["built-in workcell", "workcell file elsewhere"])
def test_a_relative_path_on_the_command_line_resolves_against_the_current_folder(tmp_path: Path, monkeypatch, with_file: bool) -> None:
    (tmp_path / "cells").mkdir()
    (tmp_path / "here").mkdir()
    config = tmp_path / "cells" / "cell.yaml"
    config.write_text("camera: {truth: truth.yaml}\n")
    monkeypatch.chdir(tmp_path / "here")
    cell = load_workcell(build_raw(config if with_file else None, ["camera.calibration=cal/lab.yaml"], {}), "<test>")
    assert cell.resolve(cell.camera.calibration) == tmp_path / "here" / "cal" / "lab.yaml"
    if with_file:  # the file's own path still resolves next to it
        assert cell.resolve(cell.camera.truth) == tmp_path / "cells" / "truth.yaml"


@pytest.mark.parametrize(
    ("assignments", "key"),
    [
        (["camera.type=files", "camera.folder=frames"], "camera.folder"),
        (["camera.truth=truth.yaml"], "camera.truth"),
        (["predictor.type=grconvnet", "predictor.weights=runs/g"], "predictor.weights"),
        (["predictor.type=rtgrasp", "predictor.model=m", "predictor.adapter=a"], "predictor.adapter"),
        (["driver.type=bridge", "driver.server_public_key=keys/server.key"], "driver.server_public_key"),
    ],
)
def test_every_path_setting_from_the_command_line_is_anchored(tmp_path: Path, monkeypatch, assignments: list[str], key: str) -> None:
    monkeypatch.chdir(tmp_path)
    raw = build_raw(None, assignments, {})
    section, name = key.split(".")
    assert raw[section][name] == str(tmp_path / assignments[-1].partition("=")[2])


def test_values_that_are_not_paths_stay_as_given(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    raw = build_raw(None, ["name=lab", "driver.type=bridge", "driver.endpoint=tcp://10.0.0.2:5555"], {})
    assert (raw["name"], raw["driver"]["endpoint"]) == ("lab", "tcp://10.0.0.2:5555")


def test_an_unknown_key_on_the_command_line_is_left_for_the_loader_to_name(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    raw = build_raw(None, ["predictor.type=gpt", "predictor.weights=w"], {})
    assert raw["predictor"]["weights"] == "w"
    with pytest.raises(UnknownBackendError):
        load_workcell(raw, "<command line>")


def settings_of(cls: type, prefix: str = "") -> list[tuple[str, dataclasses.Field]]:
    """Every leaf setting of a config class, through every registered backend of its sections."""
    out = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        inner = next((a for a in typing.get_args(hints[f.name]) or (hints[f.name],) if a is not type(None)), None)
        if isinstance(inner, type) and dataclasses.is_dataclass(inner):
            kinds = list(inner._registry.values()) if issubclass(inner, Tagged) and not hasattr(inner, "type_name") else [inner]
            out += [item for kind in kinds for item in settings_of(kind, f"{prefix}{f.name}.")]
        else:
            out.append((prefix + f.name, f))
    return out


def test_every_setting_that_names_a_file_is_marked_as_a_path() -> None:
    import rtgrasp_robot.workcell.build  # noqa: F401  (registers every backend)

    leaves = settings_of(WorkcellConfig)
    unmarked = {key for key, f in leaves if ("file" in f.metadata["help"] or "folder" in f.metadata["help"]) and not f.metadata["path"]}
    assert unmarked == {"camera.crop_source", "base_dir"}
    assert {"camera.calibration", "camera.truth", "camera.folder", "predictor.weights", "driver.server_public_key"} <= {
        key for key, f in leaves if f.metadata["path"]
    }
