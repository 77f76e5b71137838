"""RT-Grasp as a :class:`GraspPredictor`: reasoning first, then a pose that always parses."""

from __future__ import annotations

import dataclasses
import re
import time
from pathlib import Path
from typing import Any

import numpy as np

from rtgrasp_robot.answer import AnswerFormat, answer_format, answer_separator, read_variant_file
from rtgrasp_robot.answer.templates import BARE_TEMPLATE_VARIANTS, TEMPLATES_FILE, TEMPLATES_PATH, load_templates
from rtgrasp_robot.errors import ConfigError, PredictionError
from rtgrasp_robot.models.loading import LoadedVLM, load_vlm
from rtgrasp_robot.predictors.predictor import GraspPrediction, Observation
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.constrained import RegexLogitsProcessor, regex_index
from rtgrasp_robot.predictors.rtgrasp.reasoning_trie import TemplateLogitsProcessor, TemplateTrie
from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, ConversationalPredictor


class BadObservationError(PredictionError):
    """The crop is not what the model takes."""

    code = "bad_input"


CONSTRAINED_TOKENS = 256
"""Token budget of a constrained phase: every allowed token writes at least one character, no
answer format's regex matches more than 200, and the guide ends the text once it is complete."""


def pose_phase(fmt: AnswerFormat, prompt: str, reasoning: str) -> tuple[str, str]:
    """What the constrained phase continues and what it enforces.

    Args:
        fmt: The answer format.
        prompt: The chat prompt, ending where the answer starts (``... ASSISTANT:``).
        reasoning: The reasoning decoded before, stripped; empty for none.

    Returns:
        The text to continue (the prompt, then with reasoning the separator, the reasoning and
        a newline, as in the training text) and the regex of the rest of the answer (without
        reasoning it starts with the separator, which the model learnt as part of the answer's
        first token).
    """
    separator = answer_separator(prompt)
    if reasoning:
        return prompt + separator + reasoning + "\n", fmt.regex
    return prompt, re.escape(separator) + fmt.regex


def trained_variant(vlm: LoadedVLM) -> str | None:
    """The answer variant recorded with a trained model: in its adapter or run folder, or in the
    model folder (a ``full`` run's ``model/``, a ``merged/`` export); ``None`` where none is."""
    folders = [vlm.adapter, vlm.adapter.parent if vlm.adapter is not None else None, vlm.path]
    for folder in folders:
        if folder is not None and (variant := read_variant_file(folder)) is not None:
            return variant
    return None


def model_templates(vlm: LoadedVLM) -> Path:
    """The reasoning templates a model was trained on: the templates file in its adapter, run or
    model folder (:data:`~rtgrasp_robot.answer.templates.TEMPLATES_FILE`), else the shipped
    templates, which ``dataset build`` draws from."""
    folders = [vlm.adapter, vlm.adapter.parent if vlm.adapter is not None else None, vlm.path]
    for folder in folders:
        if folder is not None and (Path(folder) / TEMPLATES_FILE).is_file():
            return Path(folder) / TEMPLATES_FILE
    return TEMPLATES_PATH


