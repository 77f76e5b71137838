"""The projector between the vision tower and the language model, and what a base model is.

The paper fine-tuned LLaVA-7B v0, whose projector is one linear layer. transformers' LLaVA always
builds two linear layers with an activation between them (LLaVA-1.5's MLP); with
``projector_hidden_act: linear`` and the second layer fixed at the identity, that is exactly one
linear layer: :func:`make_linear_projector` sets a model up so, optionally with a v0
checkpoint's ``mm_projector`` weights, and the training strategies keep the second layer frozen
(:func:`frozen_projector_parameters`).
"""

from __future__ import annotations

from typing import Any

LINEAR_ACT = "linear"
"""``projector_hidden_act`` of a v0-style linear projector."""
PAPER_BASE_MODEL = "LLaVA-7B v0 (LLaMA-7B; CLIP ViT-L/14 at 224 px; a linear projector; the v0 conversation template)"
"""The base model of the paper's experiments."""


def is_linear_projector(model: Any) -> bool:
    """Whether the model's projector is v0-style: one linear map (identity activation)."""
    return getattr(model.config, "projector_hidden_act", None) == LINEAR_ACT


def make_linear_projector(model: Any, weight: Any = None, bias: Any = None) -> Any:
    """Turn a LLaVA model's projector into a v0-style linear one, in place.

    The first layer keeps its weights, or takes ``weight`` and ``bias`` (a v0 checkpoint's
    ``model.mm_projector.weight`` and ``.bias``, shaped (text hidden, vision hidden) and (text
    hidden,)); the activation becomes the identity and the second layer the identity matrix with a
    zero bias. ``save_pretrained`` then writes a model that loads as it is.

    Returns:
        The model.

    Raises:
        ValueError: ``weight`` or ``bias`` of the wrong shape.
    """
    import torch
    from transformers.activations import ACT2FN

    projector = model.model.multi_modal_projector
    first, second = projector.linear_1, projector.linear_2
    with torch.no_grad():
        if weight is not None:
            if tuple(weight.shape) != tuple(first.weight.shape) or (bias is not None and tuple(bias.shape) != (first.out_features,)):
                raise ValueError(
                    f"a linear projector for this model is {tuple(first.weight.shape)} with a ({first.out_features},) bias; "
                    f"got {tuple(weight.shape)} and {None if bias is None else tuple(bias.shape)}"
                )
            first.weight.copy_(weight)
            if bias is not None and first.bias is not None:
                first.bias.copy_(bias)
        second.weight.copy_(torch.eye(second.out_features, dtype=second.weight.dtype))
        if second.bias is not None:
            second.bias.zero_()
    model.config.projector_hidden_act = LINEAR_ACT
    projector.act = ACT2FN[LINEAR_ACT]
    return model


def frozen_projector_parameters(model: Any) -> list[Any]:
    """The projector parameters that must not train: a linear projector's fixed identity layer."""
    if not is_linear_projector(model):
        return []
    return [p for name, p in model.named_parameters() if "multi_modal_projector" in name and ".linear_2." in name]


def describe_base(model: Any, processor: Any) -> dict[str, Any]:
    """What a LLaVA-family base model is, for run cards: its language model, vision tower, projector
    and where its chat template comes from."""
    config = model.config
    text, vision = config.text_config, config.vision_config
    projector = (
        "linear (v0-style: one linear layer; projector_hidden_act linear, second layer the identity)"
        if is_linear_projector(model)
        else f"MLP (two linear layers, {config.projector_hidden_act}), as LLaVA-1.5"
    )
    return {
        "architecture": type(model).__name__,
        "model_type": config.model_type,
        "language_model": f"{text.model_type}, {text.num_hidden_layers} layers, hidden size {text.hidden_size}",
        "vision_tower": f"{vision.model_type}, {vision.image_size} px input, {vision.patch_size} px patches, feature layer {config.vision_feature_layer}",
        "projector": projector,
        "chat_template": "the processor's own (chat_template of the base model folder)"
        if getattr(processor, "chat_template", None)
        else "none",
        "paper_base_model": PAPER_BASE_MODEL,
    }
