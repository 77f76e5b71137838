"""``rtgrasp-robot config show`` prints the workcell a run would use, each value marked with its
source; ``config keys`` lists every key with its type, default and help."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

from rtgrasp_robot.cli.main import main
from rtgrasp_robot.config.keys import config_keys
from rtgrasp_robot.config.loader import to_plain
from rtgrasp_robot.errors import ConfigError
from rtgrasp_robot.workcell.schema import WorkcellConfig, build_raw, load_workcell
from tests.conftest import one_line_error

FILE = "motion:\n  speed_scale: 0.4\ncamera:\n  depth_noise_m: 0.001\ndriver:\n  type: mock\n  time_scale: 0.5\n"


def show(capsys, *args: str) -> tuple[dict, dict[str, str]]:
    """``config show``'s output: the YAML it prints, and each dotted key's source comment."""
    assert main(["config", "show", *args]) == 0
    out = capsys.readouterr().out
    sources, sections = {}, []
    for line in out.splitlines()[1:]:
        depth = (len(line) - len(line.lstrip())) // 2
        name = line.strip().split(":", 1)[0]
        sections = sections[:depth]
        comment = re.search(r"  # (.+)$", line)
        if comment:
            sources[".".join([*sections, name])] = comment.group(1)
        else:
            sections.append(name)
    return yaml.safe_load(out), sources


@pytest.fixture
def workcell_file(tmp_path: Path) -> Path:
    path = tmp_path / "cell.yaml"
    path.write_text(FILE)
    return path


def test_show_prints_the_workcell_a_run_loads(capsys, workcell_file: Path) -> None:
    sets = ["grasp.force_n=15", "driver.world={type: kinematic}"]
    printed, _ = show(capsys, "--config", str(workcell_file), *[a for s in sets for a in ("--set", s)])
    assert printed == to_plain(load_workcell(build_raw(workcell_file, sets, {}), str(workcell_file)))


def test_show_marks_each_value_default_file_or_command_line(capsys, workcell_file: Path) -> None:
    _, sources = show(
        capsys,
        "--config",
        str(workcell_file),
        "--set",
        "grasp.force_n=15",
        "--set",
        "motion.speed_scale=0.3",
        "--set",
        "driver.world={type: kinematic}",
    )
    assert sources["motion.speed_scale"] == "command line"  # the command line beats the file
    assert sources["grasp.force_n"] == "command line"
    assert sources["driver.world.type"] == "command line"  # given in a section written whole
    assert sources["driver.world.max_depth_m"] == "default"  # which left this one out
    assert sources["camera.depth_noise_m"] == sources["driver.time_scale"] == f"file {workcell_file}"
    assert sources["grasp.lift_height_m"] == sources["camera.type"] == sources["base_dir"] == "default"


def test_without_a_file_every_value_is_a_default_or_the_command_line(capsys) -> None:
    printed, sources = show(capsys, "--predictor", "rtgrasp", "--set", "predictor.model=m")
    assert set(sources.values()) == {"default", "command line"}
    assert sources["predictor.type"] == sources["predictor.model"] == "command line"
    assert printed["predictor"]["model"] == str(Path.cwd() / "m")  # a command-line path resolves as in a run


def test_a_backend_flag_that_changes_the_type_drops_the_file_settings_of_the_old_one(capsys, tmp_path: Path) -> None:
    path = tmp_path / "cell.yaml"
    path.write_text("driver:\n  type: mock\n  time_scale: 0.5\n")
    printed, sources = show(capsys, "--config", str(path), "--driver", "bridge", "--set", "driver.world.type=mujoco")
    assert printed["driver"]["type"] == "bridge" and "time_scale" not in printed["driver"]
    assert sources["driver.type"] == "command line"
    assert sources["driver.timeout_s"] == "default"


def test_a_bad_value_is_the_same_one_line_error_a_run_gives(capsys, workcell_file: Path) -> None:
    with pytest.raises(ConfigError) as caught:
        load_workcell(build_raw(workcell_file, ["motion.speed_scale=7"], {}), str(workcell_file))
    line = one_line_error(capsys, "config", "show", "--config", str(workcell_file), "--set", "motion.speed_scale=7")
    assert line.strip() == f"error: {caught.value}"


def test_a_missing_file_is_a_one_line_error(capsys, tmp_path: Path) -> None:
    assert str(tmp_path / "none.yaml") in one_line_error(capsys, "config", "show", "--config", str(tmp_path / "none.yaml"))


def test_keys_lists_every_key_with_its_type_default_and_help(capsys) -> None:
    assert main(["config", "keys"]) == 0
    out = capsys.readouterr().out
    assert "motion.speed_scale: number, default 0.5\n    fraction of the robot's velocity, acceleration and jerk limits\n" in out
    assert 'robot.model: one of: panda, fr3, default "panda"\n' in out
    assert 'predictor.type: one of: geometric, grconvnet, rtgrasp, rtgrasp-server, default "rtgrasp"\n' in out
    assert "predictor.adapter (predictor: rtgrasp): path or null, default null\n" in out
    assert "robot.home_q_rad: list of 7 numbers, default [0.0, " in out
    headers = [line for line in out.splitlines() if not line.startswith("    ")]
    helps = [line for line in out.splitlines() if line.startswith("    ")]
    assert len(headers) == len(helps) and all(h.strip() for h in helps)
    for name in ("name", "robot", "camera", "driver", "predictor", "table", "workspace", "motion", "grasp", "handeye", "base_dir"):
        assert any(h.startswith(name) for h in headers), name


def test_every_listed_key_and_default_is_one_the_workcell_takes() -> None:
    for info in dict.fromkeys(config_keys(WorkcellConfig)):
        if info.default == "required":
            continue
        sets = []
        if info.backend:
            kind, name = info.backend.split(" ")
            sets.append(f"{'driver.world' if kind == 'world' else kind}.type={name}")
        if info.key.startswith("driver.world.") and not info.backend.startswith("world"):
            sets.append("driver.world.type=mujoco")
        cell = load_workcell(build_raw(None, [*sets, f"{info.key}={info.default}"], {}), "<test>")
        if info.type_name.startswith("path") or info.key == "base_dir":
            continue  # a relative path given on the command line resolves against the current folder
        node = to_plain(cell)
        for part in info.key.split("."):
            node = node[part]
        assert json.dumps(node) == info.default, info


def test_keys_with_a_prefix_lists_only_those(capsys) -> None:
    assert main(["config", "keys", "grasp."]) == 0
    headers = [line for line in capsys.readouterr().out.splitlines() if not line.startswith("    ")]
    assert headers and all(h.startswith("grasp.") for h in headers)
    assert "no workcell key starts with 'gasp'" in one_line_error(capsys, "config", "keys", "gasp")


def test_without_a_file_a_bad_value_is_word_for_word_the_error_run_gives(capsys, tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    shown = one_line_error(capsys, "config", "show", "--set", "grasp.force_n=500")
    ran = one_line_error(capsys, "run", "--objects", "builtin:household.yaml", "--set", "grasp.force_n=500")
    assert shown == ran and "grasp.force_n" in shown
