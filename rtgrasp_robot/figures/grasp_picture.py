"""One trial as a picture: its crop with the predicted grasp rectangle, coloured by outcome, and a
caption with the object, the outcome and the first words of the predictor's reasoning.

The rectangle is the one the trial log drew (:mod:`rtgrasp_robot.record.grasp_view`): its two long
sides are the finger jaws, drawn thick, at the predicted centre, angle and opening in crop pixels.
Lines are drawn without anti-aliasing, so the outcome's colour appears exactly where the grasp is.
"""

from __future__ import annotations

import enum
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rtgrasp_robot.record.grasp_view import GraspView

if TYPE_CHECKING:
    from PIL import Image

CAPTION_LINES = 3
REASONING_WORDS = 16
NO_CROP_RGB = (235, 235, 235)
TEXT_RGB = (30, 30, 30)
BACKGROUND_RGB = (255, 255, 255)
CAPTION_SHADE = 0.75  # the outcome line's colour: the outcome's, darker, to read on white


class OutcomeKind(enum.Enum):
    """How a picture colours a trial."""

    SUCCESS = "success"
    FAILURE = "failure"
    IMPOSSIBLE_GRASP = "impossible_grasp"
    UNFINISHED = "unfinished"

    @classmethod
    def of(cls, status: str | None, reason: str | None) -> OutcomeKind:
        """The kind of a logged outcome: an impossible grasp is a failure of its own colour."""
        if status == "success":
            return cls.SUCCESS
        if status == "failure":
            return cls.IMPOSSIBLE_GRASP if reason == "impossible_grasp" else cls.FAILURE
        return cls.UNFINISHED

    @property
    def rgb(self) -> tuple[int, int, int]:
        """The colour of its rectangle and frame."""
        return OUTCOME_RGB[self]

    @property
    def label(self) -> str:
        """Its name in a legend."""
        return self.value.replace("_", " ")


OUTCOME_RGB = {
    OutcomeKind.SUCCESS: (0, 200, 80),
    OutcomeKind.FAILURE: (235, 30, 30),
    OutcomeKind.IMPOSSIBLE_GRASP: (255, 150, 0),
    OutcomeKind.UNFINISHED: (130, 130, 130),
}


@dataclass(frozen=True)
class PictureStyle:
    """Sizes of one trial's picture [px].

    Attributes:
        width_px: The picture's width; the crop is scaled to it.
        jaw_px: Line width of the finger jaws.
        side_px: Line width of the rectangle's other two sides.
        frame_px: Width of the outcome-coloured frame around the crop.
        font_px: Caption font size.
    """

    width_px: int = 400
    jaw_px: int = 5
    side_px: int = 2
    frame_px: int = 4
    font_px: int = 15

    @classmethod
    def for_width(cls, width_px: int) -> PictureStyle:
        """A style scaled from the full-size one to ``width_px``."""
        scale = width_px / cls.width_px
        return cls(width_px, max(3, round(5 * scale)), max(1, round(2 * scale)), max(3, round(4 * scale)), max(11, round(15 * scale)))


def _font(size_px: int):
    from PIL import ImageFont

    return ImageFont.load_default(size=size_px)


def outcome_line(view: GraspView) -> str:
    """``success``, ``failure: missed``, ``impossible grasp`` or ``no outcome logged``."""
    kind = OutcomeKind.of(view.status, view.reason)
    if kind is OutcomeKind.FAILURE:
        return f"failure: {view.reason}"
    if kind is OutcomeKind.UNFINISHED:
        return f"{view.status}: {view.reason}" if view.status else "no outcome logged"
    return kind.label


def reasoning_words(text: str, words: int = REASONING_WORDS) -> str:
    """The first ``words`` words of the predictor's text, with an ellipsis where it goes on."""
    split = text.split()
    return " ".join(split[:words]) + (" …" if len(split) > words else "") if split else "(no text)"


def _caption(view: GraspView, width_px: int, font) -> list[str]:
    """The caption's lines: object and trial, outcome, then the reasoning wrapped to the width."""
    chars = max(12, int(width_px / max(1.0, font.getlength("n"))))
    head = f"{view.object_name or '?'}  ({view.trial_id or '?'})"
    wrapped = textwrap.wrap(reasoning_words(view.text), chars) or [""]
    lines = [head, outcome_line(view), *wrapped]
    if len(lines) > CAPTION_LINES + 1:
        lines = lines[: CAPTION_LINES + 1]
        lines[-1] = lines[-1].rstrip(" …") + " …"
    return lines


def _draw_jaws(draw, jaws, kind: OutcomeKind, style: PictureStyle, scale: float) -> None:
    """The grasp rectangle: thick finger jaws, thin other sides and the centre [picture px]."""
    f = style.frame_px
    a0, a1, b1, b0 = [(f + u * scale, f + v * scale) for u, v in jaws.corners_px]
    draw.line([a1, b1], fill=kind.rgb, width=style.side_px)
    draw.line([b0, a0], fill=kind.rgb, width=style.side_px)
    draw.line([a0, a1], fill=kind.rgb, width=style.jaw_px)
    draw.line([b1, b0], fill=kind.rgb, width=style.jaw_px)
    cu, cv = (f + c * scale for c in jaws.centre_px)
    r = style.jaw_px / 2 + 1
    draw.ellipse([cu - r, cv - r, cu + r, cv + r], fill=kind.rgb)


def draw_trial(view: GraspView, style: PictureStyle | None = None) -> Image.Image:
    """Draw one trial: the crop in a frame of the outcome's colour, the grasp on it, the caption below.

    Args:
        view: What its log holds.
        style: Sizes (default: the crop's own size, 400 px).

    Returns:
        The picture, RGB.
    """
    from PIL import Image, ImageDraw

    style = style or PictureStyle()
    kind = OutcomeKind.of(view.status, view.reason)
    crop, f, w = view.crop_rgb, style.frame_px, style.width_px
    src_h, src_w = crop.shape[:2] if crop is not None else (w, w)
    scale = w / src_w
    crop_h = round(src_h * scale)
    font = _font(style.font_px)
    line_h = round(style.font_px * 1.3)
    picture = Image.new("RGB", (w + 2 * f, crop_h + 2 * f + line_h * (CAPTION_LINES + 1) + f), BACKGROUND_RGB)
    draw = ImageDraw.Draw(picture)
    draw.rectangle([0, 0, picture.width - 1, crop_h + 2 * f - 1], fill=kind.rgb)
    if crop is not None:
        picture.paste(Image.fromarray(np.ascontiguousarray(crop)).resize((w, crop_h), Image.Resampling.BILINEAR), (f, f))
    else:
        draw.rectangle([f, f, f + w - 1, f + crop_h - 1], fill=NO_CROP_RGB)
        draw.text((f + w / 2, f + crop_h / 2), "no crop logged", fill=TEXT_RGB, font=font, anchor="mm")
    if view.jaws is not None:
        _draw_jaws(draw, view.jaws, kind, style, scale)
    top = crop_h + 2 * f + f // 2
    for i, line in enumerate(_caption(view, w - 2 * f, font)):
        colour = tuple(int(c * CAPTION_SHADE) for c in kind.rgb) if i == 1 else TEXT_RGB
        draw.text((f, top + i * line_h), line, fill=colour, font=font)
    return picture


def write_trial_png(view: GraspView, path: Path, style: PictureStyle | None = None) -> Path:
    """Draw one trial into a PNG file.

    Raises:
        OSError: The file cannot be written.
    """
    draw_trial(view, style).save(path, format="PNG", optimize=True)
    return path