class RtGraspPredictor(ConversationalPredictor):
    """Generates the answer of the variant the model was trained on, e.g. for ``rt``
    ``reasoning\\nGrasp: [x=..., y=..., theta=...]``, for a crop and an instruction.

    With ``constrained`` (the default) decoding runs in two phases for a variant with reasoning:
    the reasoning is free text within its token budget and stops where the model starts the
    pose; the pose is then decoded under the variant's regex (for ``rt``
    :data:`~rtgrasp_robot.answer.POSE_REGEX`). A variant without reasoning is decoded whole under
    its regex. Every answer then ends in a well-formed pose within range, whatever the weights.
    Generation starts right after the chat prompt (``... ASSISTANT:``), and the separator that
    training put between prompt and answer is part of what is decoded, so the model meets the
    same tokens as in training.

    Args:
        config: Decoding settings.
        model_dir: The model folder.
        adapter_dir: An optional LoRA adapter, or a training run's folder.
        vlm: An already loaded model, instead of the folders (training uses this to validate).
    """

    name = "rtgrasp"

    def __init__(self, config: RtGraspPredictorConfig, *, model_dir: Path | None = None, adapter_dir: Path | None = None, vlm: LoadedVLM | None = None) -> None:
        self.config = config
        self.vlm = vlm or load_vlm(model_dir, adapter_dir, device=config.device, dtype=config.dtype, quantization=config.quantization)
        self.tokenizer = self.vlm.processor.tokenizer
        self.variant = config.variant if config.variant != "auto" else trained_variant(self.vlm) or "rt"
        self.answer_format: AnswerFormat = answer_format(self.variant)
        if config.reasoning == "templates" and self.answer_format.reasoning and self.variant not in BARE_TEMPLATE_VARIANTS:
            raise ConfigError("<workcell>", "predictor.reasoning", f"templates holds the reasoning to bare templates, but the {self.variant} "
                              "variant's reasoning adds more; set predictor.reasoning=free")
        self._indexes: dict[str, Any] = {}
        self.last_timing_s: dict[str, float] = {}
        self.last_prompt = ""

    def with_decoding(self, *, constrained: bool) -> RtGraspPredictor:
        """The same model (shared, not loaded again) and variant, decoding with or without constraints."""
        other = RtGraspPredictor(dataclasses.replace(self.config, constrained=constrained, variant=self.variant), vlm=self.vlm)
        other._indexes = self._indexes
        return other

    def _index(self, regex: str) -> Any:
        if regex not in self._indexes:
            self._indexes[regex] = regex_index(self.tokenizer, regex)
        return self._indexes[regex]

    def prompt(self, conversation: Conversation) -> str:
        """The chat prompt for a conversation, ending where the next answer starts."""
        return self.vlm.processor.apply_chat_template(conversation.messages(), add_generation_prompt=True)

    def _inputs(self, image: np.ndarray, text: str) -> Any:
        import torch

        inputs = self.vlm.processor(images=image, text=text, return_tensors="pt")
        return {k: (v.to(self.vlm.device, self.vlm.dtype) if torch.is_floating_point(v) else v.to(self.vlm.device)) for k, v in inputs.items()}

    def _generate(self, inputs: Any, max_new_tokens: int, **kwargs: Any) -> str:
        return self._generate_cached(inputs, max_new_tokens, **kwargs)[0]

    def _generate_cached(self, inputs: Any, max_new_tokens: int, **kwargs: Any) -> tuple[str, Any, Any]:
        """Generate; returns the new text, the key-value cache and every token id (prompt and new)."""
        import torch

        cfg = self.config
        if cfg.sample:
            torch.manual_seed(cfg.seed)
        sampling = {"do_sample": True, "temperature": cfg.temperature, "top_p": cfg.top_p} if cfg.sample else {"do_sample": False}
        output = self.vlm.model.generate(
            **inputs, max_new_tokens=max_new_tokens, pad_token_id=self.tokenizer.pad_token_id, return_dict_in_generate=True, **sampling, **kwargs
        )
        sequences = output.sequences
        text = self.tokenizer.decode(sequences[0, inputs["input_ids"].shape[1] :], skip_special_tokens=True)
        return text, output.past_key_values, sequences

    def _template_trie(self, prompt: str) -> TemplateTrie:
        """The model's templates as answers after prompts that end as ``prompt`` does, built once
        per answer separator."""
        key = f"templates:{answer_separator(prompt)!r}"
        if key not in self._indexes:
            templates = load_templates(model_templates(self.vlm)).by_category.values()
            self._indexes[key] = TemplateTrie.build(self.tokenizer, prompt, (t for ts in templates for t in ts))
        return self._indexes[key]

    def _reasoning(self, inputs: Any, prompt: str) -> tuple[str, Any, Any]:
        """The reasoning phase: its text, the key-value cache and every token id."""
        fmt, cfg = self.answer_format, self.config
        if cfg.reasoning != "templates":
            generated, cache, sequences = self._generate_cached(inputs, cfg.max_reasoning_tokens, stopping_criteria=[self._stop_at(fmt.marker)])
            return fmt.split(generated), cache, sequences
        trie = self._template_trie(prompt)
        guide = TemplateLogitsProcessor(trie, self.tokenizer.eos_token_id)
        generated, cache, sequences = self._generate_cached(inputs, trie.depth + 1, logits_processor=[guide])
        return guide.template or fmt.split(generated), cache, sequences

    def _stop_at(self, marker: str) -> Any:
        """The stopping criterion at ``marker``, built once (it scans the whole vocabulary)."""
        from transformers import StopStringCriteria

        key = f"stop:{marker}"
        if key not in self._indexes:
            self._indexes[key] = StopStringCriteria(self.tokenizer, [marker])
        return self._indexes[key]

    def _continue_from(self, inputs: Any, cache: Any, sequences: Any) -> dict[str, Any]:
        """The pose phase's inputs with the reasoning phase's cache: the tokens both phases share
        (the prompt with its image, the reasoning as far as it tokenises the same) are not
        computed again, so the image is not encoded again either."""
        ids = inputs["input_ids"][0]
        seen = sequences[0, : cache.get_seq_length()]
        n = min(len(ids) - 1, len(seen))  # at least one new token for generate to start from
        differs = (ids[:n] != seen[:n]).nonzero()
        shared = int(differs[0, 0]) if len(differs) else n
        if shared < cache.get_seq_length():
            cache.crop(shared - cache.get_seq_length())  # a negative count: drop that many from the end
        return {"input_ids": inputs["input_ids"], "attention_mask": inputs["attention_mask"], "cache": cache}

    def check(self, observation: Observation) -> None:
        """Refuse a crop that is not a square RGB uint8 image.

        The processor resizes the crop to the model's input (336 px for LLaVA-1.5, whatever a tiny
        model was built with), as the paper's 400x400 crops were; but it centre-crops a
        non-square image, and then x and y, normalised by the crop's size, would not map back.

        Raises:
            BadObservationError: With what was wrong and how to fix it.
        """
        image = observation.crop.color_rgb
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
            raise BadObservationError(f"the crop must be an (H, W, 3) uint8 RGB image, got {image.shape} {image.dtype}")
        size = getattr(self.vlm.processor.image_processor, "crop_size", None) or {}
        expected = (size.get("height"), size.get("width"))
        square = None in expected or expected[0] == expected[1]
        if square and image.shape[0] != image.shape[1]:
            raise BadObservationError(
                f"the crop is {image.shape[1]}x{image.shape[0]} px; the model's processor centre-crops to a square, "
                "so the grasp would not map back: set camera.crop to a square, e.g. the paper's 400x400"
            )
        if not square and image.shape[:2] != expected:
            raise BadObservationError(
                f"the crop is {image.shape[1]}x{image.shape[0]} px but the model takes {expected[1]}x{expected[0]}; "
                "set camera.crop to that size"
            )

    def answer(self, conversation: Conversation) -> GraspPrediction:
        """Generate the next answer of a conversation and append it.

        Raises:
            AnswerParseError: Without constraints, the answer holds no valid pose.
        """
        cfg = self.config
        fmt = self.answer_format
        image = conversation.image
        timing: dict[str, float] = {}
        start = time.perf_counter()
        prompt = self.prompt(conversation)
        self.last_prompt = prompt
        inputs = self._inputs(image, prompt)
        timing["preprocess"] = time.perf_counter() - start
        if not cfg.constrained:
            start = time.perf_counter()
            text = self._generate(inputs, cfg.max_reasoning_tokens + cfg.max_pose_tokens)
            timing["decode"] = time.perf_counter() - start
        else:
            reasoning = ""
            cache = None
            if fmt.reasoning:
                start = time.perf_counter()
                if cfg.max_reasoning_tokens:
                    reasoning, cache, sequences = self._reasoning(inputs, prompt)
                timing["reasoning"] = time.perf_counter() - start
            start = time.perf_counter()
            continued, regex = pose_phase(fmt, prompt, reasoning)
            pose_inputs = inputs
            if reasoning:
                pose_inputs = self._inputs(image, continued)
                if cfg.reuse_cache:
                    pose_inputs = self._continue_from(pose_inputs, cache, sequences)
            processor = RegexLogitsProcessor(self._index(regex), self.tokenizer.eos_token_id)
            pose_text = self._generate(pose_inputs, CONSTRAINED_TOKENS, logits_processor=[processor]).strip()
            timing["pose"] = time.perf_counter() - start
            text = f"{reasoning}\n{pose_text}" if reasoning else pose_text
        self.last_timing_s = timing
        text = text.strip()
        conversation.add("assistant", text)
        pose = fmt.parse(text)
        return GraspPrediction(x=pose.x, y=pose.y, theta_rad=pose.theta_rad, text=text, timings_s=dict(timing))
