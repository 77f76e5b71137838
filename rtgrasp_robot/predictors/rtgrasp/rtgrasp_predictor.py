"""RT-Grasp as a :class:`GraspPredictor`: reasoning first, then a pose that always parses."""

from __future__ import annotations

import dataclasses
import re
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from rtgrasp_robot.answer import AnswerFormat, answer_format, answer_separator, read_variant_file
from rtgrasp_robot.answer.templates import BARE_TEMPLATE_VARIANTS, TEMPLATES_FILE, TEMPLATES_PATH, load_templates
from rtgrasp_robot.errors import ConfigError, NoGraspError, PredictionError
from rtgrasp_robot.geometry.windows import WINDOW_IMAGE_PX, ObjectWindow, box_centre_extent, read_window_file, window_around
from rtgrasp_robot.llava.loading import LoadedVLM, load_vlm
from rtgrasp_robot.predictors.predictor import GraspPrediction, Observation
from rtgrasp_robot.predictors.rtgrasp.config_rtgrasp import RtGraspPredictorConfig
from rtgrasp_robot.predictors.rtgrasp.constrained import RegexConstraint, TokenConstraint, regex_index
from rtgrasp_robot.predictors.rtgrasp.conversation import Conversation, ConversationalPredictor, Turn
from rtgrasp_robot.predictors.rtgrasp.decoding import Decoder, decoder_kind
from rtgrasp_robot.predictors.rtgrasp.reasoning_trie import TemplateConstraint, TemplateTrie
from rtgrasp_robot.predictors.segmentation import largest_blob
from rtgrasp_robot.rgbd import CropView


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


def _model_folders(vlm: LoadedVLM) -> list[Path]:
    """Where a trained model's records lie, first found first: its adapter, the run folder above
    the adapter, the model folder."""
    folders = [vlm.adapter, vlm.adapter.parent if vlm.adapter is not None else None, vlm.path]
    return [Path(f) for f in folders if f is not None]


@dataclasses.dataclass(frozen=True)
class TableView:
    """Where the camera looks at the table from, for segmenting the object in a depth crop.

    Attributes:
        base_T_camera: Camera pose in the base frame.
        table_z_m: Height of the table top in the base frame [m].
    """

    base_T_camera: np.ndarray
    table_z_m: float


def model_window_px(vlm: LoadedVLM) -> float | None:
    """The smallest object window side a model was trained on (its ``object_window.json``) [px];
    ``None`` for a model trained on whole crops."""
    for folder in _model_folders(vlm):
        if (side_px := read_window_file(folder)) is not None:
            return side_px
    return None


def trained_variant(vlm: LoadedVLM) -> str | None:
    """The answer variant recorded with a trained model: in its adapter or run folder, or in the
    model folder (a ``full`` run's ``model/``, a ``merged/`` export); ``None`` where none is."""
    for folder in _model_folders(vlm):
        if (variant := read_variant_file(folder)) is not None:
            return variant
    return None


