"""Loading a LLaVA-family model and its processor from a local folder; nothing is fetched."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rtgrasp_robot.errors import MissingExtraError, ModelLoadError
from rtgrasp_robot.llava.checksums import verify_checksums
from rtgrasp_robot.llava.shapes import check_model_shapes
from rtgrasp_robot.stops import checkpoint

LLAVA_MODEL_TYPES = ("llava", "llava_next", "llava_onevision", "vipllava")
PROJECTOR_FILE = "projector.safetensors"
"""What a pre-training run saves: the trained projector's weights."""


def _load_projector(model: Any, path: Path) -> None:
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    projector = model.model.multi_modal_projector
    try:
        state = load_file(str(path))
    except (SafetensorError, OSError) as err:
        raise ModelLoadError(
            str(path), "predictor.adapter", f"the projector's weights file is damaged ({str(err)[:160]}); restore it or train again"
        ) from None
    try:
        projector.load_state_dict(state)
    except RuntimeError as err:
        raise ModelLoadError(
            str(path), "predictor.adapter", f"the projector does not fit the base model ({str(err).splitlines()[0][:160]})"
        ) from None


_SETTINGS_SECTIONS = ("image_processor", "video_processor", "feature_extractor", "vision_config", "text_config")
"""Keys of a model folder's JSON files whose values are settings of their own (mappings)."""


