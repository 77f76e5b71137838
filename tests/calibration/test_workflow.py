"""The calibrate actions called as functions, without the command line, on the simulated workcell."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.calibration.workflow import (
    CalibrationEnd,
    check_calibration,
    choose_crop,
    collect_calibration,
    parse_box,
    solve_saved_samples,
    write_board,
)
from rtgrasp_robot.config.builtin import BUILTIN_CALIBRATION, builtin_file
from rtgrasp_robot.errors import UsageError
from rtgrasp_robot.geometry.calibration_file import load_calibration
from rtgrasp_robot.trials.operator import Operator
from rtgrasp_robot.workcell.schema import WorkcellConfig, build_raw, load_workcell

TRUTH = builtin_file(BUILTIN_CALIBRATION)


def cell_config(folder: Path, *overrides: str) -> WorkcellConfig:
    """The simulated workcell in ``folder``, whose camera really is where :data:`TRUTH` says."""
    (folder / "cell.yaml").write_text(f"camera:\n  type: sim\n  calibration: {TRUTH}\n")
    return load_workcell(build_raw(folder / "cell.yaml", list(overrides), {}), "cell.yaml")


def never_built(monkeypatch) -> None:
    from rtgrasp_robot.workcell import build

    def build_workcell(*args, **kwargs):
        raise AssertionError("the workcell was built before the request was checked")

    monkeypatch.setattr(build, "build_workcell", build_workcell)


def scripted(*answers: str) -> tuple[Operator, list[str]]:
    """An operator at a terminal who types ``answers`` in turn; the prompts it saw."""
    replies = iter(answers)
    prompts: list[str] = []
    return Operator(assume_yes=False, ask=lambda prompt: prompts.append(prompt) or next(replies), say=lambda text: None), prompts


def test_a_box_is_two_or_four_whole_pixels() -> None:
    assert parse_box("400,150") == (400, 150, 400, 400)
    assert parse_box("1,2,30,40") == (1, 2, 30, 40)
    for bad in ("1.5,2", "1,2,3", "-1,2", "1,2,0,5"):
        with pytest.raises(UsageError, match="--box takes"):
            parse_box(bad)


def test_the_board_is_written_with_its_description(tmp_path: Path) -> None:
    config = load_workcell(build_raw(None, ["handeye.board.square_m=0.025", "handeye.board.marker_m=0.018"], {}), "<test>")
    result = write_board(config, tmp_path / "board.pdf")
    assert result.path.read_bytes().startswith(b"%PDF")
    assert "25.0 mm" in result.description
    with pytest.raises(UsageError):
        write_board(config, tmp_path / "board.svg")


def test_eye_in_hand_in_the_sim_is_refused_before_anything_is_built(tmp_path: Path, monkeypatch) -> None:
    never_built(monkeypatch)
    config = cell_config(tmp_path, "handeye.mount=eye-in-hand")
    with pytest.raises(UsageError, match="eye-in-hand needs a camera on the flange"):
        collect_calibration(config, "cell.yaml", "lab", Operator(assume_yes=True))


@pytest.mark.parametrize("action", ["collect", "check"])
def test_a_real_robot_with_nobody_to_answer_is_refused_before_anything_is_built(tmp_path: Path, monkeypatch, action: str) -> None:
    never_built(monkeypatch)
    monkeypatch.setattr("sys.stdin.isatty", lambda: False)
    config = load_workcell(build_raw(None, [], {"driver": "bridge"}), "<test>")
    nobody = Operator(assume_yes=False)
    with pytest.raises(UsageError, match="needs an operator at a terminal"):
        if action == "collect":
            collect_calibration(config, "<test>", "lab", nobody)
        else:
            check_calibration(config, "<test>", nobody)


def test_the_crop_is_saved_in_the_calibration_with_its_preview(tmp_path: Path) -> None:
    cal = tmp_path / "lab.yaml"
    cal.write_text(TRUTH.read_text())
    config = load_workcell(build_raw(None, [f"camera.calibration={cal}"], {}), "<test>")
    result = choose_crop(config, "<test>", Operator(assume_yes=True), (400, 150, 400, 400))
    assert result.box == (400, 150, 400, 400) and result.calibration == cal and result.preview == tmp_path / "lab-crop.png"
    saved = load_calibration(cal).crop
    assert (saved.u0_px, saved.v0_px, saved.width_px, saved.height_px) == (400, 150, 400, 400)
    assert result.preview.is_file()
    with pytest.raises(UsageError, match="leaves the"):
        choose_crop(config, "<test>", Operator(assume_yes=True), (1000, 500, 400, 400))


def test_the_operator_chooses_the_crop_and_a_bad_answer_is_asked_again(tmp_path: Path) -> None:
    cal = tmp_path / "lab.yaml"
    cal.write_text(TRUTH.read_text())
    config = load_workcell(build_raw(None, [f"camera.calibration={cal}"], {}), "<test>")
    operator, prompts = scripted("500,200,400,400", "not a box", "")
    said: list[str] = []
    result = choose_crop(config, "<test>", operator, say=said.append)
    assert result.box == (500, 200, 400, 400)
    assert "(440, 165)" in prompts[0] and "(500, 200)" in prompts[1] and len(prompts) == 3
    assert any("U0,V0" in line for line in said)


def test_the_true_calibration_passes_the_check_measured_by_the_scene(tmp_path: Path) -> None:
    config = cell_config(tmp_path, f"camera.truth={TRUTH}")
    said: list[str] = []
    result = check_calibration(config, "cell.yaml", Operator(assume_yes=True), say=said.append)
    assert result.end is CalibrationEnd.DONE and result.calibration.resolve() == TRUTH.resolve()
    assert result.report.measured_by == "scene" and len(result.report.point_errors_mm) == 4
    assert result.report.max_error_mm <= result.limit_mm == config.handeye.check_limit_mm


@pytest.mark.slow
def test_a_collection_writes_samples_and_a_calibration_that_solves_again(tmp_path: Path) -> None:
    config = cell_config(tmp_path)
    shown: list[str] = []
    result = collect_calibration(config, "cell.yaml", "lab", Operator(assume_yes=True), poses=15, say=lambda text: None, show=shown.append)
    assert result.end is CalibrationEnd.DONE
    assert result.samples_dir == tmp_path / "calibration" / "lab-samples" and (result.samples_dir / "samples.yaml").is_file()
    assert shown == [f"saved {result.samples} samples to {result.samples_dir}"]
    written = result.written
    assert written.path == tmp_path / "calibration" / "lab.yaml" and written.simulated and written.result.total == result.samples
    truth = load_calibration(TRUTH).base_T_camera
    assert np.linalg.norm(load_calibration(written.path).base_T_camera[:3, 3] - truth[:3, 3]) < 2e-3
    with pytest.raises(UsageError, match="--force"):
        collect_calibration(config, "cell.yaml", "lab", Operator(assume_yes=True))
    again = solve_saved_samples(config, "cell.yaml", result.samples_dir, "again")
    assert again.path == tmp_path / "calibration" / "again.yaml"
    np.testing.assert_allclose(load_calibration(again.path).base_T_camera, load_calibration(written.path).base_T_camera, atol=1e-6)
