"""The lean decoder against transformers' generate(): the same answers on the shipped models for
rendered crops, the same logits from the steppers, the stop marker's rule, the pose constraint
and a reasoning constraint plugged into either decoder."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from rtgrasp_robot.answer import POSE_MARKER, POSE_REGEX, answer_format
from rtgrasp_robot.errors import AnswerParseError, ConfigError
from rtgrasp_robot.geometry.calibration_file import Intrinsics
from rtgrasp_robot.llava.tiny import TinySpec, build_tiny_vlm
from rtgrasp_robot.predictors.predictor import Observation
from rtgrasp_robot.predictors.rtgrasp import rtgrasp_predictor as predictor_module
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.constrained import RegexConstraint, TokenConstraint, regex_index
from rtgrasp_robot.predictors.rtgrasp.decoding import GenerateDecoder, LeanDecoder, StopMarker
from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor
from rtgrasp_robot.predictors.rtgrasp.steppers import LlamaStepper, ModuleStepper, make_stepper
from rtgrasp_robot.rgbd import CropView

MODELS = Path(__file__).resolve().parents[2] / "models"
SHIPPED = ("rt-sim-tiny", "no-reasoning-a-sim-tiny")
CROP_K = Intrinsics(width_px=400, height_px=400, fx_px=600.0, fy_px=600.0, cx_px=200.0, cy_px=200.0)
INSTRUCTION = "Predict a grasp pose for the object in the image."
RENDERED = ("red_mug", "screwdriver", "soda_can", "banana")


def observation(image: np.ndarray, k: Intrinsics = CROP_K) -> Observation:
    return Observation(CropView(image, np.zeros(image.shape[:2], np.float32), k, 0, 0), INSTRUCTION)


def predictor(model_dir: Path, **settings) -> RtGraspPredictor:
    return RtGraspPredictor(RtGraspPredictorConfig(model=str(model_dir), **settings), model_dir=model_dir)


def twin(model: RtGraspPredictor, **settings) -> RtGraspPredictor:
    """The same weights with other settings."""
    return RtGraspPredictor(RtGraspPredictorConfig(model=str(model.vlm.path), **settings), vlm=model.vlm)


@pytest.fixture(scope="module")
def rendered_crops(sim_cell) -> list[np.ndarray]:
    """Crops of household objects rendered by the MuJoCo world, as a trial captures them."""
    from rtgrasp_robot.objects.object_set import load_objects
    from tests.conftest import HOUSEHOLD, place

    objects = {o.name: o for o in load_objects(HOUSEHOLD).objects}
    crops = []
    with sim_cell.camera as camera:
        for index, name in enumerate(RENDERED):
            obj = objects[name]
            place(sim_cell, obj, obj.placements[index % len(obj.placements)])
            crops.append(camera.capture_crop(sim_cell.crop, sim_cell.calibration.intrinsics).color_rgb)
    return crops


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory) -> Path:
    return build_tiny_vlm(tmp_path_factory.mktemp("tiny") / "model")


@pytest.mark.parametrize("name", SHIPPED)
def test_the_lean_decoder_answers_as_generate_on_the_shipped_models_for_rendered_crops(name: str, rendered_crops: list[np.ndarray]) -> None:
    lean = predictor(MODELS / name)
    reference = twin(lean, decoder="generate")
    fresh = twin(lean, reuse_cache=False)
    assert isinstance(lean.decoder, LeanDecoder) and isinstance(lean.decoder.stepper, LlamaStepper)
    assert isinstance(reference.decoder, GenerateDecoder)
    noise = np.random.default_rng(7).integers(0, 256, (400, 400, 3), dtype=np.uint8)
    texts = set()
    for image in [*rendered_crops, noise]:
        answer = lean.predict(observation(image))
        assert answer.text == reference.predict(observation(image)).text
        assert answer.text == fresh.predict(observation(image)).text
        texts.add(answer.text)
    assert len(texts) > 1, "the crops gave different answers, so the comparison covers more than one path"


def test_a_refinement_is_answered_as_generate_answers_it() -> None:
    lean = predictor(MODELS / "rt-sim-tiny")
    reference = twin(lean, decoder="generate")
    image = np.random.default_rng(3).integers(0, 256, (400, 400, 3), dtype=np.uint8)
    answers = []
    for model in (lean, reference):
        conversation, first = model.start(observation(image))
        answers.append((first.text, model.refine(conversation, "Rotate the grasp by 90 degrees.").text))
    assert answers[0] == answers[1]


def random_llava(tiny_dir: Path, kv_heads: int):
    """A randomly initialised LLaVA whose Llama has ``kv_heads`` key-value heads (4 query heads)."""
    import torch
    from transformers import AutoConfig, LlavaForConditionalGeneration

    config = AutoConfig.from_pretrained(tiny_dir, local_files_only=True)
    config.text_config.num_key_value_heads = kv_heads
    config.text_config._attn_implementation = "sdpa"
    torch.manual_seed(kv_heads)
    return LlavaForConditionalGeneration(config).eval()


@pytest.mark.parametrize(("kind", "kv_heads"), [("llama", 4), ("llama", 2), ("modules", 2)])
def test_a_stepper_gives_transformers_own_logits_step_by_step_in_chunks_and_past_its_capacity(
    tiny_dir: Path, kind: str, kv_heads: int
) -> None:
    import torch

    model = random_llava(tiny_dir, kv_heads)
    stepper = make_stepper(model, (kind,))
    prompt = torch.randint(4, 300, (1, 12), generator=torch.Generator().manual_seed(1))
    with torch.inference_mode():
        reference = model(input_ids=prompt, use_cache=True, logits_to_keep=1)
        cache = reference.past_key_values
        ours = model(input_ids=prompt, use_cache=True, logits_to_keep=1)
        stepper.start(ours.past_key_values, 12, 14)  # room for 2: the steps below grow it
        token = reference.logits[:, -1].argmax(-1, keepdim=True)
        for _ in range(10):
            expected = model(input_ids=token, cache=cache, use_cache=True, logits_to_keep=1).logits[:, -1].float()
            assert torch.equal(stepper.forward(token), expected)
            token = expected.argmax(-1, keepdim=True)
        cache.crop(-6)
        stepper.crop(16)
        chunk = torch.tensor([[5, 17, 33, 91, 120]])
        expected = model(input_ids=chunk, cache=cache, use_cache=True, logits_to_keep=1).logits[:, -1].float()
        assert torch.equal(stepper.forward(chunk), expected)
        long_chunk = torch.randint(4, 300, (1, 40), generator=torch.Generator().manual_seed(2))
        expected = model(input_ids=long_chunk, cache=cache, use_cache=True, logits_to_keep=1).logits[:, -1].float()
        assert torch.equal(stepper.forward(long_chunk), expected)
        assert stepper.length == 61
        exported = stepper.export()
        assert exported.get_seq_length() == 61
        assert torch.equal(exported.layers[0].keys, cache.layers[0].keys)


def test_the_llama_stepper_leaves_to_the_modules_what_it_would_not_compute_the_same(tiny_dir: Path) -> None:
    from peft import LoraConfig, get_peft_model

    plain = random_llava(tiny_dir, 4)
    assert LlamaStepper.supports(plain)
    plain.config.text_config._attn_implementation = "eager"
    assert not LlamaStepper.supports(plain), "eager attention computes the softmax otherwise"
    lora = get_peft_model(random_llava(tiny_dir, 4), LoraConfig(r=4, lora_alpha=8, target_modules=["q_proj", "v_proj"]))
    assert not LlamaStepper.supports(lora), "a LoRA layer is no plain linear layer"
    assert isinstance(make_stepper(lora), ModuleStepper)
    with pytest.raises(ValueError, match="unknown stepper"):
        make_stepper(plain, ("nope",))


@pytest.mark.parametrize("tokenizer", ["byte-level", "llama"])
def test_the_stop_marker_stops_where_transformers_stop_string_criterion_does(tmp_path: Path, tokenizer: str) -> None:
    import torch
    from transformers import AutoProcessor, StopStringCriteria

    from rtgrasp_robot.predictors.rtgrasp.constrained import token_texts

    folder = build_tiny_vlm(tmp_path / "m", TinySpec(tokenizer=tokenizer)) if tokenizer == "llama" else MODELS / "rt-sim-tiny"
    tok = AutoProcessor.from_pretrained(folder, local_files_only=True).tokenizer
    criterion = StopStringCriteria(tok, [POSE_MARKER])
    texts = {i: t for t, ids in token_texts(tok).items() for i in ids}
    rng = np.random.default_rng(0)
    pieces = ["The mug.", " Grasp", ":", "Gr", "asp:", " grasp: ", "Grasp:", "\n", "G", "rasp", " [x=0.5", "Grasp :", "x"]
    stops = 0
    for _ in range(60):
        text = "".join(rng.choice(pieces, size=6))
        ids = tok(text, add_special_tokens=False)["input_ids"]
        marker = StopMarker(POSE_MARKER, texts)
        for k in range(1, len(ids) + 1):
            expected = bool(criterion(torch.tensor([ids[:k]]), None)[0])
            assert marker.hit(ids[k - 1]) == expected, (text, ids[:k])
            stops += expected
    assert stops > 20


def test_the_pose_constraint_gives_outlines_guide_tokens_state_by_state() -> None:
    from outlines_core import Guide

    tok = predictor(MODELS / "no-reasoning-a-sim-tiny").tokenizer
    index = regex_index(tok, POSE_REGEX)
    constraint = RegexConstraint(index, tok.eos_token_id)
    for text in ("Grasp: [x=0.512, y=1.000, theta=-1.570]", "Grasp: [x=0.000, y=0.433, theta=0.785]"):
        guide, state = Guide(index), constraint.start()
        ids = tok(text, add_special_tokens=False)["input_ids"]
        for token in ids:
            assert sorted(guide.get_tokens()) == constraint.allowed(state).tolist()
            assert token in constraint.allowed(state).tolist(), text
            guide.advance(token)
            state = constraint.advance(state, token)
        assert constraint.allowed(state).tolist() == [tok.eos_token_id], "a complete pose allows only its end"
    with pytest.raises(ValueError, match="not allowed"):
        constraint.advance(constraint.start(), tok("[", add_special_tokens=False)["input_ids"][0])


@pytest.mark.parametrize("variant", ["rt", "no-reasoning-a", "no-reasoning-b"])
def test_with_the_lean_decoder_a_random_model_writes_only_well_formed_poses(tiny_dir: Path, variant: str) -> None:
    model = predictor(tiny_dir, max_reasoning_tokens=8, variant=variant)
    free = twin(model, constrained=False, max_reasoning_tokens=8, max_pose_tokens=24, variant=variant)
    fmt = answer_format(variant)
    rng = np.random.default_rng(11)
    for _ in range(4):
        image = rng.integers(0, 256, (400, 400, 3), dtype=np.uint8)
        text = model.predict(observation(image)).text
        assert re.fullmatch(fmt.regex, text.splitlines()[-1] if fmt.reasoning else text), text
        with pytest.raises(AnswerParseError):  # the same random weights, unconstrained, write no pose
            free.predict(observation(image))


class SentenceConstraint(TokenConstraint):
    """Only the tokens of one text, then any token: what a template trie reduces to for one template."""

    def __init__(self, ids: list[int]) -> None:
        self.ids = ids

    def start(self) -> int:
        return 0

    def allowed(self, state: int):
        import torch

        return torch.tensor([self.ids[state]]) if state < len(self.ids) else None

    def advance(self, state: int, token_id: int) -> int:
        return state + 1


def test_a_reasoning_constraint_plugs_into_either_decoder(tiny_dir: Path) -> None:
    lean = predictor(tiny_dir, max_reasoning_tokens=40)
    reference = twin(lean, max_reasoning_tokens=40, decoder="generate")
    sentence = " The object is a mug, grasp its handle.\nGrasp:"
    ids = lean.tokenizer(sentence, add_special_tokens=False)["input_ids"]
    answers = []
    for model in (lean, reference):
        model.reasoning_constraint = SentenceConstraint(ids)
        answers.append(model.predict(observation(np.zeros((400, 400, 3), np.uint8))).text)
    assert answers[0] == answers[1]
    assert answers[0].startswith("The object is a mug, grasp its handle.\nGrasp: [x=")


def test_the_model_is_set_up_once_per_predictor_not_per_call(tiny_dir: Path, monkeypatch) -> None:
    compiled = []
    real = predictor_module.regex_index
    monkeypatch.setattr(predictor_module, "regex_index", lambda tok, regex: compiled.append(regex) or real(tok, regex))
    model = predictor(tiny_dir, max_reasoning_tokens=4)
    stepper = model.decoder.stepper
    for seed in range(3):
        model.predict(observation(np.random.default_rng(seed).integers(0, 256, (400, 400, 3), dtype=np.uint8)))
    assert compiled == [POSE_REGEX], "the pose regex is compiled once"
    assert model.decoder.stepper is stepper


def test_sampling_needs_a_decoder_that_samples(tiny_dir: Path, tmp_path: Path, capsys, monkeypatch) -> None:
    from tests.conftest import HOUSEHOLD, one_line_error

    monkeypatch.setattr(predictor_module, "load_vlm", lambda *a, **k: pytest.fail("the settings are checked before the model loads"))
    with pytest.raises(ConfigError, match="predictor.decoder.*greedy"):
        predictor(tiny_dir, decoder="lean", sample=True)
    assert "predictor.decoder=generate" in one_line_error(
        capsys,
        "run",
        "--objects",
        str(HOUSEHOLD),
        "--model",
        str(tiny_dir),
        "--yes",
        "--out",
        str(tmp_path),
        "--set",
        "predictor.decoder=lean",
        "--set",
        "predictor.sample=true",
    )
    monkeypatch.undo()
    assert isinstance(predictor(tiny_dir, sample=True).decoder, GenerateDecoder), "auto samples through generate"
    from rtgrasp_robot.workcell.schema import load_workcell

    with pytest.raises(ConfigError, match="predictor.decoder"):
        load_workcell({"predictor": {"type": "rtgrasp", "model": str(tiny_dir), "decoder": "fast"}}, "<test>")


def test_a_lora_adapted_model_decodes_through_its_own_modules_as_generate_does(tiny_dir: Path, tmp_path: Path) -> None:
    from peft import LoraConfig, get_peft_model
    from transformers import LlavaForConditionalGeneration

    base = LlavaForConditionalGeneration.from_pretrained(tiny_dir, local_files_only=True)
    lora = get_peft_model(base, LoraConfig(r=4, lora_alpha=8, target_modules=["q_proj", "v_proj"], init_lora_weights=False))
    lora.save_pretrained(tmp_path / "adapter")
    settings = RtGraspPredictorConfig(model=str(tiny_dir), adapter=str(tmp_path / "adapter"), max_reasoning_tokens=16)
    adapted = RtGraspPredictor(settings, model_dir=tiny_dir, adapter_dir=tmp_path / "adapter")
    assert isinstance(adapted.decoder.stepper, ModuleStepper)
    reference = RtGraspPredictor(RtGraspPredictorConfig(model=str(tiny_dir), max_reasoning_tokens=16, decoder="generate"), vlm=adapted.vlm)
    plain = predictor(tiny_dir, max_reasoning_tokens=16)
    rng = np.random.default_rng(5)
    differs = 0
    for _ in range(3):
        image = rng.integers(0, 256, (400, 400, 3), dtype=np.uint8)
        answer = adapted.predict(observation(image)).text
        assert answer == reference.predict(observation(image)).text
        differs += answer != plain.predict(observation(image)).text
    assert differs, "the adapter changes the answers, so its layers were run"


@pytest.mark.parametrize("model", ["shipped-rt", "llama-tokenizer"])
def test_the_pose_phase_text_gets_the_processors_own_ids_without_the_image_again(model: str, tmp_path: Path) -> None:
    folder = MODELS / "rt-sim-tiny" if model == "shipped-rt" else build_tiny_vlm(tmp_path / "m", TinySpec(tokenizer="llama"))
    p = predictor(folder)
    image = np.random.default_rng(2).integers(0, 256, (400, 400, 3), dtype=np.uint8)
    from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, Turn

    prompt = p.prompt(Conversation(image, [Turn("user", INSTRUCTION)]))
    first = p._inputs(image, prompt)
    for reasoning in ("A mug. Grasp the handle.", "Here  the <b>target</b> is a can;\tclose across it", "é ß 😀 x=0.5"):
        continued = predictor_module.pose_phase(p.answer_format, prompt, reasoning)[0]
        expected = p._inputs(image, continued)
        got = p._text_inputs(continued, first)
        assert got["input_ids"].tolist() == expected["input_ids"].tolist()
        assert got["attention_mask"].tolist() == expected["attention_mask"].tolist()


def test_answers_from_two_threads_are_those_of_one_at_a_time_and_a_stale_phase_is_refused(tiny_dir: Path) -> None:
    import threading

    model = predictor(tiny_dir, max_reasoning_tokens=12)
    images = [np.random.default_rng(seed).integers(0, 256, (400, 400, 3), dtype=np.uint8) for seed in range(4)]
    alone = [model.predict(observation(image)).text for image in images]
    together: dict[int, str] = {}
    threads = [threading.Thread(target=lambda i=i: together.__setitem__(i, model.predict(observation(images[i])).text)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert [together[i] for i in range(4)] == alone
    inputs = model._inputs(images[0], model.last_prompt)
    first = model.decoder.decode(inputs, 4)
    model.decoder.decode(inputs, 4)  # another prefill: the first phase's cache is gone
    with pytest.raises(ValueError, match="last prefill"):
        model.decoder.decode(inputs, 4, resume=first)