def _refuse_json_that_is_no_mapping(model_dir: Path, key: str) -> None:
    """Refuse a settings file of the folder (``processor_config.json``, ...) that is not a JSON
    object, or holds a section that is not one: transformers fails on them deep inside."""
    for path in sorted(model_dir.glob("*.json")):
        try:
            doc = json.loads(path.read_bytes().decode("utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            raise ModelLoadError(str(model_dir), key, f"{path.name} is not readable JSON ({err}); restore it") from None
        sections = {k: v for k, v in doc.items() if k in _SETTINGS_SECTIONS} if isinstance(doc, dict) else {}
        bad = next((k for k, v in sections.items() if v is not None and not isinstance(v, dict)), None)
        if not isinstance(doc, dict) or bad:
            what = f"its '{bad}' is {type(sections[bad]).__name__}" if bad else f"it is a JSON {type(doc).__name__}"
            raise ModelLoadError(str(model_dir), key, f"{path.name} is not a settings file ({what}, not a mapping); restore it")


def _refuse_missing_weights(model_dir: Path, key: str, info: dict[str, Any]) -> None:
    """Refuse weights files that leave parameters out: transformers would start them at random."""
    missing = sorted(info.get("missing_keys") or [])
    if missing:
        weights = ", ".join(sorted(p.name for p in model_dir.glob("*.safetensors"))) or "no *.safetensors file"
        raise ModelLoadError(
            str(model_dir),
            key,
            f"the weights ({weights}) lack {len(missing)} parameters, e.g. {missing[0]}; "
            "the model would start them at random: restore the weights file",
        )


def _check_adapter_config(path: Path) -> None:
    """Refuse an ``adapter_config.json`` that is not a JSON object, naming the file (PEFT's own
    error reads as if the adapter did not fit the base model)."""
    try:
        doc = json.loads(path.read_bytes())
    except OSError as err:
        raise ModelLoadError(str(path), "predictor.adapter", f"cannot be read ({err.strerror or err})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ModelLoadError(
            str(path), "predictor.adapter", f"is not valid JSON ({err}); restore the adapter folder or train it again"
        ) from None
    if not isinstance(doc, dict):
        raise ModelLoadError(
            str(path), "predictor.adapter", f"holds a JSON {type(doc).__name__}, not an adapter's settings; restore the adapter folder"
        )


@dataclass
class LoadedVLM:
    """A model ready to generate.

    Attributes:
        processor: The processor (image processor + tokenizer + chat template).
        model: The model, in eval mode, on ``device``.
        device: ``"cpu"`` or ``"cuda"``.
        dtype: The torch dtype of the weights.
        path: The base model folder.
        adapter: The LoRA adapter folder, if one was applied.
    """

    processor: Any
    model: Any
    device: str
    dtype: Any
    path: Path
    adapter: Path | None


def _torch():
    try:
        import torch
        import transformers  # noqa: F401 - only checks that it is installed
    except ImportError:
        raise MissingExtraError("torch/transformers", "core") from None
    return torch


def choose_device_dtype(device: str = "auto", dtype: str = "auto") -> tuple[str, Any]:
    """Pick the device and dtype: CUDA with bf16 (fp16 without bf16 support), else CPU with fp32."""
    torch = _torch()
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    if dtype == "auto":
        if device.startswith("cuda"):
            dtype = "bfloat16" if torch.cuda.is_bf16_supported() else "float16"
        else:
            dtype = "float32"
    return device, getattr(torch, dtype)


def load_vlm(
    model_dir: Path,
    adapter_dir: Path | None = None,
    *,
    device: str = "auto",
    dtype: str = "auto",
    quantization: str = "none",
    key: str = "predictor.model",
) -> LoadedVLM:
    """Load processor and model from ``model_dir``, optionally with a PEFT LoRA adapter.

    Args:
        model_dir: A folder saved with ``save_pretrained`` (e.g. LLaVA-1.5-7B in HF format).
        adapter_dir: A PEFT adapter folder trained for this base.
        device: ``auto``, ``cpu`` or ``cuda[:N]``.
        dtype: ``auto``, ``float32``, ``bfloat16`` or ``float16``.
        quantization: ``none``, ``8bit``, ``4bit`` or ``nf4`` (QLoRA's 4-bit NF4, double-quantized) (CUDA with bitsandbytes only).
        key: The configuration key that named ``model_dir``, for errors.

    Returns:
        The loaded model.

    Raises:
        ModelLoadError: The folder is missing, not a LLaVA-family model, or the adapter does
            not fit it.
        StopSignal: A stop request arrived (:mod:`rtgrasp_robot.stops`); it is raised between the
            load's steps (the loads run in this thread: a helper thread left in native code
            aborts the process at exit).
    """
    checkpoint()
    torch = _torch()
    from safetensors import SafetensorError
    from transformers import AutoProcessor, LlavaForConditionalGeneration

    model_dir = Path(model_dir)
    config_path = model_dir / "config.json"
    if not config_path.is_file():
        raise ModelLoadError(str(model_dir), key, "no config.json there; point it at a folder written by save_pretrained")
    try:
        model_type = json.loads(config_path.read_text()).get("model_type")
    except json.JSONDecodeError as err:
        raise ModelLoadError(str(model_dir), key, f"config.json is not valid JSON ({err})") from None
    if model_type not in LLAVA_MODEL_TYPES:
        raise ModelLoadError(
            str(model_dir), key, f"model_type is {model_type!r}; expected a LLaVA-family model ({', '.join(LLAVA_MODEL_TYPES)})"
        )
    verify_checksums(model_dir, key)
    check_model_shapes(model_dir, key)  # before anything is built: a partial config must not mean a 7B default
    device, torch_dtype = choose_device_dtype(device, dtype)
    kwargs: dict[str, Any] = {"local_files_only": True, "dtype": torch_dtype, "output_loading_info": True}
    if quantization != "none":
        if not device.startswith("cuda"):
            raise ModelLoadError(str(model_dir), "predictor.quantization", f"{quantization} loading needs CUDA")
        try:
            import bitsandbytes  # noqa: F401 - only checks that the gpu extra is installed
            from transformers import BitsAndBytesConfig
        except ImportError:
            raise MissingExtraError("bitsandbytes", "gpu") from None
        kwargs["quantization_config"] = BitsAndBytesConfig(
            load_in_8bit=quantization == "8bit",
            load_in_4bit=quantization in ("4bit", "nf4"),
            # QLoRA's: NF4 with double quantization, computing in the model's dtype
            **(
                {"bnb_4bit_quant_type": "nf4", "bnb_4bit_use_double_quant": True, "bnb_4bit_compute_dtype": torch_dtype}
                if quantization == "nf4"
                else {}
            ),
        )
    _refuse_json_that_is_no_mapping(model_dir, key)
    checkpoint()
    try:
        processor = AutoProcessor.from_pretrained(model_dir, local_files_only=True)
        checkpoint()
        # output_loading_info=True (in kwargs) makes from_pretrained return (model, info); its annotation does not say so
        model: Any  # a LlavaForConditionalGeneration; below, maybe the PeftModel around it
        info: dict[str, Any]
        model, info = LlavaForConditionalGeneration.from_pretrained(model_dir, **kwargs)
    except (OSError, ValueError, KeyError, RuntimeError, TypeError) as err:  # TypeError: a processor_config.json of the wrong shape
        raise ModelLoadError(str(model_dir), key, f"{type(err).__name__}: {str(err).splitlines()[0][:300] if str(err) else ''}") from None
    except SafetensorError as err:
        raise ModelLoadError(str(model_dir), key, f"a weights file is damaged ({err}); restore it") from None
    _refuse_missing_weights(model_dir, key, info)
    checkpoint()
    adapter = None
    if adapter_dir is not None and (Path(adapter_dir) / PROJECTOR_FILE).is_file():
        adapter = Path(adapter_dir)
        _load_projector(model, adapter / PROJECTOR_FILE)
    elif adapter_dir is not None:
        adapter = Path(adapter_dir)
        if (adapter / "adapter" / "adapter_config.json").is_file():
            adapter = adapter / "adapter"
        if not (adapter / "adapter_config.json").is_file():
            raise ModelLoadError(
                str(adapter),
                "predictor.adapter",
                f"no adapter_config.json or {PROJECTOR_FILE} there; pass a PEFT adapter or a training run folder",
            )
        _check_adapter_config(adapter / "adapter_config.json")
        try:
            from peft import PeftModel
        except ImportError:
            raise MissingExtraError("peft", "core") from None
        try:
            model = PeftModel.from_pretrained(model, adapter, is_trainable=False)
        except (RuntimeError, ValueError, KeyError) as err:
            raise ModelLoadError(
                str(adapter), "predictor.adapter", f"the adapter does not fit the base model ({str(err).splitlines()[0][:200]})"
            ) from None
    checkpoint()
    if quantization == "none":
        model = model.to(device)
    model.eval()
    torch.set_grad_enabled(False)
    return LoadedVLM(processor=processor, model=model, device=device, dtype=torch_dtype, path=model_dir, adapter=adapter)
