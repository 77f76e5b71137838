"""Config of the ``rtgrasp`` predictor."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

from rtgrasp_robot.answer import ANSWER_FORMATS
from rtgrasp_robot.config.loader import setting
from rtgrasp_robot.config.shipped_models import DEFAULT_MODEL_ID
from rtgrasp_robot.predictors.predictor import DEVICE_HELP, PredictorConfig, is_device_name

if TYPE_CHECKING:
    from rtgrasp_robot.backend_context import BuildContext
    from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor


def _decoders() -> tuple[str, ...]:
    from rtgrasp_robot.predictors.rtgrasp.decoding import DECODERS

    return DECODERS


@PredictorConfig.register("rtgrasp")
@dataclass(frozen=True, kw_only=True)
class RtGraspPredictorConfig(PredictorConfig):
    """A LLaVA-family model from a local folder, optionally with a LoRA adapter."""

    model: str = setting(
        DEFAULT_MODEL_ID,
        help=f"folder of the model (save_pretrained format), or a shipped model's id; default: the shipped {DEFAULT_MODEL_ID}",
        path=True,
    )
    adapter: str | None = setting(None, help="folder of a PEFT LoRA adapter for that model", path=True)
    device: str = setting("auto", help="auto, cpu or cuda[:N]", pattern=is_device_name, pattern_help=DEVICE_HELP)
    dtype: Literal["auto", "float32", "bfloat16", "float16"] = setting("auto", help="weights dtype; auto: bf16/fp16 on CUDA, fp32 on CPU")
    quantization: Literal["none", "8bit", "4bit"] = setting("none", help="bitsandbytes loading on CUDA")
    variant: str = setting(
        "auto",
        help="the answer variant the model was trained on; auto: the one its training run recorded (answer_variant.json), else rt",
        pattern=lambda v: v == "auto" or v in ANSWER_FORMATS,
        pattern_help=f"auto or one of {', '.join(ANSWER_FORMATS)}",
    )
    constrained: bool = setting(True, help="constrain the pose so that every answer parses")
    reasoning: Literal["free", "templates"] = setting(
        "free",
        help="templates: the reasoning must be one of the templates the model was trained on, "
        "chosen by the model token by token (rt models); free: any text within the token budget",
    )
    max_reasoning_tokens: int = setting(96, help="token budget of the reasoning phase", ge=0, le=2048)
    reuse_cache: bool = setting(
        True, help="continue the pose from the reasoning's key-value cache instead of encoding the image and prompt again"
    )
    max_pose_tokens: int = setting(48, help="token budget of the pose, without constraints", ge=8, le=256)
    decoder: str = setting(
        "auto",
        help="lean: greedy decoding in the predictor's own loop on the key-value cache; generate: transformers' generate(); "
        "auto: lean, or generate to sample",
        pattern=lambda v: v in _decoders(),
        pattern_help="auto, lean or generate",
    )
    object_window: Literal["auto", "off"] = setting(
        "auto",
        help="auto: a model trained on object windows (dataset build --object-window; its object_window.json) sees the "
        "same window of the crop around the object segmented in depth; off: the whole crop",
    )
    sample: bool = setting(False, help="sample instead of greedy decoding")
    temperature: float = setting(0.7, help="sampling temperature", gt=0.0, le=5.0)
    top_p: float = setting(0.9, help="nucleus sampling mass", gt=0.0, le=1.0)
    seed: int = setting(0, help="seed for sampling")

    def make(self, context: BuildContext) -> RtGraspPredictor:
        """Load the model (this takes a while for a 7B model)."""
        from rtgrasp_robot.config.shipped_models import workcell_model_folder
        from rtgrasp_robot.errors import ConfigError
        from rtgrasp_robot.predictors.rtgrasp.rtgrasp_predictor import RtGraspPredictor, TableView

        if not self.model:
            raise ConfigError("<workcell>", "predictor.model", "the rtgrasp predictor needs a model folder: pass --model DIR")
        return RtGraspPredictor(
            self,
            model_dir=workcell_model_folder(self.model, context.resolve),
            adapter_dir=context.resolve(self.adapter) if self.adapter else None,
            table=TableView(context.calibration.base_T_camera, context.table_origin_m[2]),
        )
