"""What the application and the physics simulator process say to each other.

Requests and replies are msgpack maps on a ZeroMQ REQ/REP pair on 127.0.0.1. A request is
``{"v": VERSION, "op": NAME, ...}``; a reply is ``{"ok": true, ...}`` or ``{"ok": false,
"error": TEXT}``. Images travel as ``{"dtype", "shape", "data"}`` with the raw bytes.

Operations: ``ping``; ``place`` (``index``, ``base_T_object`` as 4x4 rows [m], ``settle_s``);
``render`` (``color`` uint8 HxWx3, ``depth`` float32 HxW z-depth [m], 0 = invalid);
``pose`` (``pose`` 4x4 rows or nil, ``rest_z_m``); ``evidence`` (``times_s``, ``lift_m``,
``collision``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgpack
import numpy as np
from numpy.typing import NDArray

from rtgrasp_robot.config.loader import load, to_plain
from rtgrasp_robot.geometry.calibration_file import Calibration, load_calibration
from rtgrasp_robot.objects.object_set import ObjectSpec

VERSION = 1
MAX_MESSAGE_BYTES = 64 * 1024 * 1024


class ProtocolError(ValueError):
    """A message that is not a request of this version."""


@dataclass(frozen=True)
class SceneSpec:
    """What the simulator process builds.

    Attributes:
        objects: Every object the session may place.
        calibration: The camera's true pose and intrinsics.
        base_T_table: Table pose; origin on the top surface [m].
        home_q_rad: Where the arm starts (7,) [rad].
        hand_width_m: Initial finger opening [m].
        hostname_candidates: Loopback addresses franky-sim may bind the libfranka ports on.
        window_sizes_px: The (width, height) of each window the session will render alone (its
            crop) [px]: the simulator makes their renderers before it serves.
    """

    objects: list[ObjectSpec]
    calibration: Calibration
    base_T_table: NDArray[np.float64]
    home_q_rad: tuple[float, ...]
    hand_width_m: float
    hostname_candidates: list[str]
    window_sizes_px: list[tuple[int, int]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """Plain data for the spec file."""
        return {
            "objects": [to_plain(o) for o in self.objects],
            "calibration": str(self.calibration.path),
            "base_T_table": np.asarray(self.base_T_table).tolist(),
            "home_q_rad": list(self.home_q_rad),
            "hand_width_m": self.hand_width_m,
            "hostname_candidates": list(self.hostname_candidates),
            "window_sizes_px": [list(size) for size in self.window_sizes_px],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SceneSpec:
        """The inverse of :meth:`to_dict`."""
        return cls(
            objects=[load(ObjectSpec, o, "<physics scene>", f"objects[{i}]") for i, o in enumerate(data["objects"])],
            calibration=load_calibration(Path(data["calibration"]), "<physics scene>", "calibration"),
            base_T_table=np.array(data["base_T_table"], dtype=float),
            home_q_rad=tuple(data["home_q_rad"]),
            hand_width_m=float(data["hand_width_m"]),
            hostname_candidates=list(data["hostname_candidates"]),
            window_sizes_px=[(int(w), int(h)) for w, h in data.get("window_sizes_px", [])],
        )


def pack(message: dict[str, Any]) -> bytes:
    """Serialise a request or reply."""
    return msgpack.packb(message, use_bin_type=True)


def request(op: str, **fields: Any) -> bytes:
    """A serialised request."""
    return pack({"v": VERSION, "op": op, **fields})


def unpack_request(data: bytes) -> dict[str, Any]:
    """Parse a request.

    Raises:
        ProtocolError: Too large, not msgpack, not a map, or another version.
    """
    if len(data) > MAX_MESSAGE_BYTES:
        raise ProtocolError(f"request of {len(data)} bytes exceeds {MAX_MESSAGE_BYTES}")
    try:
        message = msgpack.unpackb(data, raw=False)
    except (ValueError, msgpack.UnpackException) as error:
        raise ProtocolError(f"not a msgpack request: {error}") from None
    if not isinstance(message, dict) or "op" not in message:
        raise ProtocolError("a request is a map with an 'op'")
    if message.get("v") != VERSION:
        raise ProtocolError(f"protocol version {message.get('v')!r}; this simulator speaks {VERSION}")
    return message


def unpack_reply(data: bytes) -> dict[str, Any]:
    """Parse a reply; an error reply raises.

    Raises:
        ProtocolError: Not a reply, or the simulator reported an error.
    """
    message = msgpack.unpackb(data, raw=False)
    if not isinstance(message, dict) or "ok" not in message:
        raise ProtocolError("the physics simulator sent something that is not a reply")
    if not message["ok"]:
        raise ProtocolError(f"the physics simulator refused: {message.get('error')}")
    return message


def ok(**fields: Any) -> dict[str, Any]:
    """A success reply."""
    return {"ok": True, **fields}


def error(text: str) -> dict[str, Any]:
    """An error reply."""
    return {"ok": False, "error": text}


def new_evidence() -> dict[str, Any]:
    """Empty trial evidence."""
    return {"times_s": [], "lift_m": [], "collision": None, "max_width_m": None, "max_sink_m": 0.0, "sink_where": None}


def pack_image(image: NDArray) -> dict[str, Any]:
    """An image as plain fields."""
    image = np.ascontiguousarray(image)
    return {"dtype": image.dtype.str, "shape": list(image.shape), "data": image.tobytes()}


def unpack_image(fields: dict[str, Any]) -> NDArray:
    """The inverse of :func:`pack_image`."""
    return np.frombuffer(fields["data"], dtype=np.dtype(fields["dtype"])).reshape(fields["shape"]).copy()
