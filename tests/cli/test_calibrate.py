"""``rtgrasp-robot calibrate`` in the simulated workcell: collect, solve, check, crop, board; and
a calibration it writes used by ``run``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from rtgrasp_robot.cli.main import EXIT_FAILURE, EXIT_USAGE, main
from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
from rtgrasp_robot.geometry.calibration_file import DIRECTION, load_calibration, write_calibration
from rtgrasp_robot.geometry.transforms import invert, rotation_angle_rad
from tests.conftest import write_objects

TRUTH = builtin_file(BUILTIN_CALIBRATION)


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory) -> Path:
    """A workcell folder in which ``calibrate --name lab`` has run once; what it printed is in ``printed.txt``."""
    import contextlib
    import io

    folder = tmp_path_factory.mktemp("cell")
    (folder / "cell.yaml").write_text(f"camera:\n  type: sim\n  calibration: {TRUTH}\n  texture_variation: 3.0\n")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["calibrate", "--config", str(folder / "cell.yaml"), "--name", "lab"]) == 0
    (folder / "printed.txt").write_text(printed.getvalue())
    return folder


def test_calibrate_prints_how_to_try_it_against_the_sims_ground_truth(calibrated: Path) -> None:
    lab = calibrated / "calibration" / "lab.yaml"
    printed = (calibrated / "printed.txt").read_text()
    assert f"rtgrasp-robot calibrate check --calibration {lab} --sim-truth" in printed
    assert f"rtgrasp-robot run --objects household.yaml --set camera.calibration={lab} --sim-truth" in printed
    assert "camera.truth" not in printed


def test_sim_truth_is_the_built_in_calibration_and_an_explicit_set_wins(tmp_path: Path) -> None:
    import argparse

    from rtgrasp_robot.cli.options import sim_truth_overrides
    from rtgrasp_robot.workcell.schema import build_raw, load_workcell

    assert sim_truth_overrides(argparse.Namespace(sim_truth=False)) == []
    overrides = sim_truth_overrides(argparse.Namespace(sim_truth=True))
    assert overrides == [f"camera.truth={TRUTH.resolve()}"]
    assert load_workcell(build_raw(None, overrides, {}), "<test>").camera.scene_calibration() == str(TRUTH.resolve())
    other = tmp_path / "other.yaml"
    explicit = load_workcell(build_raw(None, [*overrides, f"camera.truth={other}"], {}), "<test>")
    assert explicit.camera.scene_calibration() == str(other)


def test_calibrate_writes_a_calibration_run_can_read(calibrated: Path) -> None:
    path = calibrated / "calibration" / "lab.yaml"
    cal = load_calibration(path)
    truth = load_calibration(TRUTH)
    assert np.linalg.norm(cal.base_T_camera[:3, 3] - truth.base_T_camera[:3, 3]) < 2e-3
    assert math.degrees(rotation_angle_rad(cal.base_T_camera[:3, :3], truth.base_T_camera[:3, :3])) < 0.2
    doc = yaml.safe_load(path.read_text())
    assert doc["direction"] == DIRECTION
    he = cal.hand_eye
    assert he.mount == "eye-to-hand" and he.samples_total >= 15 and he.samples_used >= 15
    assert {m.method for m in he.methods} == {"tsai", "park", "horaud", "andreff", "daniilidis", "li", "shah", "refined"}
    assert len(he.per_sample) == he.samples_used and he.residuals.translation_rms_mm < 5.0
    assert he.software.opencv and he.date.endswith("Z") and he.tcp_T_board is not None
    assert cal.intrinsics == truth.intrinsics
    samples = calibrated / "calibration" / "lab-samples"
    saved = yaml.safe_load((samples / "samples.yaml").read_text())
    assert len(saved["samples"]) == he.samples_total
    first = saved["samples"][0]
    assert (samples / first["image"]).is_file() and len(first["corner_ids"]) == len(first["corners_px"]) and len(first["q_rad"]) == 7


def test_an_existing_calibration_is_not_overwritten(calibrated: Path, capsys) -> None:
    assert main(["calibrate", "--config", str(calibrated / "cell.yaml"), "--name", "lab"]) == EXIT_USAGE
    assert "--force" in capsys.readouterr().err


def test_saved_samples_solve_again(calibrated: Path, capsys) -> None:
    rc = main(
        [
            "calibrate",
            "solve",
            "--config",
            str(calibrated / "cell.yaml"),
            "--samples",
            str(calibrated / "calibration" / "lab-samples"),
            "--name",
            "again",
            "--redetect",
        ]
    )
    assert rc == 0
    a = load_calibration(calibrated / "calibration" / "lab.yaml").base_T_camera
    b = load_calibration(calibrated / "calibration" / "again.yaml").base_T_camera
    np.testing.assert_allclose(a, b, atol=1e-6)
    assert "refined" in capsys.readouterr().out


def test_check_passes_for_the_calibration_and_measures_against_the_scene(calibrated: Path, capsys) -> None:
    rc = main(
        [
            "calibrate",
            "check",
            "--config",
            str(calibrated / "cell.yaml"),
            "--calibration",
            str(calibrated / "calibration" / "lab.yaml"),
            "--sim-truth",
        ]
    )
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "measured by scene" in out
    errors = [float(v) for v in out.split("pointing error (measured by scene): ")[1].split(" mm")[0].split(", ")]
    assert len(errors) == 4 and max(errors) < 2.0


def test_an_inverted_calibration_fails_the_check_loudly(calibrated: Path, tmp_path: Path, capsys) -> None:
    good = load_calibration(calibrated / "calibration" / "lab.yaml")
    inverted = write_calibration(
        tmp_path / "inverted.yaml",
        name="inverted",
        base_T_camera=invert(good.base_T_camera),
        intrinsics=good.intrinsics,
        distortion=good.distortion,
    )
    rc = main(
        ["calibrate", "check", "--config", str(calibrated / "cell.yaml"), "--calibration", str(inverted), "--set", f"camera.truth={TRUTH}"]
    )
    err = capsys.readouterr().err
    assert rc == EXIT_FAILURE
    assert "calibration check FAILED" in err and "camera_T_base, not base_T_camera" in err and "did not move" in err


def test_a_file_that_states_the_other_direction_is_refused(tmp_path: Path) -> None:
    doc = yaml.safe_load(TRUTH.read_text())
    doc["direction"] = "p_camera = camera_T_base @ p_base"
    (tmp_path / "cal.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(Exception, match="invert it"):
        load_calibration(tmp_path / "cal.yaml")


def test_a_corrupt_calibration_file_says_what_to_do(tmp_path: Path, capsys) -> None:
    (tmp_path / "broken.yaml").write_text("format: rtgrasp-calibration/1\nbase_T_camera: [[1, 0, 0, 0], [0, 1\n")
    assert main(["calibrate", "check", "--calibration", str(tmp_path / "broken.yaml")]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "not valid YAML" in err and "run 'rtgrasp-robot calibrate' again" in err


def test_too_few_poses_and_a_missing_name_are_usage_errors(capsys) -> None:
    assert main(["calibrate", "--name", "x", "--poses", "5"]) == EXIT_USAGE
    assert "at least 15" in capsys.readouterr().err
    assert main(["calibrate"]) == EXIT_USAGE
    assert "--name" in capsys.readouterr().err


def test_the_printable_board(tmp_path: Path, capsys) -> None:
    assert (
        main(
            [
                "calibrate",
                "board",
                "--out",
                str(tmp_path / "board.pdf"),
                "--set",
                "handeye.board.squares_x=9",
                "--set",
                "handeye.board.square_m=0.025",
                "--set",
                "handeye.board.marker_m=0.018",
            ]
        )
        == 0
    )
    assert (tmp_path / "board.pdf").read_bytes().startswith(b"%PDF")
    assert "9x5 squares of 25.0 mm" in capsys.readouterr().out
    assert main(["calibrate", "board", "--out", str(tmp_path / "board.svg")]) == EXIT_USAGE


def test_the_crop_is_saved_with_the_calibration_and_run_uses_it(tmp_path: Path, capsys) -> None:
    from rtgrasp_robot.workcell.build import build_workcell
    from rtgrasp_robot.workcell.schema import load_workcell

    cal = tmp_path / "lab.yaml"
    cal.write_text(TRUTH.read_text())
    assert main(["calibrate", "crop", "--calibration", str(cal), "--box", "400,150"]) == 0
    saved = load_calibration(cal)
    assert (saved.crop.u0_px, saved.crop.v0_px, saved.crop.width_px, saved.crop.height_px) == (400, 150, 400, 400)
    assert (tmp_path / "lab-crop.png").is_file()
    cell = build_workcell(load_workcell({"camera": {"calibration": str(cal)}}, "<test>"), "<test>", with_predictor=False)
    assert (cell.crop.u0_px, cell.crop.v0_px) == (400, 150)
    assert main(["calibrate", "crop", "--calibration", str(cal), "--box", "1000,500"]) == EXIT_USAGE
    assert "leaves the" in capsys.readouterr().err


def success_rate(logs: Path) -> tuple[int, int]:
    (session,) = [p for p in logs.iterdir() if p.is_dir()]
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    return sum(r["status"] == "success" for r in records), len(records)


@pytest.mark.slow
def test_end_to_end_run_with_the_written_calibration_does_no_worse(calibrated: Path, tmp_path: Path, household_doc: dict, capsys) -> None:
    objects = write_objects(tmp_path / "objects.yaml", household_doc, ["screwdriver", "soda_can", "toy_block"])
    cell = str(calibrated / "cell.yaml")
    assert main(["run", "--config", cell, "--objects", str(objects), "--out", str(tmp_path / "truth")]) == 0
    estimate = calibrated / "calibration" / "lab.yaml"
    assert (
        main(
            [
                "run",
                "--config",
                cell,
                "--objects",
                str(objects),
                "--out",
                str(tmp_path / "estimate"),
                "--set",
                f"camera.calibration={estimate}",
                "--sim-truth",
            ]
        )
        == 0
    )
    truth_ok, n = success_rate(tmp_path / "truth")
    estimate_ok, m = success_rate(tmp_path / "estimate")
    print(f"success with the ground-truth calibration {truth_ok}/{n}, with the calibrated one {estimate_ok}/{m}")
    assert n == m == 15
    assert estimate_ok >= truth_ok


def test_the_kinematic_world_and_eye_in_hand_in_the_sim_are_usage_errors(capsys) -> None:
    assert main(["calibrate", "--name", "k", "--set", "driver.world.type=kinematic"]) == EXIT_USAGE
    assert "cannot show a calibration board" in capsys.readouterr().err
    assert main(["calibrate", "--name", "e", "--eye-in-hand"]) == EXIT_USAGE
    assert "eye-in-hand needs a camera on the flange" in capsys.readouterr().err


def test_eye_in_hand_in_the_sim_is_refused_before_the_workcell_is_built(monkeypatch, capsys) -> None:
    from rtgrasp_robot.workcell import build

    def build_workcell(*args, **kwargs):
        raise AssertionError("the workcell was built before the options were checked")

    monkeypatch.setattr(build, "build_workcell", build_workcell)
    assert main(["calibrate", "--name", "e", "--eye-in-hand"]) == EXIT_USAGE
    assert "eye-in-hand needs a camera on the flange" in capsys.readouterr().err


def test_the_sims_ground_truth_is_never_overwritten(capsys) -> None:
    assert main(["calibrate", "--name", "sim", "--force"]) == EXIT_USAGE
    assert "ground truth" in capsys.readouterr().err


def test_the_crop_can_be_chosen_at_the_terminal(tmp_path: Path, monkeypatch, capsys) -> None:
    cal = tmp_path / "lab.yaml"
    cal.write_text(TRUTH.read_text())
    answers = iter(["500,200,400,400", "not a box", ""])
    prompts: list[str] = []
    monkeypatch.setattr("sys.stdin.isatty", lambda: True)
    monkeypatch.setattr("builtins.input", lambda prompt: prompts.append(prompt) or next(answers))
    assert main(["calibrate", "crop", "--calibration", str(cal)]) == 0
    saved = load_calibration(cal).crop
    assert (saved.u0_px, saved.v0_px) == (500, 200)
    assert "(440, 165)" in prompts[0] and "(500, 200)" in prompts[1] and "lab-crop.png" in prompts[0]
    assert "U0,V0" in capsys.readouterr().err, "a bad answer is explained and asked again"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["calibrate", "check", "--driver", "bridge"], "calibrate check moves a real robot and needs an operator at a terminal"),
        (["calibrate", "crop", "--driver", "bridge"], "calibrate crop without --box asks the operator at a terminal"),
        (["calibrate", "--name", "lab", "--driver", "bridge"], "this driver moves a real robot and needs an operator at a terminal"),
    ],
)
def test_an_action_that_needs_an_operator_is_refused_before_the_workcell_is_built(
    monkeypatch, capsys, argv: list[str], message: str
) -> None:
    from rtgrasp_robot.workcell import build

    def build_workcell(*args, **kwargs):
        raise AssertionError("the workcell was built before the options were checked")

    monkeypatch.setattr(build, "build_workcell", build_workcell)
    monkeypatch.setattr("sys.stdin.isatty", lambda: False)
    assert main(argv) == EXIT_USAGE
    assert message in capsys.readouterr().err
