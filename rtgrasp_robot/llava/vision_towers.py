"""The vision towers a tiny LLaVA can be built with, one class each, in a registry.

Every tower here is a model that transformers itself builds from ``LlavaConfig.vision_config``
(``AutoModel.from_config``), so a folder saved with ``save_pretrained`` loads through the plain
``LlavaForConditionalGeneration.from_pretrained`` path, with no custom code to register:

- ``clip``: CLIP's ViT. Its patch embedding is one linear map of each patch, so at a 100 px input
  in 10 px patches a mug handle is a few pixels of one patch.
- ``conv-stem``: a convolutional stem before the ViT, as ViT-hybrid has. transformers builds it
  as DPT's hybrid embeddings (``DPTConfig(is_hybrid=True)``): a small BiT ResNet (a 7x7 stride-2
  convolution, a stride-2 max pool, then three bottleneck stages, the last two of stride 2; so
  one token per 16x16 input pixels) whose feature map a 1x1 convolution turns into tokens, with a
  class token and learnt positions, and a ViT encoder after it. The convolutions see every pixel
  of a patch with overlapping receptive fields, so what lies inside a patch (a thin handle off
  the body) reaches its token. BiT normalises with group norm, so training and inference compute
  the same function (no batch statistics).

A custom ``nn.Module`` tower would need its own config class registered with ``AutoConfig`` in
every process that loads the model, and a folder that plain transformers cannot read; the hybrid
DPT encoder gives the convolutional stem without that.
"""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING, Any, ClassVar, Literal

if TYPE_CHECKING:
    from typing import Protocol

    class TinySpec(Protocol):
        """The sizes of a tiny LLaVA that a tower reads (``rtgrasp_robot.llava.tiny.TinySpec`` has them)."""

        @property
        def image_size_px(self) -> int: ...
        @property
        def patch_size_px(self) -> int: ...
        @property
        def vision_hidden(self) -> int: ...
        @property
        def vision_layers(self) -> int: ...
        @property
        def sincos_positions(self) -> bool: ...


class VisionTower(abc.ABC):
    """How one kind of vision tower is configured and initialised in a tiny LLaVA."""

    name: ClassVar[str]
    summary: ClassVar[str]
    """One line for ``--help``."""
    feature_strategy: ClassVar[Literal["default", "full"]] = "default"
    """LLaVA's ``vision_feature_select_strategy``: ``default`` drops the class token."""
    feature_layer: ClassVar[int] = -2
    """LLaVA's ``vision_feature_layer``: which hidden state becomes the image tokens."""

    def check(self, spec: TinySpec) -> str | None:
        """What is wrong with ``spec`` for this tower, as one sentence naming ``model tiny``'s options
        and the fix, or ``None``."""
        if spec.image_size_px % spec.patch_size_px:
            return f"--image-size {spec.image_size_px} is not a multiple of --patch-size {spec.patch_size_px}; choose sizes that divide"
        if spec.sincos_positions and spec.vision_hidden % 4:
            return f"--sincos-positions needs a --vision-hidden divisible by 4, got {spec.vision_hidden}"
        return None

    @abc.abstractmethod
    def config(self, spec: TinySpec) -> Any:
        """The transformers config of the tower (``LlavaConfig.vision_config``)."""

    @abc.abstractmethod
    def position_table(self, tower: Any) -> Any:
        """The tower's position embeddings as a (1 + patches, width) tensor that can be written in
        place: the class token's row first, then the patches row by row."""


class ClipTower(VisionTower):
    """CLIP's ViT: a linear patch embedding (see the module docstring)."""

    name = "clip"
    summary = "CLIP's ViT: each patch is one linear map of its pixels"

    def config(self, spec: TinySpec) -> Any:
        from transformers import CLIPVisionConfig

        return CLIPVisionConfig(
            hidden_size=spec.vision_hidden,
            intermediate_size=2 * spec.vision_hidden,
            num_hidden_layers=spec.vision_layers,
            num_attention_heads=2,
            image_size=spec.image_size_px,
            patch_size=spec.patch_size_px,
            projection_dim=spec.vision_hidden,
        )

    def position_table(self, tower: Any) -> Any:
        return tower.embeddings.position_embedding.weight


class ConvStemTower(VisionTower):
    """A BiT convolutional stem feeding a ViT, as DPT's hybrid encoder (see the module docstring)."""

    name = "conv-stem"
    summary = "a convolutional stem (BiT, stride 16) feeding the ViT; needs --patch-size 16"
    feature_layer = -1
    STRIDE_PX: ClassVar[int] = 16
    """Input pixels per token: the stem (4) and the two strided stages (2 each)."""
    GROUPS: ClassVar[int] = 8
    """Group-norm groups in the stem; every channel count must divide by it."""

    def stem_channels(self, spec: TinySpec) -> list[int]:
        """Output channels of the stem's three stages: half, all and twice the tower's width."""
        return [spec.vision_hidden // 2, spec.vision_hidden, 2 * spec.vision_hidden]

    def check(self, spec: TinySpec) -> str | None:
        if spec.patch_size_px != self.STRIDE_PX:
            return f"--vision-tower conv-stem makes one token per {self.STRIDE_PX} px (its stride); pass --patch-size {self.STRIDE_PX}"
        # the stem's first convolution has a quarter of the width, and group norm splits it in GROUPS
        if spec.vision_hidden % (4 * self.GROUPS):
            return f"--vision-tower conv-stem needs a --vision-hidden divisible by {4 * self.GROUPS} (group norm), got {spec.vision_hidden}"
        return super().check(spec)

    def config(self, spec: TinySpec) -> Any:
        from transformers import BitConfig, DPTConfig

        channels = self.stem_channels(spec)
        # out_features is BitConfig's public setter (it sets the out indices too), though its __init__ signature
        # names only the private _out_features, which would not.
        stem = BitConfig(
            layer_type="bottleneck",
            embedding_size=channels[0] // 2,
            hidden_sizes=channels,
            depths=[1, 1, 1],
            out_features=["stage1", "stage2", "stage3"],
            num_groups=self.GROUPS,
            global_padding="same",
            embedding_dynamic_padding=True,
        )
        side = spec.image_size_px // self.STRIDE_PX
        return DPTConfig(
            is_hybrid=True,
            backbone_config=stem,
            backbone_featmap_shape=[1, channels[-1], side, side],
            image_size=spec.image_size_px,
            patch_size=self.STRIDE_PX,
            hidden_size=spec.vision_hidden,
            num_hidden_layers=spec.vision_layers,
            num_attention_heads=2,
            intermediate_size=2 * spec.vision_hidden,
        )

    def position_table(self, tower: Any) -> Any:
        return tower.embeddings.position_embeddings[0]


VISION_TOWERS: dict[str, VisionTower] = {tower.name: tower for tower in (ClipTower(), ConvStemTower())}
"""The towers by name, as ``model tiny --vision-tower`` takes them."""


def vision_tower(name: str) -> VisionTower:
    """The registered tower called ``name``.

    Raises:
        ValueError: No tower of that name.
    """
    try:
        return VISION_TOWERS[name]
    except KeyError:
        raise ValueError(f"no vision tower {name!r}; choose one of {', '.join(VISION_TOWERS)}") from None
