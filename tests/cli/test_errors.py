"""Usage and configuration errors exit 2 with one line and no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from rtgrasp_robot.cli.main import main
from tests.conftest import HOUSEHOLD, python_cli, subprocess_env


def run_main(capsys, *args: str) -> tuple[int, str]:
    rc = main(list(args))
    return rc, capsys.readouterr().err


def test_a_malformed_object_file_names_the_object_and_field(tmp_path: Path, household_doc: dict) -> None:
    doc = yaml.safe_load(yaml.safe_dump(household_doc))
    doc["objects"][4]["placements"].pop()
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(doc))
    result = subprocess.run(
        python_cli() + ["run", "--predictor", "geometric", "--objects", str(bad), "--out", str(tmp_path)],
        capture_output=True,
        check=False,
        text=True,
        env=subprocess_env(),
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    line = result.stderr.strip()
    assert "\n" not in line
    assert str(bad) in line and "objects[4] (scissors).placements" in line and "exactly 5" in line


def test_a_malformed_config_names_the_key(tmp_path: Path, capsys) -> None:
    cell = tmp_path / "cell.yaml"
    cell.write_text("motion:\n  speed_scale: 3\n")
    rc, err = run_main(capsys, "run", "--objects", str(HOUSEHOLD), "--config", str(cell), "--out", str(tmp_path))
    assert rc == 2
    assert f"{cell}: motion.speed_scale" in err and "<= 1" in err
    assert not list(tmp_path.glob("*-household")), "no session is created for a bad config"


def test_a_missing_calibration_says_how_to_make_one(tmp_path: Path, capsys) -> None:
    cell = tmp_path / "cell.yaml"
    cell.write_text("camera:\n  calibration: lab.yaml\n")
    rc, err = run_main(capsys, "run", "--objects", str(HOUSEHOLD), "--config", str(cell), "--out", str(tmp_path))
    assert rc == 2
    assert str(tmp_path / "lab.yaml") in err and "calibration/README.md" in err


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["run"], "needs an object file: --objects FILE"),
        (["run", "--predictor", "geometric", "--objects", str(HOUSEHOLD), "--limit", "0"], "--limit"),
        (["run", "--predictor", "geometric", "--objects", str(HOUSEHOLD), "--driver", "franka"], "unknown driver 'franka'"),
        (["run", "--predictor", "geometric", "--objects", str(HOUSEHOLD), "--bogus"], "unrecognized arguments"),
        (["fly"], "invalid choice"),
        (["run", "--resume", "/nonexistent/session"], "not a session folder"),
        (["replay", "/nonexistent/trial.rrd", "--summary"], "does not exist"),
    ],
)
def test_usage_errors_are_one_line(capsys, args: list[str], words: str) -> None:
    rc, err = run_main(capsys, *args)
    assert rc == 2
    assert words in err
    assert len(err.strip().splitlines()) == 1


def test_resume_refuses_a_different_workcell(tmp_path: Path, capsys, screwdriver_objects) -> None:
    assert main(["run", "--predictor", "geometric", "--objects", str(screwdriver_objects), "--limit", "1", "--out", str(tmp_path)]) == 0
    session = next(p for p in tmp_path.iterdir() if p.is_dir())
    rc, err = run_main(capsys, "run", "--resume", str(session), "--driver", "mock")
    assert rc == 2 and "drop --driver" in err


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--bridge", "tcp://127.0.0.1:5555", "--driver", "mock"], "drop --driver mock"),
        (["--bridge-server-key", "a.key", "--bridge-client-key", "b.key_secret"], "go with --bridge ENDPOINT"),
        (["--bridge", "tcp://127.0.0.1:5555", "--bridge-server-key", "a.key"], "needs both"),
        (["--bridge", "tcp://127.0.0.1:5555"], "the sim camera looks at a simulated world"),
    ],
)
def test_bad_bridge_flags_are_one_line_usage_errors(tmp_path: Path, capsys, flags, words) -> None:
    rc, err = run_main(capsys, "run", "--objects", str(HOUSEHOLD), "--out", str(tmp_path), "--yes", *flags)
    assert rc == 2
    assert words in err and "Traceback" not in err


@pytest.mark.parametrize(
    ("flags", "expected"),
    [
        (["--world", "moon"], "--world must be one of"),
        (["--world", "physics", "--driver", "mock"], "drop --driver mock"),
        (["--world", "physics", "--bridge", "tcp://127.0.0.1:5555"], "drop --bridge"),
        (["--world", "kinematic", "--bridge", "tcp://127.0.0.1:5555"], "moved by the mock driver"),
        (["--world", "physics", "--set", "robot.model=panda"], "set robot.model=fr3"),
        (["--set", "driver.world.type=physics", "--set", "robot.model=fr3"], "use run --world physics"),
    ],
)
def test_world_choices_that_cannot_work_exit_2(tmp_path: Path, capsys, flags: list[str], expected: str) -> None:
    rc, err = run_main(capsys, "run", "--objects", str(HOUSEHOLD), "--out", str(tmp_path), *flags)
    assert rc == 2, err
    assert expected in err and "Traceback" not in err
    assert not list(tmp_path.glob("*-household")), "nothing starts for a world that cannot run"


def test_the_cli_module_run_as_a_script_exits_2_on_a_usage_error() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "rtgrasp_robot.cli.main", "run", "--objects", str(HOUSEHOLD), "--limit", "0"],
        capture_output=True,
        check=False,
        text=True,
        env=subprocess_env(),
    )
    assert result.returncode == 2 and "--limit: must be a whole number, at least 1" in result.stderr, result.stderr
