"""GR-ConvNet's network, after Kumra et al. 2020, "Antipodal Robotic Grasping using Generative
Residual Convolutional Neural Network".

An RGB-D image (depth first, then R, G, B) goes through three convolutions (9x9 at full size,
then two 4x4 with stride 2, each with batch norm and ReLU), five residual blocks at a quarter of
the size, and three transposed convolutions back up to full size (two 4x4 with stride 2, a 9x9
at stride 1); four 1x1 heads give the maps of grasp quality, cos 2θ, sin 2θ and opening width,
each the size of the input. With 32 base channels it has about 1.9 M parameters.

This module imports torch; import it only where the network is needed.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import torch
from torch import nn

from rtgrasp_robot.errors import ConfigError, ModelLoadError
from rtgrasp_robot.llava.checksums import verify_checksums

WEIGHTS_FILE = "grconvnet.safetensors"
WEIGHTS_FORMAT = "rtgrasp-grconvnet/1"
INPUT_CHANNELS = 4  # depth, R, G, B
MAP_NAMES = ("quality", "cos2theta", "sin2theta", "width")


@dataclass(frozen=True, kw_only=True)
class Architecture:
    """The network's size.

    Attributes:
        input_px: Side of the square input and of the output maps [px]; a multiple of 4.
        channels: Channels after the first convolution (doubled twice on the way down).
        residual_blocks: Residual blocks at the bottleneck.
    """

    input_px: int = 224
    channels: int = 32
    residual_blocks: int = 5

    def __post_init__(self) -> None:
        if self.input_px < 8 or self.input_px % 4:
            raise ValueError(f"input_px must be a multiple of 4 and at least 8, got {self.input_px}")
        if self.channels < 1 or self.residual_blocks < 0:
            raise ValueError(f"channels must be >= 1 and residual_blocks >= 0, got {self.channels}, {self.residual_blocks}")


def _conv_bn(conv: nn.Module, channels: int) -> nn.Sequential:
    return nn.Sequential(conv, nn.BatchNorm2d(channels), nn.ReLU(inplace=True))


class ResidualBlock(nn.Module):
    """Two 3x3 convolutions with batch norm, ReLU between them, and the input added back."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(channels, channels, 3, padding=1),
            nn.BatchNorm2d(channels),
            nn.ReLU(inplace=True),
            nn.Conv2d(channels, channels, 3, padding=1),
            nn.BatchNorm2d(channels),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class GrConvNet(nn.Module):
    """The generative residual network: (B, 4, N, N) images to (B, 4, N, N) maps.

    Args:
        architecture: Its size.
    """

    def __init__(self, architecture: Architecture) -> None:
        super().__init__()
        self.architecture = architecture
        c = architecture.channels
        self.down = nn.Sequential(
            _conv_bn(nn.Conv2d(INPUT_CHANNELS, c, 9, padding=4), c),
            _conv_bn(nn.Conv2d(c, 2 * c, 4, stride=2, padding=1), 2 * c),
            _conv_bn(nn.Conv2d(2 * c, 4 * c, 4, stride=2, padding=1), 4 * c),
        )
        self.residual = nn.Sequential(*(ResidualBlock(4 * c) for _ in range(architecture.residual_blocks)))
        self.up = nn.Sequential(
            _conv_bn(nn.ConvTranspose2d(4 * c, 2 * c, 4, stride=2, padding=1), 2 * c),
            _conv_bn(nn.ConvTranspose2d(2 * c, c, 4, stride=2, padding=1), c),
            nn.ConvTranspose2d(c, c, 9, padding=4),
        )
        self.heads = nn.Conv2d(c, len(MAP_NAMES), 1)  # one 1x1 head per map, as one layer

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """The maps, channels in :data:`MAP_NAMES` order."""
        return self.heads(self.up(self.residual(self.down(x))))


def choose_device(name: str, key: str = "predictor.device") -> str:
    """``auto``: CUDA when there is a GPU, else the CPU; ``cpu`` or ``cuda[:N]`` as given.

    Raises:
        ConfigError: CUDA asked for where there is none.
    """
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError("<workcell>", key, f"{name} asked for, but torch sees no CUDA device; use cpu or auto")
    return name


def parameter_count(network: nn.Module) -> int:
    """Trainable parameters."""
    return sum(p.numel() for p in network.parameters() if p.requires_grad)


def save_weights(network: GrConvNet, path: Path) -> Path:
    """Write the weights and the architecture as safetensors.

    Args:
        network: The network.
        path: The file (conventionally ``RUN_DIR/grconvnet.safetensors``).

    Returns:
        ``path``.
    """
    from safetensors.torch import save_file

    state = {k: v.detach().cpu().contiguous() for k, v in network.state_dict().items()}
    save_file(state, str(path), metadata={"format": WEIGHTS_FORMAT, "architecture": json.dumps(asdict(network.architecture))})
    return path


def weights_file(path: Path) -> Path:
    """The weights file of a run folder, or ``path`` itself when it is a file."""
    path = Path(path)
    return path / WEIGHTS_FILE if path.is_dir() else path


def load_weights(path: Path, device: str = "cpu", key: str = "predictor.weights") -> GrConvNet:
    """Load a network written by :func:`save_weights`, in eval mode.

    Args:
        path: A run folder of ``train --arch grconvnet``, or its weights file.
        device: Where to put it.
        key: The setting that named ``path``, for errors.

    Raises:
        ModelLoadError: No such file, a file listed in the folder's ``checksums.sha256`` missing
            or damaged, not a GR-ConvNet safetensors file, or weights that do not fit the
            architecture they claim.
    """
    from safetensors import SafetensorError, safe_open

    file = weights_file(path)
    if file.parent.is_dir():
        verify_checksums(file.parent, key)
    if not file.is_file():
        raise ModelLoadError(
            str(file),
            key,
            "no such weights file; train one with `rtgrasp-robot train --arch grconvnet --data DIR --out RUN_DIR` and pass RUN_DIR",
        )
    try:
        with safe_open(str(file), framework="pt") as handle:
            metadata = handle.metadata() or {}
            state = {name: handle.get_tensor(name) for name in handle.keys()}  # noqa: SIM118 - safe_open is no mapping: not iterable
    except (SafetensorError, OSError, ValueError) as err:
        raise ModelLoadError(str(file), key, f"not a readable safetensors file ({err}); train it again or copy it whole") from None
    if metadata.get("format") != WEIGHTS_FORMAT:
        raise ModelLoadError(str(file), key, f"not GR-ConvNet weights (format {metadata.get('format')!r}, expected {WEIGHTS_FORMAT!r})")
    try:
        network = GrConvNet(Architecture(**json.loads(metadata["architecture"])))
        network.load_state_dict(state)
    except (KeyError, TypeError, ValueError, RuntimeError) as err:
        raise ModelLoadError(
            str(file), key, f"the weights do not fit the GR-ConvNet architecture ({str(err).splitlines()[0][:160]})"
        ) from None
    return network.to(device).eval()
