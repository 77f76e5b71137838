"""The rtgrasp predictor on tiny LLaVA models built in code: loading, constraints, training, the loop."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.answer import ANSWER_FORMATS, Pose, answer_format, parse_pose, write_variant_file
from rtgrasp_robot.errors import AnswerParseError, ModelLoadError
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.geometry.windows import ObjectWindow, write_window_file
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
from rtgrasp_robot.predictors.predictor import Observation
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import BadObservationError, RtGraspPredictor, TableView
from rtgrasp_robot.rgbd import CropView

CROP_K = Intrinsics(width_px=400, height_px=400, fx_px=600.0, fy_px=600.0, cx_px=200.0, cy_px=200.0)
INSTRUCTION = "Predict a grasp pose for the object in the image."


def observation(image: np.ndarray) -> Observation:
    return Observation(CropView(image, np.zeros(image.shape[:2], np.float32), CROP_K, 0, 0), INSTRUCTION)


def predictor(model_dir: Path, **settings) -> RtGraspPredictor:
    return RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir), **settings), model_dir=model_dir)


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory) -> Path:
    return build_tiny_vlm(tmp_path_factory.mktemp("tiny") / "model")


@pytest.mark.slow
def test_with_constraints_every_answer_of_a_random_model_parses(tiny_dir: Path) -> None:
    model = predictor(tiny_dir, max_reasoning_tokens=24)
    rng = np.random.default_rng(0)
    for _ in range(20):
        prediction = model.predict(observation(rng.integers(0, 256, (400, 400, 3), dtype=np.uint8)))
        assert 0 <= prediction.x <= 1 and 0 <= prediction.y <= 1
        assert -math.pi / 2 <= prediction.theta_rad < math.pi / 2
        assert parse_pose(prediction.text) == Pose(prediction.x, prediction.y, prediction.theta_rad)
        assert set(prediction.timings_s) == {"preprocess", "reasoning", "pose"}


@pytest.mark.parametrize("variant", list(ANSWER_FORMATS))
def test_with_constraints_a_random_model_writes_each_variants_own_answer(tiny_dir: Path, variant: str) -> None:
    model = predictor(tiny_dir, max_reasoning_tokens=8, variant=variant)
    fmt = answer_format(variant)
    assert model.variant == variant and model.answer_format is fmt
    for seed in range(3):
        prediction = model.predict(observation(np.random.default_rng(seed).integers(0, 256, (400, 400, 3), dtype=np.uint8)))
        assert re.fullmatch(fmt.regex, prediction.text.splitlines()[-1] if fmt.reasoning else prediction.text), prediction.text
        assert fmt.parse(prediction.text) == Pose(prediction.x, prediction.y, prediction.theta_rad)
        assert ("reasoning" in prediction.timings_s) == fmt.reasoning


def test_the_predictor_reads_the_variant_a_trained_model_recorded(tiny_dir: Path, tmp_path: Path) -> None:
    assert predictor(tiny_dir).variant == "rt", "a model without a record answers rt"
    model = tmp_path / "model"
    shutil.copytree(tiny_dir, model)
    write_variant_file(model, "no-reasoning-a")
    assert predictor(model).variant == "no-reasoning-a"
    assert predictor(model, variant="no-reasoning-b").variant == "no-reasoning-b", "a setting wins over the record"
    from rtgrasp_robot.errors import ConfigError
    from rtgrasp_robot.workcell.schema import load_workcell

    with pytest.raises(ConfigError, match="predictor.variant"):
        load_workcell({"predictor": {"type": "rtgrasp", "model": str(model), "variant": "located"}}, "<test>")


def test_without_constraints_a_random_model_fails_with_a_typed_error(tiny_dir: Path) -> None:
    model = predictor(tiny_dir, constrained=False, max_reasoning_tokens=24, max_pose_tokens=16)
    with pytest.raises(AnswerParseError):
        model.predict(observation(np.zeros((400, 400, 3), np.uint8)))


FITTED_LOSS = 0.02
"""The answer-token loss at which the fit stops early: every token then has most of its token's
probability, so greedy decoding writes the answer (the fit must end below 0.05 in any case)."""


def train_on_one_answer(model_dir: Path, image: np.ndarray, answer: str, steps: int) -> None:
    """Fit the tiny model to one (image, instruction, answer) through the training collator,
    loss on the answer tokens only, for at most ``steps`` steps (fewer once it is fitted)."""
    import torch
    from transformers import AutoProcessor, LlavaForConditionalGeneration

    from rtgrasp_robot.training.data import Collator

    processor = AutoProcessor.from_pretrained(model_dir, local_files_only=True)
    model = LlavaForConditionalGeneration.from_pretrained(model_dir, local_files_only=True)
    batch = Collator(processor)([{"image": image, "instruction": INSTRUCTION, "answer": answer}])
    torch.manual_seed(0)
    optimiser = torch.optim.AdamW(model.parameters(), lr=3e-3)
    model.train()
    with torch.enable_grad():
        for _ in range(steps):
            loss = model(**batch).loss
            if loss.item() < FITTED_LOSS:
                break
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
    assert loss.item() < 0.05
    model.save_pretrained(model_dir)


@pytest.mark.parametrize(
    ("variant", "tokenizer"),
    [
        ("rt", "byte-level"),
        ("no-reasoning-a", "byte-level"),
        ("no-reasoning-b", "byte-level"),
        ("rt", "llama"),
        ("no-reasoning-a", "llama"),
    ],
)
@pytest.mark.slow
def test_a_trained_tiny_model_reproduces_its_answer_through_the_predictor(tmp_path: Path, variant: str, tokenizer: str) -> None:
    trained = build_tiny_vlm(tmp_path / "trained", TinySpec(tokenizer=tokenizer))
    image = np.random.default_rng(5).integers(0, 256, (400, 400, 3), dtype=np.uint8)
    fmt = answer_format(variant)
    answer = fmt.format(Pose(0.512, 0.433, -0.785), "The object is a mug. Grasp it by the handle." if fmt.reasoning else "")
    train_on_one_answer(trained, image, answer, steps=300)
    for constrained in (True, False):
        prediction = predictor(trained, constrained=constrained, variant=variant).predict(observation(image))
        assert prediction.text == answer
        assert (prediction.x, prediction.y) == (0.512, 0.433) and prediction.theta_rad == pytest.approx(-0.785)


def test_a_missing_or_foreign_folder_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ModelLoadError, match="no config.json"):
        predictor(tmp_path / "nothing")
    (tmp_path / "bert").mkdir()
    (tmp_path / "bert" / "config.json").write_text(json.dumps({"model_type": "bert"}))
    with pytest.raises(ModelLoadError, match="LLaVA-family"):
        predictor(tmp_path / "bert")


def test_an_adapter_for_another_base_is_refused(tiny_dir: Path, tmp_path: Path) -> None:
    from peft import LoraConfig, get_peft_model
    from transformers import LlavaForConditionalGeneration

    other = build_tiny_vlm(tmp_path / "other", TinySpec(text_hidden=32))
    lora = get_peft_model(
        LlavaForConditionalGeneration.from_pretrained(other, local_files_only=True),
        LoraConfig(r=4, lora_alpha=8, target_modules=["q_proj", "v_proj"]),
    )
    lora.save_pretrained(tmp_path / "adapter")
    with pytest.raises(ModelLoadError, match="does not fit"):
        RtGraspPredictor(RtGraspPredictorConfig(model=str(tiny_dir)), model_dir=tiny_dir, adapter_dir=tmp_path / "adapter")


def test_a_crop_of_the_wrong_dtype_is_refused(tiny_dir: Path) -> None:
    with pytest.raises(BadObservationError, match="uint8"):
        predictor(tiny_dir).predict(observation(np.zeros((400, 400, 3), np.float32)))


def test_run_uses_the_model_in_the_simulated_workcell(tiny_dir: Path, tmp_path: Path, screwdriver_objects: Path) -> None:
    from rtgrasp_robot.cli.main import main
    from rtgrasp_robot.record import entities as E
    from rtgrasp_robot.record.reader import read_trial_log

    rc = main(
        [
            "run",
            "--objects",
            str(screwdriver_objects),
            "--model",
            str(tiny_dir),
            "--limit",
            "2",
            "--set",
            "predictor.max_reasoning_tokens=16",
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 0
    session = next(p for p in tmp_path.iterdir() if p.is_dir())
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    assert len(records) == 2
    for record in records:
        assert record["status"] in ("success", "failure") and record["reason"] != "unparseable"
        readout = read_trial_log(session / record["rrd"])
        assert "Grasp: [x=" in readout.first(E.PREDICTOR_TEXT, "TextDocument:text")
        assert readout.first(E.PREDICTOR_TIMING, "pose_s") > 0
    assert json.loads((session / "session.json").read_text())["predictor"] == "rtgrasp"


def test_the_model_verb_builds_a_loadable_tiny_model(tmp_path: Path, capsys) -> None:
    from rtgrasp_robot.cli.main import main

    assert main(["model", "tiny", "--out", str(tmp_path / "tiny")]) == 0
    assert "--model" in capsys.readouterr().out
    prediction = predictor(tmp_path / "tiny", max_reasoning_tokens=4).predict(observation(np.zeros((400, 400, 3), np.uint8)))
    assert prediction.text.splitlines()[-1].startswith("Grasp: [x=")


def test_a_refinement_reaches_the_model_with_the_whole_history(tiny_dir: Path) -> None:
    model = predictor(tiny_dir, max_reasoning_tokens=8)
    conversation, first = model.start(observation(np.zeros((400, 400, 3), np.uint8)))
    second = model.refine(conversation, "Rotate the grasp by 90 degrees.")
    assert [t.role for t in conversation.turns] == ["user", "assistant", "user", "assistant"]
    prompt = model.last_prompt
    assert prompt.count("<image>") == 1
    assert prompt.index(INSTRUCTION) < prompt.index(first.text) < prompt.index("Rotate the grasp by 90 degrees.")
    assert prompt.endswith("ASSISTANT:")
    assert conversation.turns[-1].text == second.text and "Grasp: [x=" in second.text
    with pytest.raises(ValueError):
        model.refine(conversation, "  ")


def test_a_crop_that_is_not_square_is_refused(tiny_dir: Path) -> None:
    with pytest.raises(BadObservationError, match="400x300 px.*square.*400x400"):
        predictor(tiny_dir).predict(observation(np.zeros((300, 400, 3), np.uint8)))


def test_a_square_crop_of_another_size_is_resized_by_the_processor_as_the_papers_crops_are(tmp_path: Path) -> None:
    small = build_tiny_vlm(tmp_path / "small-input", TinySpec(image_size_px=100, patch_size_px=10))
    prediction = predictor(small, max_reasoning_tokens=4).predict(observation(np.zeros((400, 400, 3), np.uint8)))
    assert prediction.text.splitlines()[-1].startswith("Grasp: [x=")


def test_interactive_trials_take_refinements_and_log_every_turn(tiny_dir: Path, tmp_path: Path, household_doc) -> None:
    from rtgrasp_robot.objects.object_set import TrialSpec, load_objects
    from rtgrasp_robot.record import entities as E
    from rtgrasp_robot.record.journal import SessionDir
    from rtgrasp_robot.record.reader import read_trial_log
    from rtgrasp_robot.trials.loop import TrialRunner
    from rtgrasp_robot.trials.operator import Operator
    from rtgrasp_robot.trials.recovery import go_home
    from rtgrasp_robot.workcell.build import build_workcell
    from rtgrasp_robot.workcell.schema import load_workcell
    from tests.conftest import write_objects

    config = load_workcell({"predictor": {"type": "rtgrasp", "model": str(tiny_dir), "max_reasoning_tokens": 8}}, "<test>")
    cell = build_workcell(config, "<test>")
    obj = load_objects(write_objects(tmp_path / "can.yaml", household_doc, ["soda_can"])).objects[0]
    answers = iter(["Grasp it lower.", "", "s"])
    said: list[str] = []
    operator = Operator(assume_yes=False, ask=lambda prompt: next(answers), say=said.append)
    session = SessionDir.create(tmp_path, "interactive", {})
    runner = TrialRunner(cell, session, operator, interactive=True)
    with cell.camera, cell.driver:
        go_home(cell)
        first = runner.run(TrialSpec(obj, 1))
        second = runner.run(TrialSpec(obj, 2))
    assert first.reason != "skipped" and second.reason == "skipped"
    turns = read_trial_log(session.rrd_path("soda_can-1")).values(E.CONVERSATION, "TextLog:text")
    roles = [t[0].split("] ")[1].split(":")[0] for t in turns]
    assert roles == ["user", "assistant", "user", "assistant"]
    assert "Grasp it lower." in turns[2][0]
    assert any("Grasp: [x=" in line for line in said)


def test_run_records_an_unparseable_answer_as_a_failed_trial_and_goes_on(tiny_dir: Path, tmp_path: Path, screwdriver_objects: Path) -> None:
    from rtgrasp_robot.cli.main import main

    rc = main(
        [
            "run",
            "--objects",
            str(screwdriver_objects),
            "--model",
            str(tiny_dir),
            "--limit",
            "2",
            "--set",
            "predictor.constrained=false",
            "--set",
            "predictor.max_reasoning_tokens=8",
            "--set",
            "predictor.max_pose_tokens=8",
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 0
    session = next(p for p in tmp_path.iterdir() if p.is_dir())
    records = [json.loads(line) for line in (session / "journal.jsonl").read_text().splitlines()]
    assert [(r["status"], r["reason"]) for r in records] == [("failure", "unparseable")] * 2


def test_model_flags_are_checked(capsys, tmp_path: Path) -> None:
    from rtgrasp_robot.cli.main import main
    from tests.conftest import HOUSEHOLD

    assert main(["run", "--objects", str(HOUSEHOLD), "--model", str(tmp_path / "none"), "--out", str(tmp_path)]) == 2
    assert "no config.json" in capsys.readouterr().err
    assert main(["run", "--objects", str(HOUSEHOLD), "--model", "x", "--model-server", "http://h:1"]) == 2
    assert "not both" in capsys.readouterr().err


SHIPPED_RT = Path(__file__).resolve().parents[2] / "models" / "rt-sim-tiny"


def test_the_pose_continues_from_the_reasonings_cache_with_the_same_answer() -> None:
    """The pose phase reuses the reasoning phase's key-value cache: the image is encoded once a
    prediction, not twice, and the answers are those of a fresh prefill."""
    reused = predictor(SHIPPED_RT)
    fresh = RtGraspPredictor(RtGraspPredictorConfig(model=str(SHIPPED_RT), reuse_cache=False), vlm=reused.vlm)
    encoded = []
    tower = reused.vlm.model.model.vision_tower
    hook = tower.register_forward_hook(lambda *_: encoded.append(1))
    try:
        rng = np.random.default_rng(3)
        for image in (np.full((400, 400, 3), 90, np.uint8), rng.integers(0, 256, (400, 400, 3), dtype=np.uint8)):
            encoded.clear()
            answer = reused.predict(observation(image))
            assert len(encoded) == 1, "the pose phase encoded the image again"
            assert "\n" in answer.text, "the shipped rt model reasons before the pose"
            encoded.clear()
            assert fresh.predict(observation(image)).text == answer.text
            assert len(encoded) == 2
    finally:
        hook.remove()


def table_view_and_depth() -> tuple[TableView, np.ndarray]:
    """A camera 0.9 m straight above the table (its z axis down), and a depth crop of the table
    with a 40x20 px block 5 cm tall whose box spans u 250..289, v 60..79."""
    base_T_camera = np.diag([1.0, -1.0, -1.0, 1.0])
    base_T_camera[2, 3] = 0.9
    depth_m = np.full((400, 400), 0.9, np.float32)
    depth_m[60:80, 250:290] = 0.85
    return TableView(base_T_camera, 0.0), depth_m


def windowed_model(tiny_dir: Path, tmp_path: Path) -> Path:
    model_dir = tmp_path / "windowed"
    shutil.copytree(tiny_dir, model_dir)
    write_window_file(model_dir, 200)
    return model_dir


def test_a_model_trained_on_windows_sees_the_objects_window_and_its_pose_maps_back_to_the_crop(tiny_dir: Path, tmp_path: Path) -> None:
    table, depth_m = table_view_and_depth()
    model_dir = windowed_model(tiny_dir, tmp_path)
    model = RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir), variant="rt"), model_dir=model_dir, table=table)
    assert model.window_side_px == 200
    image = np.random.default_rng(3).integers(0, 256, (400, 400, 3), dtype=np.uint8)
    seen = Observation(CropView(image, depth_m, CROP_K, 0, 0), INSTRUCTION)
    conversation = model.conversation(seen)
    window = conversation.window
    assert window is not None and (window.u0_px, window.v0_px, window.side_px) == (169.5, 0.0, 200.0), "centred on the block, slid in"
    assert np.array_equal(conversation.image, window.cut(image, 400))
    prediction = model.predict(seen)
    pose = parse_pose(prediction.text)
    assert (prediction.x, prediction.y) == pytest.approx(window.to_crop(pose.x, pose.y, (400, 400)))
    assert 169.5 / 400 <= prediction.x <= 369.5 / 400 and 0.0 <= prediction.y <= 0.5


def test_a_crop_without_depth_or_with_windows_off_is_seen_whole(tiny_dir: Path, tmp_path: Path) -> None:
    table, depth_m = table_view_and_depth()
    model_dir = windowed_model(tiny_dir, tmp_path)
    image = np.random.default_rng(4).integers(0, 256, (400, 400, 3), dtype=np.uint8)
    windowed = RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir)), model_dir=model_dir, table=table)
    assert windowed.conversation(observation(image)).window is None, "a dataset's crop has no depth and is cut already"
    off = RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir), object_window="off"), model_dir=model_dir, table=table)
    whole = off.conversation(Observation(CropView(image, depth_m, CROP_K, 0, 0), INSTRUCTION))
    assert whole.window is None and whole.image is image
    assert predictor(tiny_dir).window_side_px is None, "a model trained on whole crops has no window"


def test_a_windowed_model_without_the_cameras_view_of_the_table_says_how_to_fix_it(tiny_dir: Path, tmp_path: Path) -> None:
    _table, depth_m = table_view_and_depth()
    model = predictor(windowed_model(tiny_dir, tmp_path))
    image = np.zeros((400, 400, 3), np.uint8)
    with pytest.raises(BadObservationError, match="object_window=off"):
        model.predict(Observation(CropView(image, depth_m, CROP_K, 0, 0), INSTRUCTION))


def test_with_nothing_above_the_table_the_window_is_the_crops_centre(tiny_dir: Path, tmp_path: Path) -> None:
    table, _depth_m = table_view_and_depth()
    model_dir = windowed_model(tiny_dir, tmp_path)
    model = RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir)), model_dir=model_dir, table=table)
    flat = CropView(np.zeros((400, 400, 3), np.uint8), np.full((400, 400), 0.9, np.float32), CROP_K, 0, 0)
    assert model.object_window(flat) == ObjectWindow(100.0, 100.0, 200.0)