def model_templates(vlm: LoadedVLM) -> Path:
    """The reasoning templates a model was trained on: the templates file in its adapter, run or
    model folder (:data:`~rtgrasp_robot.answer.templates.TEMPLATES_FILE`, which ``train``
    writes), else the shipped templates, which ``dataset build`` draws from."""
    for folder in _model_folders(vlm):
        if (Path(folder) / TEMPLATES_FILE).is_file():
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

    The phases run through ``predictor.decoder`` (:mod:`~rtgrasp_robot.predictors.rtgrasp.decoding`):
    by default the lean greedy loop, whose answers are ``generate()``'s. A constraint on the
    reasoning phase goes in :attr:`reasoning_constraint` (a
    :class:`~rtgrasp_robot.predictors.rtgrasp.constrained.TokenConstraint`), which either
    decoder honours.

    A model trained on object windows (``dataset build --object-window``) sees the window of
    a crop with depth around the object segmented there (:meth:`conversation`), and its x and
    y are mapped back to the crop's; a crop without depth (a dataset's, cut already) it sees as
    it is.

    Args:
        config: Decoding settings.
        model_dir: The model folder.
        adapter_dir: An optional LoRA adapter, or a training run's folder.
        vlm: An already loaded model, instead of the folders (training uses this to validate).
        table: The camera's view of the table, which a model trained on windows needs to
            segment the object.
    """

    name = "rtgrasp"

    def __init__(
        self,
        config: RtGraspPredictorConfig,
        *,
        model_dir: Path | None = None,
        adapter_dir: Path | None = None,
        vlm: LoadedVLM | None = None,
        table: TableView | None = None,
    ) -> None:
        self.config = config
        self.table = table
        decoder = decoder_kind(config)
        if vlm is None:
            if model_dir is None:
                raise TypeError("RtGraspPredictor needs a model_dir to load or a loaded vlm")
            vlm = load_vlm(model_dir, adapter_dir, device=config.device, dtype=config.dtype, quantization=config.quantization)
        self.vlm = vlm
        self.tokenizer = self.vlm.processor.tokenizer
        self.variant = config.variant if config.variant != "auto" else trained_variant(self.vlm) or "rt"
        self.answer_format: AnswerFormat = answer_format(self.variant)
        if config.reasoning == "templates" and self.answer_format.reasoning and self.variant not in BARE_TEMPLATE_VARIANTS:
            raise ConfigError(
                "<workcell>",
                "predictor.reasoning",
                f"templates holds the reasoning to bare templates, but the {self.variant} "
                "variant's reasoning adds more; set predictor.reasoning=free",
            )
        self._indexes: dict[str, Any] = {}
        self.decoder: Decoder = decoder(self.vlm, config)
        self.reasoning_constraint: TokenConstraint | None = None
        """A constraint on the reasoning phase (e.g. the training templates' trie); none by default."""
        self.last_timing_s: dict[str, float] = {}
        self.last_prompt = ""
        self._answering = threading.Lock()  # the decoder's cache carries one answer's phases
        self.window_side_px = model_window_px(self.vlm) if config.object_window == "auto" else None
        """The smallest side of the object window the model sees [px]; ``None``: the whole crop."""

    def with_decoding(self, *, constrained: bool) -> RtGraspPredictor:
        """The same model (shared, not loaded again) and variant, decoding with or without constraints."""
        other = RtGraspPredictor(
            dataclasses.replace(self.config, constrained=constrained, variant=self.variant), vlm=self.vlm, table=self.table
        )
        other._indexes = self._indexes
        other.reasoning_constraint = self.reasoning_constraint
        return other

    def _constraint(self, regex: str) -> RegexConstraint:
        """The regex's constraint, compiled once per predictor (and the predictors that share its model)."""
        if regex not in self._indexes:
            self._indexes[regex] = RegexConstraint(regex_index(self.tokenizer, regex), self.tokenizer.eos_token_id, self.vlm.device)
        return self._indexes[regex]

    def _templates(self, prompt: str) -> TemplateConstraint:
        """The model's templates as answers after prompts that end as ``prompt`` does, built once
        per answer separator."""
        key = f"templates:{answer_separator(prompt)!r}"
        if key not in self._indexes:
            templates = load_templates(model_templates(self.vlm)).by_category.values()
            trie = TemplateTrie.build(self.tokenizer, prompt, (t for ts in templates for t in ts))
            self._indexes[key] = TemplateConstraint(trie, self.tokenizer.eos_token_id, self.vlm.device)
        return self._indexes[key]

    def _reasoning(self, inputs: Any, prompt: str) -> tuple[str, Any]:
        """The reasoning phase: its text and what the pose phase continues from. With
        ``predictor.reasoning=templates`` it is one whole template, within the longest one's
        tokens."""
        cfg, fmt = self.config, self.answer_format
        if cfg.reasoning != "templates":
            decoded = self.decoder.decode(inputs, cfg.max_reasoning_tokens, stop=fmt.marker, constraint=self.reasoning_constraint)
            return fmt.split(decoded.text), decoded
        templates = self._templates(prompt)
        decoded = self.decoder.decode(inputs, templates.trie.depth + 1, constraint=templates)
        new = decoded.sequence[0, inputs["input_ids"].shape[1] :].tolist()
        return templates.trie.template_of(new) or fmt.split(decoded.text), decoded

    def prompt(self, conversation: Conversation) -> str:
        """The chat prompt for a conversation, ending where the next answer starts."""
        return self.vlm.processor.apply_chat_template(conversation.messages(), add_generation_prompt=True)

    def _inputs(self, image: np.ndarray, text: str) -> Any:
        import torch

        inputs = self.vlm.processor(images=image, text=text, return_tensors="pt")
        return {
            k: (v.to(self.vlm.device, self.vlm.dtype) if torch.is_floating_point(v) else v.to(self.vlm.device)) for k, v in inputs.items()
        }

    def _text_inputs(self, text: str, like: dict[str, Any]) -> dict[str, Any]:
        """The ids the processor gives ``text`` with the image of ``like`` (its placeholder
        repeated as often as there), without preprocessing the image again."""
        processor = self.vlm.processor
        placeholder = processor.image_token
        count = int((like["input_ids"] == processor.image_token_id).sum())
        encoded = self.tokenizer(text.replace(placeholder, placeholder * count), return_tensors="pt")
        return {"input_ids": encoded["input_ids"].to(self.vlm.device), "attention_mask": encoded["attention_mask"].to(self.vlm.device)}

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

    def conversation(self, observation: Observation) -> Conversation:
        """The conversation an observation begins; for a model trained on object windows, a crop
        with depth is cut to the object's window, enlarged to the size the windows were built at."""
        crop = observation.crop
        if self.window_side_px is None or not np.any(crop.depth_m > 0):
            return super().conversation(observation)
        window = self.object_window(crop)
        height_px, width_px = crop.color_rgb.shape[:2]
        image = window.cut(crop.color_rgb, WINDOW_IMAGE_PX)
        return Conversation(image, [Turn("user", observation.instruction)], window=window, crop_size_px=(width_px, height_px))

    def object_window(self, crop: CropView) -> ObjectWindow:
        """The window around the largest blob above the table in ``crop``; the crop's centre where
        nothing stands above the table.

        Raises:
            BadObservationError: The predictor was built without the camera's view of the table.
        """
        if self.table is None or self.window_side_px is None:
            raise BadObservationError(
                "this model sees the object's window, which needs the camera's calibration and the table height: "
                "build the predictor from a workcell, or set predictor.object_window=off"
            )
        height_px, width_px = crop.depth_m.shape
        try:
            blob = largest_blob(crop, self.table.base_T_camera, self.table.table_z_m)
            centre, extent = box_centre_extent(blob.pixels_uv())
        except NoGraspError:
            centre, extent = (width_px / 2, height_px / 2), 0.0
        return window_around(centre, extent, (width_px, height_px), self.window_side_px)

    def _constrained(self, image: np.ndarray, prompt: str, inputs: Any, timing: dict[str, float]) -> str:
        """The reasoning phase (for a variant with one) up to the pose marker, then the pose
        under the variant's regex; the phases' times go into ``timing``."""
        cfg, fmt = self.config, self.answer_format
        reasoning, earlier = "", None
        if fmt.reasoning:
            start = time.perf_counter()
            if cfg.max_reasoning_tokens:
                reasoning, earlier = self._reasoning(inputs, prompt)
            timing["reasoning"] = time.perf_counter() - start
        start = time.perf_counter()
        continued, regex = pose_phase(fmt, prompt, reasoning)
        resume = earlier if reasoning and cfg.reuse_cache else None
        pose_inputs = inputs
        if resume is not None:  # the cache holds the image: only the text's ids are needed
            pose_inputs = self._text_inputs(continued, inputs)
        elif reasoning:
            pose_inputs = self._inputs(image, continued)
        pose_text = self.decoder.decode(pose_inputs, CONSTRAINED_TOKENS, constraint=self._constraint(regex), resume=resume).text.strip()
        timing["pose"] = time.perf_counter() - start
        return f"{reasoning}\n{pose_text}" if reasoning else pose_text

    def answer(self, conversation: Conversation) -> GraspPrediction:
        """Generate the next answer of a conversation and append it.

        Raises:
            AnswerParseError: Without constraints, the answer holds no valid pose.
        """
        with self._answering:
            return self._answer(conversation)

    def _answer(self, conversation: Conversation) -> GraspPrediction:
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
            text = self.decoder.decode(inputs, cfg.max_reasoning_tokens + cfg.max_pose_tokens).text
            timing["decode"] = time.perf_counter() - start
        else:
            text = self._constrained(image, prompt, inputs, timing)
        self.last_timing_s = timing
        text = text.strip()
        conversation.add("assistant", text)
        pose = fmt.parse(text)
        x, y = pose.x, pose.y
        if conversation.window is not None:
            x, y = conversation.window.to_crop(x, y, conversation.crop_size_px)
        return GraspPrediction(x=x, y=y, theta_rad=pose.theta_rad, text=text, timings_s=dict(timing))
